// Sparse plants and loops (synthesis/sparse_loop.hpp, models/large_plants.hpp): every sparse
// result is checked against the dense path (an independent computation: dense LU or modal sums,
// Eigen's dense eigensolver, the Hamiltonian level-set r_C) or against closed forms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "models/large_plants.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/nyquist.hpp"
#include "synthesis/schur.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/stability_radius.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using cd = std::complex<double>;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using test::rel_diff;

SparseStateSpace chain(Eigen::Index n) {
  return models::mass_spring_chain(n);
}

StateSpace chain_controller(int order = 3) {
  return models::passive_lowpass_controller(order, 0.5, 0.5, 5.0);
}

TEST(SparseStateSpace, RejectsBadInputNamingTheField) {
  SparseMatrixD A(3, 3), B(3, 1), C(1, 3), Cbad(1, 2);
  A.insert(0, 0) = -1.0;
  EXPECT_THROW(SparseStateSpace(A, B, Cbad, MatrixXd::Zero(1, 1)), InvalidArgument);
  try {
    SparseStateSpace(A, B, Cbad, MatrixXd::Zero(1, 1));
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("C is 1x2"), std::string::npos) << e.what();
  }
  SparseMatrixD Anan = A;
  Anan.coeffRef(1, 2) = std::nan("");
  try {
    SparseStateSpace(Anan, B, C, MatrixXd::Zero(1, 1));
    ADD_FAILURE() << "NaN accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("A(1,2) is not finite"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SparseStateSpace(A, B, C, MatrixXd::Zero(1, 1), -1.0), InvalidArgument);
  EXPECT_THROW(SparseStateSpace(A, B, C, MatrixXd::Zero(2, 1)), InvalidArgument);
  // Round trip through the dense model keeps the entries and drops exact zeros.
  SparseMatrixD Az = A;
  Az.coeffRef(2, 2) = 0.0;
  const SparseStateSpace s(Az, B, C, MatrixXd::Zero(1, 1));
  EXPECT_EQ(s.A().nonZeros(), 1);
  EXPECT_EQ(MatrixXd(SparseStateSpace::from_dense(s.to_dense()).A()), MatrixXd(A));
}

TEST(LargePlants, ChainAndHeatSpectraMatchClosedForms) {
  // Chain, k masses, fixed-free: the eigenvalues of tridiag(-1, 2, -1) with last diagonal 1 are
  // l_j = 4 sin^2((2j - 1) pi / (2 (2k + 1))); each mode gives s^2 + (alpha + beta l_j) s + l_j.
  const models::ChainParameters p;
  const int k = 10;
  const StateSpace c = chain(2 * k).to_dense();
  Eigen::VectorXcd expected(2 * k);
  const double pi = std::acos(-1.0);
  for (int j = 1; j <= k; ++j) {
    const double l = 4.0 * std::pow(std::sin((2 * j - 1) * pi / (2.0 * (2 * k + 1))), 2);
    const double b = p.alpha + p.beta * l;
    const cd disc = std::sqrt(cd(b * b - 4.0 * l, 0.0));
    expected[2 * j - 2] = 0.5 * (-b + disc);
    expected[2 * j - 1] = 0.5 * (-b - disc);
  }
  EXPECT_LT(test::spectrum_distance(c.poles(), expected), 1e-12);
  // Heat rod, n nodes: -4 kappa / dx^2 sin^2(j pi / (2 (n + 1))).
  const int n = 15;
  const StateSpace h = models::heat_rod(n, 2.0).to_dense();
  Eigen::VectorXcd eh(n);
  for (int j = 1; j <= n; ++j) {
    eh[j - 1] = -4.0 * 2.0 * (n + 1) * (n + 1) * std::pow(std::sin(j * pi / (2.0 * (n + 1))), 2);
  }
  EXPECT_LT(test::spectrum_distance(h.poles(), eh), 1e-9 * eh.cwiseAbs().maxCoeff());
  // Collocated: C = B^T up to the mass scaling.
  EXPECT_EQ(MatrixXd(h.C()), MatrixXd(h.B()).transpose());
  EXPECT_THROW(models::mass_spring_chain(7), InvalidArgument);
  EXPECT_THROW(models::heat_rod(2), InvalidArgument);
  EXPECT_THROW(models::passive_lowpass_controller(0, 1, 1, 1), InvalidArgument);
}

TEST(LargePlants, SuiteLoopsAreStableAtEverySizeTested) {
  // Passivity makes every loop stable; check densely at moderate sizes.
  for (const models::LargeLoop& l : models::large_suite_loops({40, 300}, 4)) {
    const ClosedLoop cl = to_dense(form_sparse_closed_loop(l.plant, l.controller));
    EXPECT_TRUE(test::stable_with_margin(cl, 1e-6)) << l.name;
  }
}

// Loops to compare: the two generator families, a random dense MIMO loop with D_c != 0 (as a
// sparse plant) and a discrete one.
struct SparsePair {
  std::string name;
  SparseStateSpace plant;
  StateSpace controller;
};

std::vector<SparsePair> comparison_loops() {
  std::vector<SparsePair> out;
  out.push_back({"chain-60", chain(60), chain_controller()});
  out.push_back(
      {"heat-50", models::heat_rod(50), models::passive_lowpass_controller(3, 1.0, 0.01, 1.0)});
  std::mt19937 rng(11);
  for (int i = 0; i < 3; ++i) {
    const test::PlantController pc = test::random_stable_pair(rng, 8, 2, 2, 3, 0.0);
    out.push_back(
        {"random-" + std::to_string(i), SparseStateSpace::from_dense(pc.plant), pc.controller});
  }
  std::mt19937 rng2(5);
  const test::PlantController pd = test::random_stable_pair(rng2, 6, 1, 2, 2, 0.1);
  out.push_back({"random-discrete", SparseStateSpace::from_dense(pd.plant), pd.controller});
  return out;
}

TEST(SparseLoop, ClosedLoopMatrixAndResponseMatchTheDensePath) {
  for (const SparsePair& pr : comparison_loops()) {
    const SparseClosedLoop sl = form_sparse_closed_loop(pr.plant, pr.controller);
    const ClosedLoop dl = to_dense(sl);
    EXPECT_LT(rel_diff(MatrixXd(sl.A_cl), dl.A_cl()), 1e-15) << pr.name;
    SparseLoopResponse response(sl);
    for (double w : {0.0, 0.013, 0.37, 1.0, 2.9, 11.0}) {
      const MatrixXcd G = response(w);
      const MatrixXcd Gd = loop_frequency_response(dl, w);
      EXPECT_LT(rel_diff(G, Gd), 1e-10) << pr.name << " w=" << w;
      const cd x =
          pr.plant.is_discrete() ? std::exp(cd(0.0, w * pr.plant.sample_time())) : cd(0.0, w);
      const StateSpace dense_plant = pr.plant.to_dense();
      EXPECT_LT(rel_diff(response.plant(w), dense_plant.evaluate(x)), 1e-10) << pr.name;
      EXPECT_LT(rel_diff(response.loop_transfer(w), loop_transfer(dense_plant, pr.controller, x)),
                1e-10)
          << pr.name;
    }
    EXPECT_EQ(response.bordered_solves(), 0) << pr.name;
  }
  SparseLoopResponse r(form_sparse_closed_loop(chain(10), chain_controller()));
  EXPECT_THROW(r(-1.0), InvalidArgument);
  EXPECT_THROW(r(std::nan("")), InvalidArgument);
}

TEST(SparseLoop, SingularPlantBlockFallsBackToTheBorderedLu) {
  // Plant 1/s (a pole at s = 0), controller u = -k/(s + a) y: s (s + a) + k, stable. At w = 0,
  // S11 = sI - A_p = 0 is singular; the whole sI - A_cl is not.
  SparseMatrixD A(1, 1), B(1, 1), C(1, 1);
  B.insert(0, 0) = 1.0;
  C.insert(0, 0) = 1.0;
  const SparseStateSpace plant(A, B, C, MatrixXd::Zero(1, 1));
  const StateSpace ctrl(MatrixXd::Constant(1, 1, -2.0), MatrixXd::Ones(1, 1),
                        MatrixXd::Constant(1, 1, -3.0), MatrixXd::Zero(1, 1));
  const SparseClosedLoop sl = form_sparse_closed_loop(plant, ctrl);
  SparseLoopResponse response(sl);
  EXPECT_LT(rel_diff(response(0.0), loop_frequency_response(to_dense(sl), 0.0)), 1e-14);
  EXPECT_EQ(response.bordered_solves(), 1);
  EXPECT_THROW(response.plant(0.0), NumericalError);  // a plant pole on the boundary
  EXPECT_LT(rel_diff(response(0.5), loop_frequency_response(to_dense(sl), 0.5)), 1e-14);
  EXPECT_EQ(response.bordered_solves(), 1);
}

TEST(SparseSpectrum, ArnoldiFindsTheEigenvaluesNearestTheBoundary) {
  SparseSpectrumOptions arnoldi;
  arnoldi.dense_limit = 10;  // force Arnoldi
  for (Eigen::Index n : {300, 600}) {
    for (const bool heat : {false, true}) {
      const SparseStateSpace plant = heat ? models::heat_rod(n) : chain(n);
      const SparseClosedLoop sl = form_sparse_closed_loop(
          plant, heat ? models::passive_lowpass_controller(3, 1.0, 0.01, 1.0) : chain_controller());
      const SparseSpectrum sp = sparse_boundary_spectrum(sl.A_cl, 0.0, arnoldi);
      ASSERT_EQ(sp.method, "shift-invert-arnoldi");
      const Eigen::VectorXcd all = lapack_eigenvalues(MatrixXd(sl.A_cl));
      // Each Ritz value is an eigenvalue, and the rightmost eigenvalue is among them.
      for (Eigen::Index k = 0; k < sp.eigenvalues.size(); ++k) {
        const double d = (all.array() - sp.eigenvalues[k]).abs().minCoeff();
        EXPECT_LT(d, 1e-7 * std::max(1.0, std::abs(sp.eigenvalues[k]))) << n << " " << k;
      }
      EXPECT_NEAR(sp.boundary_distance, all.real().maxCoeff(), 1e-9) << n;
      EXPECT_NEAR(sp.smallest_modulus, all.cwiseAbs().minCoeff(), 1e-8 * all.cwiseAbs().minCoeff());
      EXPECT_TRUE(sp.stable && sp.clear);
      // Shift the matrix so that its rightmost eigenvalue is at +1e-3: detected as unstable.
      SparseMatrixD I(sl.A_cl.rows(), sl.A_cl.cols());
      I.setIdentity();
      const SparseMatrixD shifted = sl.A_cl + (1e-3 - all.real().maxCoeff()) * I;
      const SparseSpectrum su = sparse_boundary_spectrum(shifted, 0.0, arnoldi);
      EXPECT_FALSE(su.stable);
      EXPECT_NEAR(su.boundary_distance, 1e-3, 1e-9);
    }
  }
  // Discrete: Arnoldi on A for the largest modulus.
  const StateSpace dp = discretize(chain(300).to_dense(), 0.5);
  const SparseMatrixD Ad = dp.A().sparseView();
  const SparseSpectrum sd = sparse_boundary_spectrum(Ad, 0.5, arnoldi);
  EXPECT_EQ(sd.method, "shift-invert-arnoldi");
  EXPECT_NEAR(sd.boundary_distance, lapack_eigenvalues(dp.A()).cwiseAbs().maxCoeff() - 1.0, 1e-10);
  EXPECT_TRUE(sd.stable);
}

TEST(SparseStabilityRadius, RealAndComplexRadiiAgreeWithTheDensePath) {
  std::vector<SparsePair> loops = comparison_loops();
  // Above dense_limit (200): the Arnoldi spectrum. Under the sanitizers, where the dense
  // reference (Eigen's eigensolvers on the 506 x 506 Hamiltonian of r_C) takes minutes, the same
  // path on 100 states with dense_limit 80.
  const int big = test::kInstrumented ? 100 : 250;
  SparseSpectrumOptions spectrum;
  if (test::kInstrumented) spectrum.dense_limit = 80;
  loops.push_back({"chain-" + std::to_string(big), chain(big), chain_controller()});
  loops.push_back({"heat-" + std::to_string(big), models::heat_rod(big),
                   models::passive_lowpass_controller(3, 1.0, 0.01, 1.0)});
  for (const SparsePair& pr : loops) {
    const SparseClosedLoop sl = form_sparse_closed_loop(pr.plant, pr.controller);
    const ClosedLoop dl = to_dense(sl);
    const RealStabilityRadius rs = real_stability_radius(sl, {}, spectrum);
    const RealStabilityRadius rd = real_stability_radius(dl);
    ASSERT_GT(rd.radius, 0.0) << pr.name;
    EXPECT_LT(std::abs(rs.radius - rd.radius), 1e-8 * rd.radius)
        << pr.name << ": sparse " << rs.radius << " dense " << rd.radius;
    const ComplexStabilityRadius cs = complex_stability_radius(sl, {}, spectrum);
    const ComplexStabilityRadius cdn = complex_stability_radius(dl);
    EXPECT_LT(std::abs(cs.radius - cdn.radius), 1e-8 * cdn.radius)
        << pr.name << ": sparse " << cs.radius << " dense " << cdn.radius;
    // The destabilizing perturbation puts an eigenvalue on the boundary (dense check).
    ASSERT_EQ(rs.destabilizing_perturbation.rows(), dl.X.rows());
    const Eigen::VectorXcd ev = lapack_eigenvalues(dl.A_cl(dl.X + rs.destabilizing_perturbation));
    double nearest = 1e300;
    for (Eigen::Index k = 0; k < ev.size(); ++k) {
      nearest = std::min(
          nearest, dl.sample_time > 0 ? std::abs(std::abs(ev[k]) - 1.0) : std::abs(ev[k].real()));
    }
    EXPECT_LT(nearest, 1e-6) << pr.name;
  }
}

TEST(SparseStabilityRadius, UnstableLoopHasZeroRadii) {
  // Positive velocity feedback destabilizes the chain.
  const StateSpace c = chain_controller();
  const StateSpace bad(c.A(), c.B(), -40.0 * c.C(), c.D());
  const SparseClosedLoop sl = form_sparse_closed_loop(chain(300), bad);
  ASSERT_FALSE(test::stable_with_margin(to_dense(sl), 0.0));
  EXPECT_EQ(real_stability_radius(sl).radius, 0.0);
  EXPECT_EQ(complex_stability_radius(sl).radius, 0.0);
}

TEST(NyquistSweep, SparseAndDensePathsAgree) {
  for (const SparsePair& pr : comparison_loops()) {
    std::vector<double> w;
    for (int i = 0; i < 50; ++i) w.push_back(1e-2 * std::pow(10.0, 4.0 * i / 49.0));
    const SparseClosedLoop sl = form_sparse_closed_loop(pr.plant, pr.controller);
    const NyquistSweep s = nyquist_sweep(sl, w);
    const NyquistSweep d = nyquist_sweep(pr.plant.to_dense(), pr.controller, w);
    ASSERT_EQ(s.det.size(), w.size());
    for (std::size_t i = 0; i < w.size(); ++i) {
      EXPECT_LT(std::abs(s.det[i] - d.det[i]), 1e-10 * std::abs(d.det[i])) << pr.name << " " << i;
    }
    EXPECT_EQ(s.min_abs_det_frequency, d.min_abs_det_frequency);
    EXPECT_GT(s.min_abs_det, 0.0);
  }
  EXPECT_THROW(nyquist_sweep(form_sparse_closed_loop(chain(10), chain_controller()), {-1.0}),
               InvalidArgument);
}

TEST(SparsePsi, EqualsTheDenseTermsOfTheEigenvaluesIncluded) {
  std::vector<FragilityOptions> options(3);
  options[1].eigenvalue_weighting = EigenvalueWeighting::StabilityMargin;
  options[2].sensitivity_of = SensitivityOf::StabilityDistance;
  options[2].perturbation = Perturbation::Multiplicative;
  // Up to dense_limit every eigenvalue is included: the partial sum is psi_total.
  for (const SparsePair& pr : comparison_loops()) {
    const SparseClosedLoop sl = form_sparse_closed_loop(pr.plant, pr.controller);
    for (const FragilityOptions& o : options) {
      const SparsePsi ps = partial_psi_total(sl, o);
      ASSERT_TRUE(ps.well_defined) << pr.name;
      EXPECT_EQ(ps.method, "dense");
      EXPECT_EQ(ps.eigenvalues.size(), sl.A_cl.rows());
      const double dense = psi_total(to_dense(sl), o);
      EXPECT_LT(std::abs(ps.psi - dense), 1e-8 * dense) << pr.name << " " << ps.psi << " " << dense;
    }
  }
}

TEST(SparsePsi, ArnoldiSumEqualsTheDenseTermsOfTheEigenvaluesFound) {
  std::vector<FragilityOptions> options(3);
  options[1].eigenvalue_weighting = EigenvalueWeighting::StabilityMargin;
  options[2].sensitivity_of = SensitivityOf::StabilityDistance;
  options[2].perturbation = Perturbation::Multiplicative;
  // Arnoldi: the sum of the dense terms over the eigenvalues found.
  SparseSpectrumOptions arnoldi;
  arnoldi.dense_limit = 10;
  // 120 states under the sanitizers (the dense sensitivities of 253 states take minutes there).
  const int n = test::kInstrumented ? 120 : 250;
  for (const bool heat : {false, true}) {
    const SparseClosedLoop sl = form_sparse_closed_loop(
        heat ? models::heat_rod(n) : chain(n),
        heat ? models::passive_lowpass_controller(3, 1.0, 0.01, 1.0) : chain_controller());
    const ClosedLoop dl = to_dense(sl);
    const EigenSensitivities es = closed_loop_eigen_sensitivity(dl);
    ASSERT_TRUE(es.well_defined);
    for (const FragilityOptions& o : options) {
      const SparsePsi ps = partial_psi_total(sl, o, arnoldi);
      ASSERT_TRUE(ps.well_defined) << ps.max_residual;
      EXPECT_EQ(ps.method, "shift-invert-arnoldi");
      EXPECT_LT(ps.max_residual, 1e-10);
      ASSERT_GT(ps.eigenvalues.size(), 12);
      ASSERT_LT(ps.eigenvalues.size(), sl.A_cl.rows());
      const Eigen::VectorXd w = eigenvalue_weights(es.eigenvalues, 0.0, o);
      MatrixXd G = parameter_weights(dl.X, o.parameter_weighting);
      if (o.perturbation == Perturbation::Multiplicative) G = G.cwiseProduct(dl.X.cwiseAbs2());
      auto dense_term = [&](Eigen::Index j) {
        const Eigen::MatrixXcd D = es.derivative(j);
        const MatrixXd D2 = o.sensitivity_of == SensitivityOf::StabilityDistance
                                ? MatrixXd(D.real().cwiseAbs2())
                                : MatrixXd(D.cwiseAbs2());
        return w[j] * D2.cwiseProduct(G).sum();
      };
      double total = 0.0;
      for (Eigen::Index j = 0; j < es.eigenvalues.size(); ++j) total += dense_term(j);
      double expected = 0.0;
      for (Eigen::Index k = 0; k < ps.eigenvalues.size(); ++k) {
        Eigen::Index j = 0;
        (es.eigenvalues.array() - ps.eigenvalues[k]).abs().minCoeff(&j);
        ASSERT_LT(std::abs(es.eigenvalues[j] - ps.eigenvalues[k]),
                  1e-8 * std::max(1.0, std::abs(ps.eigenvalues[k])));
        const double term = dense_term(j);
        EXPECT_LT(std::abs(ps.terms[k] - term), 1e-7 * term + 1e-300) << heat << " " << k;
        expected += term;
      }
      EXPECT_LT(std::abs(ps.psi - expected), 1e-8 * expected) << heat;
      EXPECT_LE(ps.psi, total * (1.0 + 1e-8));  // a partial sum of terms >= 0
    }
  }
  FragilityOptions user;
  user.eigenvalue_weighting = EigenvalueWeighting::User;
  EXPECT_THROW(partial_psi_total(form_sparse_closed_loop(chain(10), chain_controller()), user),
               InvalidArgument);
}

TEST(SparseLoop, FormRejectsMismatchedSizes) {
  const SparseStateSpace p = chain(10);
  const StateSpace two_in(MatrixXd::Constant(1, 1, -1.0), MatrixXd::Ones(1, 2),
                          MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 2));
  EXPECT_THROW(form_sparse_closed_loop(p, two_in), InvalidArgument);
  const StateSpace c = chain_controller();
  const StateSpace disc(c.A(), c.B(), c.C(), c.D(), 0.1);
  EXPECT_THROW(form_sparse_closed_loop(p, disc), InvalidArgument);
  const SparseStateSpace with_d(p.A(), p.B(), p.C(), MatrixXd::Ones(1, 1));
  try {
    form_sparse_closed_loop(with_d, c);
    ADD_FAILURE() << "D_p != 0 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("the plant's D is not zero"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace keel
