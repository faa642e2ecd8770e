// Eigenvalue sensitivities and Psi_total, checked against finite differences of recomputed
// eigenvalues, closed forms, and invariance under similarity transforms.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <tuple>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization.hpp"

namespace keel {
namespace {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;

using Pair = test::PlantController;

Pair random_pair(std::mt19937& rng, Index np, Index m, Index p, Index nc, double h) {
  return test::random_stable_pair(rng, np, m, p, nc, h);
}

TEST(EigenSensitivity, MatchesFiniteDifferencesOfRecomputedEigenvalues) {
  std::mt19937 rng(40);
  const Pair pr = random_pair(rng, 3, 2, 2, 3, 0.0);
  const ClosedLoop cl = form_closed_loop(pr.plant, pr.controller);
  const EigenSensitivities s = closed_loop_eigen_sensitivity(cl);
  ASSERT_TRUE(s.well_defined);
  const double h = 1e-6;
  for (Index k = 0; k < s.eigenvalues.size(); ++k) {
    const Eigen::MatrixXcd D = s.derivative(k);
    for (Index i = 0; i < cl.X.rows(); ++i) {
      for (Index j = 0; j < cl.X.cols(); ++j) {
        MatrixXd Xp = cl.X, Xm = cl.X;
        Xp(i, j) += h;
        Xm(i, j) -= h;
        auto nearest = [&](const MatrixXd& X) {
          const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(cl.A_cl(X)).eigenvalues();
          Index best = 0;
          for (Index q = 1; q < ev.size(); ++q)
            if (std::abs(ev[q] - s.eigenvalues[k]) < std::abs(ev[best] - s.eigenvalues[k]))
              best = q;
          return ev[best];
        };
        const cd fd = (nearest(Xp) - nearest(Xm)) / (2 * h);
        EXPECT_LT(std::abs(D(i, j) - fd), 1e-6 * std::max(1.0, std::abs(fd)))
            << "k " << k << " entry " << i << "," << j;
      }
    }
  }
}

TEST(EigenSensitivity, StabilityDistanceMatchesFiniteDifferences) {
  // d|lambda|/dX (discrete) and d Re(lambda)/dX (continuous) against recomputed eigenvalues:
  // Psi with SensitivityOf::StabilityDistance and one-hot user weights is sum_ij (dq_k/dX_ij)^2.
  for (double h : {0.0, 0.05}) {
    std::mt19937 rng(h > 0 ? 43 : 42);
    const Pair pr = random_pair(rng, 2, 1, 1, 2, h);
    const ClosedLoop cl = form_closed_loop(pr.plant, pr.controller);
    const EigenSensitivities s = closed_loop_eigen_sensitivity(cl);
    const Index N = s.eigenvalues.size();
    for (Index k = 0; k < N; ++k) {
      auto q = [&](const MatrixXd& X) {
        const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(cl.A_cl(X)).eigenvalues();
        Index best = 0;
        for (Index i = 1; i < ev.size(); ++i)
          if (std::abs(ev[i] - s.eigenvalues[k]) < std::abs(ev[best] - s.eigenvalues[k])) best = i;
        return h > 0 ? std::abs(ev[best]) : ev[best].real();
      };
      double fd_sum = 0.0;
      for (Index i = 0; i < cl.X.rows(); ++i) {
        for (Index j = 0; j < cl.X.cols(); ++j) {
          MatrixXd Xp = cl.X, Xm = cl.X;
          Xp(i, j) += 1e-6;
          Xm(i, j) -= 1e-6;
          fd_sum += std::pow((q(Xp) - q(Xm)) / 2e-6, 2);
        }
      }
      FragilityOptions o;
      o.sensitivity_of = SensitivityOf::StabilityDistance;
      o.eigenvalue_weighting = EigenvalueWeighting::User;
      o.user_weights = Eigen::VectorXd::Zero(N);
      o.user_weights[k] = 1.0;
      EXPECT_NEAR(psi_total(cl, o), fd_sum, 1e-6 * std::max(1.0, fd_sum))
          << "h " << h << " k " << k;
    }
  }
}

TEST(PsiTotal, ScalarLoopClosedForms) {
  // Plant 1/(s + a), static controller u = k y: A_cl = k - a, d lambda / d k = 1.
  const double a = 2.0, k = -0.5;
  const StateSpace plant(MatrixXd::Constant(1, 1, -a), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                         MatrixXd::Zero(1, 1));
  const ClosedLoop cl = form_closed_loop(plant, StateSpace::gain(MatrixXd::Constant(1, 1, k)));
  FragilityOptions o;
  EXPECT_NEAR(psi_total(cl, o), 1.0, 1e-14);
  o.perturbation = Perturbation::Multiplicative;
  EXPECT_NEAR(psi_total(cl, o), k * k, 1e-14);
  o.eigenvalue_weighting = EigenvalueWeighting::StabilityMargin;
  EXPECT_NEAR(psi_total(cl, o), k * k / ((a - k) * (a - k)), 1e-14);
  o.parameter_weighting = ParameterWeighting::SkipTrivial;
  const ClosedLoop unit = form_closed_loop(plant, StateSpace::gain(MatrixXd::Constant(1, 1, -1.0)));
  EXPECT_EQ(psi_total(unit, o), 0.0);  // the only parameter is -1: free in finite precision
}

TEST(FwlStability, ScalarClosedFormAndWordLength) {
  // Plant 1/(s + a), u = k y: lambda = k - a, d lambda / dk = 1, so mu = a - k exactly and a
  // change of k by more than mu destabilizes.
  const double a = 2.0, k = -0.5;
  const StateSpace plant(MatrixXd::Constant(1, 1, -a), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                         MatrixXd::Zero(1, 1));
  const ClosedLoop cl = form_closed_loop(plant, StateSpace::gain(MatrixXd::Constant(1, 1, k)));
  const FwlStability f = fwl_stability_measure(cl);
  EXPECT_NEAR(f.mu, a - k, 1e-14);
  // Rounding to f fractional bits errs by <= 2^-(f+1); 2.5 > 2^-1 already at f = 0.
  EXPECT_EQ(f.bits, 0);
  FragilityOptions rel;
  rel.perturbation = Perturbation::Multiplicative;
  EXPECT_NEAR(fwl_stability_measure(cl, rel).mu, (a - k) / std::abs(k), 1e-14);
  // A loop with margin 1e-3: mu = 1e-3 needs 2^-(f+1) < 1e-3, f = 9 (2^-10 = 9.8e-4).
  const ClosedLoop tight =
      form_closed_loop(plant, StateSpace::gain(MatrixXd::Constant(1, 1, a - 1e-3)));
  const FwlStability t = fwl_stability_measure(tight);
  EXPECT_NEAR(t.mu, 1e-3, 1e-12);
  EXPECT_EQ(t.bits, 9);
  const StateSpace unstable(MatrixXd::Constant(1, 1, 1.0), MatrixXd::Ones(1, 1),
                            MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1));
  EXPECT_EQ(
      fwl_stability_measure(form_closed_loop(unstable, StateSpace::gain(MatrixXd::Zero(1, 1)))).mu,
      0.0);
}

TEST(FwlStability, MaxNormPerturbationsBelowMuKeepRandomLoopsStable) {
  std::mt19937 rng(44);
  for (double h : {0.0, 0.1}) {
    const Pair pr = random_pair(rng, 3, 1, 1, 2, h);
    const ClosedLoop cl = form_closed_loop(pr.plant, pr.controller);
    const FwlStability f = fwl_stability_measure(cl);
    ASSERT_GT(f.mu, 0.0);
    // Move every entry by 0.5 mu with the sign that pushes the critical eigenvalue outwards
    // (the worst max-norm direction to first order): the loop must stay stable.
    const Eigen::MatrixXcd D = closed_loop_eigen_sensitivity(cl).derivative(f.critical_index);
    const cd lam = closed_loop_eigen_sensitivity(cl).eigenvalues[f.critical_index];
    const cd dir = h > 0 ? lam / std::abs(lam) : cd(1.0, 0.0);  // outward normal
    MatrixXd S(D.rows(), D.cols());
    for (Index i = 0; i < D.rows(); ++i)
      for (Index j = 0; j < D.cols(); ++j)
        S(i, j) = (std::conj(dir) * D(i, j)).real() >= 0 ? 1.0 : -1.0;
    EXPECT_TRUE(
        test::stable_with_margin(ClosedLoop{cl.M0, cl.M1, cl.M2, cl.X + 0.5 * f.mu * S,
                                            cl.plant_order, cl.controller_order, cl.sample_time},
                                 0.0));
  }
}

TEST(PsiTotal, UndefinedForDefectiveClosedLoop) {
  // Closed loop = plant with a Jordan block at -1 (zero static controller).
  const StateSpace plant((MatrixXd(2, 2) << -1, 1, 0, -1).finished(),
                         (MatrixXd(2, 1) << 0, 1).finished(), (MatrixXd(1, 2) << 1, 0).finished(),
                         MatrixXd::Zero(1, 1));
  const ClosedLoop cl = form_closed_loop(plant, StateSpace::gain(MatrixXd::Zero(1, 1)));
  const EigenSensitivities s = closed_loop_eigen_sensitivity(cl);
  EXPECT_FALSE(s.well_defined);
  EXPECT_GT(s.eigenvector_condition, 1e10);
  EXPECT_TRUE(std::isinf(psi_total(cl)));
  EXPECT_THROW(PsiOfTransform{cl}, NumericalError);
}

TEST(PsiTotal, RejectsBadWeights) {
  std::mt19937 rng(41);
  const Pair pr = random_pair(rng, 2, 1, 1, 2, 0.0);
  const ClosedLoop cl = form_closed_loop(pr.plant, pr.controller);
  FragilityOptions o;
  o.eigenvalue_weighting = EigenvalueWeighting::User;
  o.user_weights = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(psi_total(cl, o), InvalidArgument);
  o.user_weights = Eigen::VectorXd::Ones(4);
  o.user_weights[2] = -1.0;
  EXPECT_THROW(psi_total(cl, o), InvalidArgument);
  const StateSpace unstable(MatrixXd::Constant(1, 1, 1.0), MatrixXd::Ones(1, 1),
                            MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1));
  FragilityOptions margin;
  margin.eigenvalue_weighting = EigenvalueWeighting::StabilityMargin;
  EXPECT_THROW(
      psi_total(form_closed_loop(unstable, StateSpace::gain(MatrixXd::Zero(1, 1))), margin),
      InvalidArgument);
}

using Combo =
    std::tuple<Perturbation, ParameterWeighting, EigenvalueWeighting, SensitivityOf, bool>;

class PsiOfTransformCombos : public ::testing::TestWithParam<Combo> {};

// For every option combination, continuous and discrete: Psi(T) from the one decomposition at
// T = I equals Psi of the explicitly transformed loop (recomputed eigenvectors), and its analytic
// gradient matches central differences on 20+ random plant/controller/T triples.
TEST_P(PsiOfTransformCombos, ValueInvariantAndGradientMatchesCentralDifferences) {
  const auto [pert, pw, ew, sof, discrete] = GetParam();
  FragilityOptions o;
  o.perturbation = pert;
  o.parameter_weighting = pw;
  o.eigenvalue_weighting = ew;
  o.sensitivity_of = sof;
  std::mt19937 rng(500 + static_cast<unsigned>(pert) * 7 + static_cast<unsigned>(pw) * 3 +
                   static_cast<unsigned>(ew) + static_cast<unsigned>(sof) * 13 +
                   (discrete ? 100 : 0));
  double worst = 0.0;
  for (int trial = 0; trial < 21; ++trial) {
    const Index np = 2 + trial % 3, nc = 1 + trial % 4, m = 1 + trial % 2, p = 1 + (trial / 2) % 2;
    const Pair pr = random_pair(rng, np, m, p, nc, discrete ? 0.1 : 0.0);
    const ClosedLoop cl = form_closed_loop(pr.plant, pr.controller);
    const PsiOfTransform psi(cl, o);
    const MatrixXd T = test::random_transform(rng, nc);
    MatrixXd g;
    const double f = psi.value_and_gradient(T, g);
    EXPECT_DOUBLE_EQ(f, psi.value(T));
    EXPECT_NEAR(psi.value(MatrixXd::Identity(nc, nc)), psi_total(cl, o), 1e-10 * psi_total(cl, o));
    if (pw == ParameterWeighting::All) {
      const ClosedLoop ct = form_closed_loop(pr.plant, similarity_transform(pr.controller, T));
      EXPECT_NEAR(f, psi_total(ct, o), 1e-8 * f) << "trial " << trial;
    }
    MatrixXd fd(nc, nc);
    for (Index i = 0; i < nc; ++i) {
      for (Index j = 0; j < nc; ++j) {
        const double h = 1e-5 * std::max(1.0, std::abs(T(i, j)));
        MatrixXd Tp = T, Tm = T;
        Tp(i, j) += h;
        Tm(i, j) -= h;
        fd(i, j) = (psi.value(Tp) - psi.value(Tm)) / (2 * h);
      }
    }
    // Relative to the largest gradient entry; floored at 1e-4 f for gradients that vanish: the
    // multiplicative measure is invariant under diagonal scalings of the controller state, so
    // for n_c = 1 its gradient is exactly zero (checked separately below).
    const double rel =
        (g - fd).cwiseAbs().maxCoeff() / std::max(fd.cwiseAbs().maxCoeff(), 1e-4 * f);
    if (pert == Perturbation::Multiplicative && nc == 1) {
      EXPECT_LE(std::abs(g(0, 0) * T(0, 0)), 1e-12 * f) << "trial " << trial;
    }
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 1e-6) << "trial " << trial << "\nanalytic\n" << g << "\nfd\n" << fd;
  }
  RecordProperty("max_relative_gradient_error", std::to_string(worst));
}

INSTANTIATE_TEST_SUITE_P(
    AllOptions, PsiOfTransformCombos,
    ::testing::Combine(
        ::testing::Values(Perturbation::Additive, Perturbation::Multiplicative),
        ::testing::Values(ParameterWeighting::All, ParameterWeighting::SkipTrivial),
        ::testing::Values(EigenvalueWeighting::Unit, EigenvalueWeighting::StabilityMargin),
        ::testing::Values(SensitivityOf::Eigenvalue, SensitivityOf::StabilityDistance),
        ::testing::Bool()));

}  // namespace
}  // namespace keel
