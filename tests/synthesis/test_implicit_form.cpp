// The implicit form (synthesis/implicit_form.hpp): every structure realizes the transfer function
// it was built from (frequency responses on the unit circle, and the DFIIt's closed form: its
// coefficients are the transfer function's), dX = Y1 dZ Y2 and d lambda / dZ against central
// differences of the equivalent state space and of the closed-loop eigenvalues, Psi_total of the
// state-space form equal to fragility.hpp's, and the delta form's Psi against its closed form.
#include "synthesis/implicit_form.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "models/uh60.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/fwl_measures.hpp"

namespace keel {
namespace {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

// C (zI - A)^-1 B + D at z = exp(j w h).
MatrixXcd sif_response(const StateSpace& s, double wh) {
  const std::complex<double> z = std::polar(1.0, wh);
  const Index n = s.order();
  const MatrixXcd zI_A = z * MatrixXcd::Identity(n, n) - s.A().cast<std::complex<double>>();
  return s.C().cast<std::complex<double>>() *
             zI_A.partialPivLu().solve(s.B().cast<std::complex<double>>()) +
         s.D().cast<std::complex<double>>();
}

// max over 256 points of the unit circle of |H_form - H| / max(|H|, 1e-12), H the response of
// `reference` (a StateSpace or a TransferFunction) at z = exp(j w h).
template <class Reference>
double sif_response_error(const StateSpace& form, const Reference& reference) {
  double worst = 0.0;
  for (int i = 0; i < 256; ++i) {
    const double wh = M_PI * (i + 0.5) / 256.0;
    MatrixXcd b;
    if constexpr (std::is_same_v<Reference, TransferFunction>) {
      b = MatrixXcd::Constant(1, 1, reference.evaluate(std::polar(1.0, wh)));
    } else {
      b = sif_response(reference, wh);
    }
    const MatrixXcd a = sif_response(form, wh);
    worst = std::max(worst, (a - b).norm() / std::max(b.norm(), 1e-12));
  }
  return worst;
}

// Random stable discrete SISO controller of order n (Tustin of a random stable system).
StateSpace sif_random_siso(std::mt19937& rng, Index n, double h) {
  return discretize(test::random_system(rng, n, 1, 1, true, true), h, Discretization::Tustin);
}

// Entries of Z that may move without leaving the form (J keeps its unit diagonal and zero upper
// triangle).
bool sif_movable(const ImplicitForm& f, Index i, Index j) {
  const Index l = f.intermediates();
  return !(i < l && j < l && j >= i);
}

std::vector<ImplicitForm> sif_siso_forms(const StateSpace& c) {
  const TransferFunction tf = to_transfer_function(c);
  const Index n = c.order();
  std::vector<ImplicitForm> forms{state_space_form(c), delta_form(c, 0.25), dfiit_form(tf)};
  VectorXd gamma(n), delta(n);
  for (Index i = 0; i < n; ++i) gamma[i] = 0.9 - 0.1 * static_cast<double>(i);
  for (Index i = 0; i < n; ++i) delta[i] = std::ldexp(1.0, -static_cast<int>(i % 3));
  forms.push_back(rho_dfiit_form(tf, gamma, delta));
  forms.push_back(rho_dfiit_form(tf, VectorXd::Ones(n), VectorXd::Constant(n, 0.5)));
  return forms;
}

// A SISO discrete controller of order n (n even) with poles and zeros r e^(+-j theta) spread
// over the disc, r in [0.3, 0.9], theta in [0.2, 2.8]: a transfer function whose coefficients
// determine its frequency response well (clustered poles make that ill-conditioned for every
// structure and would measure the conditioning, not the structure).
StateSpace sif_spread_siso(std::mt19937& rng, Index n, double h) {
  std::uniform_real_distribution<double> radius(0.3, 0.9), angle(0.2, 2.8), gain(0.5, 2.0);
  VectorXcd poles(n), zeros(n);
  for (Index i = 0; i < n; i += 2) {
    poles[i] = std::polar(radius(rng), angle(rng));
    poles[i + 1] = std::conj(poles[i]);
    zeros[i] = std::polar(radius(rng), angle(rng));
    zeros[i + 1] = std::conj(zeros[i]);
  }
  return controllable_companion(TransferFunction(Polynomial::from_roots(zeros, gain(rng)),
                                                 Polynomial::from_roots(poles, 1.0), h));
}

TEST(ImplicitForm, EveryStructureRealizesTheTransferFunction) {
  std::mt19937 rng(3);
  std::vector<StateSpace> controllers;
  for (double h : {0.01, 0.001}) {  // the UH-60 pitch-hold controller at both sample times
    controllers.push_back(discretize(test::uh60_companion_controller(), h, Discretization::Tustin));
  }
  for (Index n : {1, 3, 4}) controllers.push_back(sif_random_siso(rng, n, 0.05));
  for (Index n : {2, 6, 8}) controllers.push_back(sif_spread_siso(rng, n, 0.05));
  // The state space and delta forms against the controller, the transfer-function structures
  // against the transfer function they were built from.
  int checked = 0;
  for (const StateSpace& c : controllers) {
    const TransferFunction tf = to_transfer_function(c);
    for (const ImplicitForm& f : sif_siso_forms(c)) {
      const bool from_tf = f.structure == "DFIIt" || f.structure == "rho-DFIIt";
      const double e = from_tf ? sif_response_error(f.state_space(), tf)
                               : sif_response_error(f.state_space(), c);
      EXPECT_LT(e, 1e-9) << f.structure << ", order " << c.order() << ", h " << c.sample_time();
      ++checked;
    }
  }
  EXPECT_EQ(checked, 40);
  // MIMO: the state space and the delta form.
  const StateSpace mimo =
      discretize(test::random_system(rng, 5, 3, 2, true, true), 0.02, Discretization::Tustin);
  for (const ImplicitForm& f : {state_space_form(mimo), delta_form(mimo, 1.0 / 64)}) {
    EXPECT_LT(sif_response_error(f.state_space(), mimo), 1e-12) << f.structure;
    EXPECT_EQ(f.state_space().inputs(), 3);
    EXPECT_EQ(f.state_space().outputs(), 2);
  }
}

TEST(ImplicitForm, DfiitCoefficientsAreTheTransferFunctionsAndDeltaIsExactlyShifts) {
  // H(z) = (b0 z^3 + b1 z^2 + b2 z + b3) / (z^3 + a1 z^2 + a2 z + a3): the DFIIt's beta are b and
  // its alpha are a (J's first column below the diagonal, N).
  const TransferFunction tf({0.5, -0.25, 0.125, 0.75}, {1.0, -1.2, 0.5, -0.1}, 0.1);
  const ImplicitForm f = dfiit_form(tf);
  ASSERT_EQ(f.intermediates(), 4);
  ASSERT_EQ(f.states(), 3);
  const std::vector<double> a{-1.2, 0.5, -0.1}, b{0.5, -0.25, 0.125, 0.75};
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(f.J(i + 1, 0), a[static_cast<std::size_t>(i)], 1e-15);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(f.N(i, 0), b[static_cast<std::size_t>(i)], 1e-15);
  EXPECT_TRUE(f.P.isZero());
  EXPECT_TRUE(f.with_z(f.Z()).Z() == f.Z());  // with_z is the inverse of Z()
  EXPECT_THROW(f.with_z(MatrixXd::Zero(2, 2)), InvalidArgument);
  // Delta form with a power of two: K = Delta I marked exact, a non-power of two not.
  std::mt19937 rng(8);
  const StateSpace c = sif_random_siso(rng, 3, 0.01);
  const ImplicitForm d = delta_form(c, 0.125);
  EXPECT_EQ(d.exact.sum(), 3.0);
  EXPECT_EQ(delta_form(c, 0.1).exact.sum(), 0.0);
  EXPECT_TRUE(((d.M * 0.125 + MatrixXd::Identity(3, 3)) - c.A()).isZero(1e-15));
}

TEST(ImplicitForm, ParameterMapAndEigenvalueSensitivitiesMatchCentralDifferences) {
  std::mt19937 rng(11);
  const test::PlantController pc = test::random_stable_pair(rng, 3, 1, 1, 3, 0.05);
  std::vector<ImplicitForm> forms = sif_siso_forms(pc.controller);
  const test::PlantController mimo = test::random_stable_pair(rng, 3, 2, 2, 3, 0.05);
  forms.push_back(delta_form(mimo.controller, 0.5));
  int entries = 0;
  for (std::size_t fi = 0; fi < forms.size(); ++fi) {
    const ImplicitForm& f = forms[fi];
    const StateSpace& plant = fi + 1 == forms.size() ? mimo.plant : pc.plant;
    const ClosedLoop cl = form_closed_loop(plant, f);
    const EigenSensitivities s = form_eigen_sensitivity(cl, f);
    ASSERT_TRUE(s.well_defined) << f.structure;
    MatrixXd Y1, Y2;
    f.parameter_map(Y1, Y2);
    const MatrixXd Z = f.Z();
    for (Index i = 0; i < Z.rows(); ++i) {
      for (Index j = 0; j < Z.cols(); ++j) {
        if (!sif_movable(f, i, j)) continue;
        const auto perturbed = [&](double step) {
          MatrixXd Zp = Z, Zm = Z;
          Zp(i, j) += step;
          Zm(i, j) -= step;
          return std::pair{f.with_z(Zp), f.with_z(Zm)};
        };
        const auto [xp, xm] = perturbed(1e-6);
        const MatrixXd dX =
            (controller_matrix(xp.state_space()) - controller_matrix(xm.state_space())) / 2e-6;
        const MatrixXd predicted = Y1.col(i) * Y2.row(j);
        EXPECT_LT((dX - predicted).norm(), 1e-7 * (1.0 + predicted.norm()))
            << f.structure << " Z(" << i << "," << j << ")";
        // The eigenvalues' step keeps their first-order move near 1e-6 (the DFIIt's clustered
        // closed-loop eigenvalues move 2000 times as fast as its coefficients).
        double largest = 0.0;
        for (Index k = 0; k < s.eigenvalues.size(); ++k) {
          largest = std::max(largest, std::abs(s.a(i, k) * s.b(j, k)));
        }
        const double eps = 1e-6 / (1.0 + largest);
        const auto [fp, fm] = perturbed(eps);
        // Closed-loop eigenvalues, matched to the unperturbed ones by nearest distance.
        const VectorXcd ep = form_closed_loop(plant, fp).A_cl().eigenvalues();
        const VectorXcd em = form_closed_loop(plant, fm).A_cl().eigenvalues();
        for (Index k = 0; k < s.eigenvalues.size(); ++k) {
          Index kp = 0, km = 0;
          (ep.array() - s.eigenvalues[k]).abs().minCoeff(&kp);
          (em.array() - s.eigenvalues[k]).abs().minCoeff(&km);
          const std::complex<double> fd = (ep[kp] - em[km]) / (2 * eps);
          const std::complex<double> an = s.a(i, k) * s.b(j, k);
          EXPECT_LT(std::abs(fd - an), 1e-5 * (1.0 + std::abs(an)))
              << f.structure << " lambda " << k << " Z(" << i << "," << j << ")";
        }
        ++entries;
      }
    }
  }
  EXPECT_GT(entries, 150);
}

TEST(ImplicitForm, PsiOfTheStateSpaceFormIsPsiTotalAndTheDeltaFormsHasItsClosedForm) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 4; ++trial) {
    const test::PlantController pc = test::random_stable_pair(rng, 3, 2, 1, 3, 0.02);
    const ClosedLoop cl = form_closed_loop(pc.plant, pc.controller);
    for (ParameterWeighting pw : {ParameterWeighting::All, ParameterWeighting::SkipTrivial}) {
      for (Perturbation pert : {Perturbation::Additive, Perturbation::Multiplicative}) {
        FragilityOptions o;
        o.parameter_weighting = pw;
        o.perturbation = pert;
        const ImplicitForm ss = state_space_form(pc.controller);
        const double psi = psi_total(cl, o);
        EXPECT_NEAR(form_psi_total(form_closed_loop(pc.plant, ss), ss, o), psi, 1e-12 * psi);
        EXPECT_EQ(form_fwl_stability_measure(cl, ss, o).bits, fwl_stability_measure(cl, o).bits);
        // Delta form, SkipTrivial (J = P = I and the exact K = Delta I cost nothing): the
        // parameters are D, C, B_d = B / Delta and A_d = (A - I) / Delta, so
        // d lambda / d[B_d A_d] = Delta d lambda / d[B A].
        if (pw != ParameterWeighting::SkipTrivial) continue;
        const double delta = 1.0 / 32;
        const ImplicitForm df = delta_form(pc.controller, delta);
        const EigenSensitivities s = closed_loop_eigen_sensitivity(cl, o);
        const Index m = pc.controller.outputs();
        MatrixXd Xd = cl.X;  // [D C; B_d A_d]
        Xd.bottomRows(3) =
            (cl.X.bottomRows(3) -
             (MatrixXd(3, 4) << MatrixXd::Zero(3, 1), MatrixXd::Identity(3, 3)).finished()) /
            delta;
        double expected = 0.0;
        const MatrixXd W = parameter_weights(Xd, ParameterWeighting::SkipTrivial);
        for (Index k = 0; k < s.eigenvalues.size(); ++k) {
          MatrixXd d = s.derivative(k).cwiseAbs();
          d.bottomRows(3) *= delta;
          if (pert == Perturbation::Multiplicative) d = d.cwiseProduct(Xd.cwiseAbs());
          expected += d.cwiseAbs2().cwiseProduct(W).sum();
        }
        ASSERT_EQ(m, 2);
        EXPECT_NEAR(form_psi_total(form_closed_loop(pc.plant, df), df, o), expected,
                    1e-10 * expected);
      }
    }
  }
}

// X = [D C; B A] of the structure with coefficients Z, J = -Z_tt taken as it is (not
// necessarily unit lower triangular): the equivalent state space of the file comment, computed
// here independently of ImplicitForm::state_space and parameter_map.
MatrixXd sif_x_of_z(const ImplicitForm& f, const MatrixXd& Z) {
  const Index l = f.intermediates(), n = f.states(), m = f.outputs(), p = f.inputs();
  const MatrixXd J = -Z.topLeftCorner(l, l), M = Z.block(0, l, l, n), N = Z.block(0, l + n, l, p);
  const MatrixXd K = Z.block(l, 0, n, l), P = Z.block(l, l, n, n), Q = Z.block(l, l + n, n, p);
  const MatrixXd L = Z.block(l + n, 0, m, l), R = Z.block(l + n, l, m, n),
                 S = Z.block(l + n, l + n, m, p);
  const MatrixXd JM = l ? MatrixXd(J.partialPivLu().solve(M)) : MatrixXd::Zero(0, n);
  const MatrixXd JN = l ? MatrixXd(J.partialPivLu().solve(N)) : MatrixXd::Zero(0, p);
  MatrixXd X(m + n, p + n);
  X << L * JN + S, L * JM + R, K * JN + Q, K * JM + P;
  return X;
}

// The closed-loop response w -> y (disturbance at the plant input, keel's positive feedback
// u = D_c y + C_c x_c) at z = exp(j 2 pi i / N), for the controller matrix X.
MatrixXcd sif_loop_response(const StateSpace& plant, const MatrixXd& X, Index nc, double theta) {
  const Index np = plant.order(), m = plant.inputs(), p = plant.outputs();
  MatrixXd A = MatrixXd::Zero(np + nc, np + nc);
  A.topLeftCorner(np, np) = plant.A() + plant.B() * X.topLeftCorner(m, p) * plant.C();
  A.topRightCorner(np, nc) = plant.B() * X.topRightCorner(m, nc);
  A.bottomLeftCorner(nc, np) = X.bottomLeftCorner(nc, p) * plant.C();
  A.bottomRightCorner(nc, nc) = X.bottomRightCorner(nc, nc);
  MatrixXd Bw = MatrixXd::Zero(np + nc, m), Cy = MatrixXd::Zero(p, np + nc);
  Bw.topRows(np) = plant.B();
  Cy.leftCols(np) = plant.C();
  const MatrixXcd zI_A = std::polar(1.0, theta) * MatrixXcd::Identity(np + nc, np + nc) -
                         A.cast<std::complex<double>>();
  return Cy.cast<std::complex<double>>() *
         zI_A.partialPivLu().solve(Bw.cast<std::complex<double>>());
}

// Brute force: sum over every entry of Z of (1/N) sum_i ||dH/dZ_kl(e^(j 2 pi i/N))||_F^2, the
// derivatives by central differences of the loop response of sif_x_of_z; the periodic
// trapezoid doubled (N = 256, 512, ...: the new points are the odd ones) until two sums agree to
// 1e-11 relative.
double sif_brute_force_l2(const StateSpace& plant, const ImplicitForm& f) {
  const MatrixXd Z = f.Z();
  const Index nc = f.states();
  std::vector<std::pair<MatrixXd, MatrixXd>> moved;  // X(Z + d E_kl), X(Z - d E_kl), 2 d
  std::vector<double> step;
  for (Index k = 0; k < Z.rows(); ++k) {
    for (Index l = 0; l < Z.cols(); ++l) {
      const double d = 1e-6 * std::max(1.0, std::abs(Z(k, l)));
      MatrixXd Zp = Z, Zm = Z;
      Zp(k, l) += d;
      Zm(k, l) -= d;
      moved.emplace_back(sif_x_of_z(f, Zp), sif_x_of_z(f, Zm));
      step.push_back(2.0 * d);
    }
  }
  auto at = [&](double theta) {
    double v = 0.0;
    for (std::size_t e = 0; e < moved.size(); ++e) {
      v += ((sif_loop_response(plant, moved[e].first, nc, theta) -
             sif_loop_response(plant, moved[e].second, nc, theta)) /
            step[e])
               .squaredNorm();
    }
    return v;
  };
  int N = 256;
  double sum = 0.0;
  for (int i = 0; i < N; ++i) sum += at(2.0 * M_PI * i / N);
  double previous = sum / N;
  for (; N <= (1 << 16); N *= 2) {
    for (int i = 0; i < N; ++i) sum += at(2.0 * M_PI * (i + 0.5) / N);
    const double value = sum / (2 * N);
    if (std::abs(value - previous) <= 1e-11 * value) return value;
    previous = value;
  }
  ADD_FAILURE() << "the trapezoid did not converge";
  return previous;
}

TEST(ImplicitForm, L2SensitivityOfEveryStructureMatchesFrequencyIntegration) {
  std::mt19937 rng(31);
  int checked = 0;
  double worst = 0.0;
  for (int trial = 0; trial < 2; ++trial) {
    const test::PlantController pc = test::random_stable_pair(rng, 2, 1, 1, 2 + trial, 0.1);
    for (const ImplicitForm& f : sif_siso_forms(pc.controller)) {
      const ClosedLoop loop = form_closed_loop(pc.plant, f);
      const double keel_value = form_l2_sensitivity(loop, f);
      const double brute = sif_brute_force_l2(pc.plant, f);
      const double rel = std::abs(keel_value - brute) / brute;
      worst = std::max(worst, rel);
      EXPECT_LE(rel, 1e-6) << f.structure << " trial " << trial << ": keel " << keel_value
                           << ", brute force " << brute;
      if (f.structure == "state space") {
        EXPECT_NEAR(keel_value, l2_sensitivity(loop), 1e-10 * keel_value);
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 10);
  std::printf("form_l2_sensitivity against frequency integration: worst %.2e relative\n", worst);
}

TEST(ImplicitForm, BadInputIsRefusedNamingTheField) {
  std::mt19937 rng(2);
  const StateSpace c = sif_random_siso(rng, 2, 0.01);
  EXPECT_THROW(delta_form(c, 0.0), InvalidArgument);
  EXPECT_THROW(delta_form(test::random_system(rng, 2, 1, 1), 0.5), InvalidArgument);
  const TransferFunction tf = to_transfer_function(c);
  EXPECT_THROW(rho_dfiit_form(tf, VectorXd::Zero(1), VectorXd::Ones(2)), InvalidArgument);
  EXPECT_THROW(rho_dfiit_form(tf, VectorXd::Zero(2), VectorXd::Zero(2)), InvalidArgument);
  EXPECT_THROW(dfiit_form(TransferFunction({1.0, 0.0, 0.0}, {1.0, 0.5}, 0.1)), InvalidArgument);
  ImplicitForm f = dfiit_form(tf);
  f.J(0, 1) = 0.5;
  try {
    (void)f.state_space();
    ADD_FAILURE() << "upper-triangular J accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(test::contains(e.what(), "J is not lower triangular")) << e.what();
  }
  f = dfiit_form(tf);
  f.M = MatrixXd::Zero(1, 1);
  try {
    (void)f.state_space();
    ADD_FAILURE() << "wrong M accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(test::contains(e.what(), "M is 1 x 1")) << e.what();
  }
  FragilityOptions o;
  o.parameter_weighting = ParameterWeighting::SkipTrivial;
  o.exact_parameters = MatrixXd::Zero(2, 2);
  const ClosedLoop cl =
      form_closed_loop(StateSpace(MatrixXd::Constant(1, 1, 0.5), MatrixXd::Ones(1, 1),
                                  MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1), 0.01),
                       c);
  EXPECT_THROW(psi_total(cl, o), InvalidArgument);
}

}  // namespace
}  // namespace keel
