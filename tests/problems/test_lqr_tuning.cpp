// LqrWeightTuning: derivatives (implicit differentiation of the CARE) against central
// differences, values against the independent fragility/radius/Lyapunov kernels, and the
// invariants of LQR (the nominal gain minimizes the cost, weights scaled together give the same
// gain).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "base/error.hpp"
#include "models/quadrotor.hpp"
#include "models/quadrotor_control.hpp"
#include "problems/lqr_tuning.hpp"
#include "synthesis/riccati.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct TuningCase {
  StateSpace plant;
  VectorXd q0, r0, x0;
};

TuningCase quadrotor_case() {
  const models::QuadrotorParameters p;
  const StateSpace rot = models::rotational_subsystem(
      models::linearize_quadrotor(models::QuadrotorState::Zero(), models::hover_input(p), p));
  return {rot, models::default_attitude_q().diagonal(), models::default_attitude_r().diagonal(),
          VectorXd::Constant(6, 0.5)};
}

// A random controllable plant (x' = A x + B u, A possibly unstable) with random weights.
TuningCase random_case(std::mt19937& rng, Index n, Index m) {
  std::uniform_real_distribution<double> u(0.2, 5.0);
  const MatrixXd A = test::random_matrix(rng, n, n);
  const MatrixXd B = test::random_matrix(rng, n, m);
  VectorXd q(n), r(m);
  for (Index i = 0; i < n; ++i) q[i] = u(rng);
  for (Index i = 0; i < m; ++i) r[i] = u(rng);
  return {StateSpace(A, B, MatrixXd::Identity(n, n), MatrixXd::Zero(n, m)), q, r,
          test::random_matrix(rng, n, 1)};
}

// A random point inside the bounds (within a factor e^1.5 of the nominal weights).
VectorXd random_point(std::mt19937& rng, const LqrWeightTuning& t) {
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  VectorXd x = t.nominal_point();
  for (Index i = 0; i < x.size(); ++i) x[i] += u(rng);
  return x;
}

std::vector<FragilityOptions> fragility_variants() {
  std::vector<FragilityOptions> v;
  for (int k = 0; k < 8; ++k) {
    FragilityOptions f;
    f.perturbation = k & 1 ? Perturbation::Multiplicative : Perturbation::Additive;
    f.sensitivity_of = k & 2 ? SensitivityOf::StabilityDistance : SensitivityOf::Eigenvalue;
    f.eigenvalue_weighting =
        k & 4 ? EigenvalueWeighting::StabilityMargin : EigenvalueWeighting::Unit;
    v.push_back(f);
  }
  return v;
}

// Derivative check by central differences over a ladder of steps h = 1e-2 .. 1e-7, each entry
// judged by its best step: every value passes through a CARE solve whose iterative refinement
// is switched on or off by the residual, so f carries noise of ~1e-11 (up to 1e-9 for loops
// with close eigenvalues, whose eigenvectors amplify it), and Psi has large higher derivatives
// near close eigenvalues; no single step suits every loop. A wrong derivative term is off by
// O(1) at every step. Returns max over entries of min over h of
// |analytic - fd_h| / max(1, |fd_h|), for the gradient and the Jacobian.
double derivative_error(const LqrWeightTuning& t, const VectorXd& x, std::string* where) {
  const VectorXd g = t.gradient(x);
  const MatrixXd J = t.constraint_jacobian(x);
  double worst = 0.0;
  for (Index i = 0; i < x.size(); ++i) {
    VectorXd best = VectorXd::Constant(3, std::numeric_limits<double>::infinity());
    for (double h = 1e-2; h > 0.5e-7; h /= 10.0) {
      VectorXd a = x, b = x;
      a[i] += h;
      b[i] -= h;
      VectorXd fa(3), fb(3);
      fa << t.objective(a), t.constraints(a);
      fb << t.objective(b), t.constraints(b);
      const VectorXd fd = (fa - fb) / (2.0 * h);
      for (Index r = 0; r < 3; ++r) {
        const double analytic = r == 0 ? g[i] : J(r - 1, i);
        best[r] = std::min(best[r], std::abs(analytic - fd[r]) / std::max(1.0, std::abs(fd[r])));
      }
    }
    for (Index r = 0; r < 3; ++r) {
      if (best[r] > worst) {
        worst = best[r];
        *where = "row " + std::to_string(r - 1) + " col " + std::to_string(i);
      }
    }
  }
  return worst;
}

constexpr double kTolerance = 1e-5;

TEST(LqrWeightTuning, PsiGradientAndConstraintJacobianMatchFiniteDifferences) {
  std::mt19937 rng(5);
  int checked = 0;
  for (const FragilityOptions& f : fragility_variants()) {
    LqrTuningOptions o;
    o.fragility = f;
    for (int trial = 0; trial < 4; ++trial) {
      const TuningCase c =
          trial == 0 ? quadrotor_case() : random_case(rng, 2 + trial, 1 + trial % 2);
      const LqrWeightTuning t(c.plant, c.q0, c.r0, c.x0, o);
      for (int point = 0; point < 3; ++point) {
        const VectorXd x = point == 0 ? t.nominal_point() : random_point(rng, t);
        std::string where;
        EXPECT_LT(derivative_error(t, x, &where), kTolerance)
            << "trial " << trial << " point " << point << " at " << where;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 8 * 4 * 3);
}

TEST(LqrWeightTuning, RealRadiusGradientMatchesFiniteDifferences) {
  std::mt19937 rng(6);
  LqrTuningOptions o;
  o.objective = LqrTuningObjective::RealRadius;
  // 5 loops x 3 points; under the sanitizers (83 s there) the quadrotor and one random loop, one
  // point each.
  const int trials = test::kInstrumented ? 2 : 5, points = test::kInstrumented ? 1 : 3;
  for (int trial = 0; trial < trials; ++trial) {
    const TuningCase c = trial == 0 ? quadrotor_case() : random_case(rng, 2 + trial, 1 + trial % 2);
    const LqrWeightTuning t(c.plant, c.q0, c.r0, c.x0, o);
    for (int point = 0; point < points; ++point) {
      const VectorXd x = point == 0 ? t.nominal_point() : random_point(rng, t);
      std::string where;
      EXPECT_LT(derivative_error(t, x, &where), kTolerance)
          << "trial " << trial << " point " << point << " at " << where;
    }
  }
}

TEST(LqrWeightTuning, ValuesEqualTheIndependentKernels) {
  std::mt19937 rng(7);
  for (const FragilityOptions& f : fragility_variants()) {
    LqrTuningOptions o;
    o.fragility = f;
    const TuningCase c = random_case(rng, 4, 2);
    const LqrWeightTuning psi(c.plant, c.q0, c.r0, c.x0, o);
    o.objective = LqrTuningObjective::RealRadius;
    const LqrWeightTuning rs(c.plant, c.q0, c.r0, c.x0, o);
    for (int point = 0; point < 3; ++point) {
      const VectorXd x = random_point(rng, psi);
      const LqrTunedDesign d = psi.design(x);
      // The gain is the CARE gain for (Q, R) = diag(exp(x)).
      const RiccatiSolution s =
          lqr(c.plant, MatrixXd(d.q.asDiagonal()), MatrixXd(d.r.asDiagonal()));
      EXPECT_LT((d.K - s.K).norm(), 1e-12 * s.K.norm());
      // log Psi (own eigenvector formula) equals psi_total (fragility kernel).
      EXPECT_NEAR(psi.objective(x), std::log(d.psi_total), 1e-9);
      EXPECT_NEAR(rs.objective(x), -std::log(d.real_radius), 1e-9);
      const VectorXd cval = psi.constraints(x);
      EXPECT_NEAR(cval[0], d.spectral_abscissa, 1e-10 * std::abs(d.spectral_abscissa));
      EXPECT_NEAR(cval[1], d.cost_ratio, 1e-10 * d.cost_ratio);
    }
  }
}

TEST(LqrWeightTuning, NominalGainMinimizesTheCostAndScalingAllWeightsChangesNothing) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 6; ++trial) {
    const TuningCase c =
        trial == 0 ? quadrotor_case() : random_case(rng, 3 + trial % 3, 1 + trial % 3);
    const LqrWeightTuning t(c.plant, c.q0, c.r0, c.x0);
    // J(K_0) = x0^T P_0 x0 with P_0 the Riccati solution (the Lyapunov cost of the optimal gain).
    EXPECT_NEAR(t.nominal().cost, c.x0.dot(t.nominal().P * c.x0), 1e-9 * t.nominal().cost);
    const VectorXd x0 = t.nominal_point();
    EXPECT_NEAR(t.constraints(x0)[1], 1.0, 1e-12);
    // Stationarity of the cost at the optimal gain: dJ/dx = 0 there.
    EXPECT_LT(t.constraint_jacobian(x0).row(1).norm(), 1e-8);
    for (int point = 0; point < 5; ++point) {
      const VectorXd x = random_point(rng, t);
      EXPECT_GE(t.constraints(x)[1], 1.0 - 1e-10);  // no gain beats the optimal one
      // Q, R -> c Q, c R keeps K: f and c unchanged, gradient orthogonal to (1, ..., 1).
      const VectorXd xs = x.array() + 0.7;
      EXPECT_NEAR(t.objective(xs), t.objective(x), 1e-8);
      EXPECT_LT((t.constraints(xs) - t.constraints(x)).norm(), 1e-8);
      EXPECT_LT(std::abs(t.gradient(x).sum()), 1e-7 * (1.0 + t.gradient(x).norm()));
    }
  }
}

TEST(LqrWeightTuning, BoundsStartsAndConstraintLimits) {
  const TuningCase c = quadrotor_case();
  LqrTuningOptions o;
  o.random_starts = 3;
  const LqrWeightTuning t(c.plant, c.q0, c.r0, c.x0, o);
  EXPECT_EQ(t.dimension(), 9);
  const auto starts = t.starting_points();
  ASSERT_EQ(starts.size(), 4u);
  EXPECT_EQ(starts[0].name, "nominal");
  for (const StartingPoint& s : starts) {
    EXPECT_TRUE((s.x.array() >= t.lower_bounds().array()).all()) << s.name;
    EXPECT_TRUE((s.x.array() <= t.upper_bounds().array()).all()) << s.name;
  }
  EXPECT_NEAR((t.upper_bounds() - t.lower_bounds()).maxCoeff(), 2.0 * std::log(100.0), 1e-12);
  // sigma_min = 0.8 x the nominal decay rate; the nominal point is feasible.
  EXPECT_NEAR(t.sigma_min(), -0.8 * t.nominal().eigenvalues.real().maxCoeff(), 1e-12);
  const VectorXd cv = t.constraints(t.nominal_point());
  EXPECT_LE(cv[0], t.constraint_upper_bounds()[0]);
  EXPECT_LE(cv[1], t.constraint_upper_bounds()[1]);
  EXPECT_DOUBLE_EQ(t.constraint_upper_bounds()[1], 1.1);
}

TEST(LqrWeightTuning, RefusesBadInput) {
  const TuningCase c = quadrotor_case();
  const StateSpace discrete(c.plant.A(), c.plant.B(), c.plant.C(), c.plant.D(), 0.01);
  EXPECT_THROW(LqrWeightTuning(discrete, c.q0, c.r0, c.x0), InvalidArgument);
  EXPECT_THROW(LqrWeightTuning(c.plant, c.q0.head(5), c.r0, c.x0), InvalidArgument);
  VectorXd bad = c.r0;
  bad[1] = 0.0;
  EXPECT_THROW(LqrWeightTuning(c.plant, c.q0, bad, c.x0), InvalidArgument);
  EXPECT_THROW(LqrWeightTuning(c.plant, c.q0, c.r0, VectorXd::Zero(6)), InvalidArgument);
  LqrTuningOptions o;
  o.cost_margin = -0.1;
  EXPECT_THROW(LqrWeightTuning(c.plant, c.q0, c.r0, c.x0, o), InvalidArgument);
  o = {};
  o.fragility.eigenvalue_weighting = EigenvalueWeighting::User;
  EXPECT_THROW(LqrWeightTuning(c.plant, c.q0, c.r0, c.x0, o), InvalidArgument);
  EXPECT_THROW(parse_lqr_tuning_objective("max"), InvalidArgument);
}

}  // namespace
}  // namespace keel
