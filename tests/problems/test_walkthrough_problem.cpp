// The C++ problem of docs/add-a-problem.md (part 2), exactly as the document shows it: tuning
// the two gains of a PD position controller for a unit mass, with a box on the gains and a
// damping-ratio constraint. The code between the "walkthrough:begin/end" markers appears verbatim
// in the document (WalkthroughProblem.DocumentShowsThisCode checks it), so the walk-through
// cannot drift from code that compiles and passes.
//
// Closed forms used by the assertions (derived by hand, not from a solver run). Plant y'' = u,
// state x = (y, y'), u = -(k_p y + k_d y'), cost J = integral of y^2 + r u^2 dt from x(0) = (1, 0).
// With P = [a b; b c] solving A_cl^T P + P A_cl + Q + r K^T K = 0, A_cl = [0 1; -k_p -k_d],
// Q = diag(1, 0): b = (1 + r k_p^2) / (2 k_p), c = b / k_d + r k_d / 2 and
//   J = a = (1 + r k_p^2) / (2 k_d) + k_d / (2 k_p).
// For fixed k_p, J is a / k_d + b k_d: minimal at k_d^2 = k_p (1 + r k_p^2), where
// J = sqrt(1 / k_p + r k_p), minimal at k_p = r^(-1/2). So the unique stationary point is
//   k* = (r^(-1/2), sqrt(2) r^(-1/4)),  J* = sqrt(2) r^(1/4),  damping zeta* = 1/sqrt(2),
// the LQR gain of (A, B, Q, r). With zeta >= zeta_min > 1/sqrt(2) the constraint is active
// (the only stationary point is infeasible), k_d = 2 zeta_min sqrt(k_p); with s = sqrt(k_p),
// J(s) = (1 + 4 zeta^2) / (4 zeta s) + r s^3 / (4 zeta), stationary once at
//   s^4 = (1 + 4 zeta^2) / (3 r),  i.e. k_p = sqrt((1 + 4 zeta^2) / (3 r)).
// J grows without bound at both ends of that curve and exceeds the constrained optimum on the
// faces of the box [0.1, 10]^2 for r = 1/4, so these are the optima of the boxed problems.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "synthesis/eigen.hpp"

#include "require_solvers.hpp"
#include "solvers/multistart.hpp"
#include "solvers/problem.hpp"
#include "solvers/registry.hpp"
#include "synthesis/lyapunov.hpp"
#include "synthesis/riccati.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

// walkthrough:begin problem
/// PD control of a unit mass, y'' = u, u = -(k_p y + k_d y'): choose k = (k_p, k_d) in
/// [0.1, 10]^2 that minimizes J(k) = integral of y^2 + r u^2 dt after a unit position step,
/// x(0) = (y, y') = (1, 0), subject to the damping ratio zeta = k_d / (2 sqrt(k_p)) >= zeta_min.
class PdGainTuning : public Problem {
 public:
  PdGainTuning(double r, double zeta_min) : r_(r), zeta_min_(zeta_min) {}

  std::string name() const override { return "pd-gain-tuning"; }
  Eigen::Index dimension() const override { return 2; }
  // k_p, k_d > 0 is exactly the set of stabilizing gains; the box keeps every iterate in it.
  Eigen::VectorXd lower_bounds() const override { return Eigen::Vector2d(0.1, 0.1); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::Vector2d(10.0, 10.0); }
  std::vector<StartingPoint> starting_points() const override {
    return {{"soft", Eigen::Vector2d(1.0, 3.0)}, {"stiff", Eigen::Vector2d(8.0, 6.0)}};
  }

  /// J = x0^T P x0 with A_cl^T P + P A_cl + Q + r K^T K = 0 (P = the cost-to-go matrix).
  double objective(const Eigen::Ref<const Eigen::VectorXd>& k) const override {
    return x0().dot(cost_matrix(k) * x0());
  }
  /// dJ/dK = 2 (r K - B^T P) Y with the adjoint A_cl Y + Y A_cl^T + x0 x0^T = 0.
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& k) const override {
    const Eigen::MatrixXd Y = solve_lyapunov(closed_loop(k), x0() * x0().transpose());
    const Eigen::RowVector2d K = k.transpose();
    return (2.0 * (r_ * K - B().transpose() * cost_matrix(k)) * Y).transpose();
  }

  /// One inequality: c(k) = zeta = k_d / (2 sqrt(k_p)) in [zeta_min, +inf).
  Eigen::Index constraint_count() const override { return 1; }
  Eigen::VectorXd constraint_lower_bounds() const override {
    return Eigen::VectorXd::Constant(1, zeta_min_);
  }
  Eigen::VectorXd constraint_upper_bounds() const override {
    return Eigen::VectorXd::Constant(1, std::numeric_limits<double>::infinity());
  }
  Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& k) const override {
    return Eigen::VectorXd::Constant(1, k[1] / (2.0 * std::sqrt(k[0])));
  }
  Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& k) const override {
    Eigen::MatrixXd J(1, 2);
    J << -k[1] / (4.0 * std::pow(k[0], 1.5)), 1.0 / (2.0 * std::sqrt(k[0]));
    return J;
  }
  ProblemCapabilities capabilities() const override {
    return {.gradient = true, .constraint_jacobian = true, .smooth = true};
  }

  static Eigen::Matrix2d A() { return (Eigen::Matrix2d() << 0, 1, 0, 0).finished(); }
  static Eigen::Vector2d B() { return Eigen::Vector2d(0, 1); }
  static Eigen::Vector2d x0() { return Eigen::Vector2d(1, 0); }
  static Eigen::Matrix2d Q() { return Eigen::Vector2d(1, 0).asDiagonal(); }  // y^2 = x^T Q x
  /// A - B K with K = k^T.
  static Eigen::Matrix2d closed_loop(const Eigen::Ref<const Eigen::VectorXd>& k) {
    return A() - B() * k.transpose();
  }

 private:
  Eigen::MatrixXd cost_matrix(const Eigen::Ref<const Eigen::VectorXd>& k) const {
    return solve_lyapunov(closed_loop(k).transpose(), Q() + r_ * k * k.transpose());
  }

  double r_;         // weight of u^2 in the cost
  double zeta_min_;  // least damping ratio
};
// walkthrough:end problem

// walkthrough:begin solve
/// Solves `problem` with the registered solver `solver_name` from every starting point; a run
/// counts only if it converged and its closed loop is stable (checked here, not by the solver).
MultiStartResult solve_pd_tuning(const PdGainTuning& problem, const std::string& solver_name) {
  const std::unique_ptr<Solver> solver = make_solver(solver_name);  // "ipopt", "nlopt:slsqp", ...
  SolverOptions options;
  options.tolerance = 1e-12;
  const ResultValidator stable = [](const Eigen::VectorXd& k) {
    const Eigen::Vector2cd poles = PdGainTuning::closed_loop(k).eigenvalues();
    return poles.real().maxCoeff() < 0.0 ? std::string() : std::string("unstable closed loop");
  };
  return multi_start(*solver, problem, problem.starting_points(), options, stable);
}
// walkthrough:end solve

// J(k) from the closed form in the header comment (independent of the Lyapunov solver).
double closed_form_cost(double r, const Eigen::Vector2d& k) {
  return (1.0 + r * k[0] * k[0]) / (2.0 * k[1]) + k[1] / (2.0 * k[0]);
}

constexpr double kR = 0.25;  // r = 1/4: the unconstrained optimum is k* = (2, 2), J* = 1

TEST(WalkthroughProblem, ObjectiveMatchesTheClosedForm) {
  const PdGainTuning problem(kR, 0.5);
  for (const Eigen::Vector2d& k : {Eigen::Vector2d(1.0, 3.0), Eigen::Vector2d(8.0, 6.0),
                                   Eigen::Vector2d(0.1, 10.0), Eigen::Vector2d(2.0, 2.0)}) {
    const double expected = closed_form_cost(kR, k);
    EXPECT_NEAR(problem.objective(k), expected, 1e-12 * expected) << k.transpose();
    EXPECT_NEAR(problem.constraints(k)[0], k[1] / (2.0 * std::sqrt(k[0])), 1e-15);
  }
}

TEST(WalkthroughProblem, AnalyticDerivativesMatchFiniteDifferences) {
  // walkthrough:begin check
  const PdGainTuning problem(/*r=*/0.25, /*zeta_min=*/1.0);
  for (const Eigen::Vector2d& k : {Eigen::Vector2d(1.0, 3.0), Eigen::Vector2d(8.0, 6.0),
                                   Eigen::Vector2d(0.3, 0.2), Eigen::Vector2d(2.58, 3.21)}) {
    // Central differences of f and c against gradient() and constraint_jacobian().
    const DerivativeCheck check = check_derivatives(problem, k);
    EXPECT_TRUE(check.passed) << k.transpose() << ": max_rel_error " << check.max_rel_error
                              << " at row " << check.worst_row << ", column " << check.worst_col;
  }
  // walkthrough:end check
}

// With zeta_min = 0.5 the constraint is inactive: the optimum is the LQR gain of (A, B, Q, r).
TEST(WalkthroughProblem, UnconstrainedOptimumIsTheLqrGain) {
  KEEL_REQUIRE_SOLVERS("ipopt", "nlopt:slsqp");
  const Eigen::Vector2d k_star(1.0 / std::sqrt(kR), std::sqrt(2.0) / std::pow(kR, 0.25));
  const double j_star = std::sqrt(2.0) * std::pow(kR, 0.25);
  ASSERT_NEAR(k_star[0], 2.0, 1e-15);
  ASSERT_NEAR(k_star[1], 2.0, 1e-15);
  // Cross-check of the closed form: the LQR gain from the CARE, and J* = P_11 of the LQR.
  const RiccatiSolution lqr = solve_care(PdGainTuning::A(), PdGainTuning::B(), PdGainTuning::Q(),
                                         Eigen::MatrixXd::Constant(1, 1, kR));
  EXPECT_NEAR(lqr.K(0, 0), k_star[0], 1e-10);
  EXPECT_NEAR(lqr.K(0, 1), k_star[1], 1e-10);
  EXPECT_NEAR(lqr.P(0, 0), j_star, 1e-10);

  const PdGainTuning problem(kR, 0.5);
  for (const std::string solver : {"ipopt", "nlopt:slsqp"}) {
    SCOPED_TRACE(solver);
    const MultiStartResult result = solve_pd_tuning(problem, solver);
    ASSERT_EQ(result.runs.size(), 2u);
    for (const MultiStartRun& run : result.runs) {
      SCOPED_TRACE(run.start);
      EXPECT_TRUE(run.accepted) << run.result.message;
      EXPECT_LT((run.result.x - k_star).cwiseAbs().maxCoeff(), 1e-6) << run.result.x.transpose();
      EXPECT_NEAR(run.result.objective, j_star, 1e-9);
      // zeta* = 1/sqrt(2), above zeta_min: the constraint is inactive.
      EXPECT_NEAR(run.result.constraint_values[0], 1.0 / std::sqrt(2.0), 1e-5);
    }
    ASSERT_NE(result.best_run(), nullptr);
  }
}

// With zeta_min = 1 (no overshoot) the damping constraint is active at the optimum.
TEST(WalkthroughProblem, ConstrainedOptimumLiesOnTheDampingBoundary) {
  KEEL_REQUIRE_SOLVERS("ipopt", "nlopt:slsqp");
  const double zeta = 1.0;
  const double kp = std::sqrt((1.0 + 4.0 * zeta * zeta) / (3.0 * kR));
  const Eigen::Vector2d k_star(kp, 2.0 * zeta * std::sqrt(kp));
  const double s = std::sqrt(kp);
  const double j_star =
      (1.0 + 4.0 * zeta * zeta) / (4.0 * zeta * s) + kR * s * s * s / (4.0 * zeta);
  // The unconstrained optimum (2, 2) is cheaper but infeasible (zeta = 1/sqrt(2)).
  ASSERT_LT(closed_form_cost(kR, Eigen::Vector2d(2.0, 2.0)), j_star);
  // No feasible point on the faces of the box [0.1, 10]^2 is as good (see the header comment).
  for (int i = 0; i <= 1000; ++i) {
    const double t = 0.1 + 9.9 * i / 1000.0;
    for (const Eigen::Vector2d& k : {Eigen::Vector2d(0.1, t), Eigen::Vector2d(10.0, t),
                                     Eigen::Vector2d(t, 0.1), Eigen::Vector2d(t, 10.0)}) {
      if (k[1] / (2.0 * std::sqrt(k[0])) >= zeta) {
        ASSERT_GT(closed_form_cost(kR, k), j_star) << k.transpose();
      }
    }
  }

  // On the boundary the objective is within 1e-7 rather than 1e-9: Ipopt relaxes the
  // constraint bound by 1e-8 relative (its bound_relax_factor), and J falls at the rate of the
  // multiplier (dJ*/dzeta_min = 0.2 here) as zeta crosses below zeta_min.
  const PdGainTuning problem(kR, zeta);
  for (const std::string solver : {"ipopt", "nlopt:slsqp"}) {
    SCOPED_TRACE(solver);
    const MultiStartResult result = solve_pd_tuning(problem, solver);
    ASSERT_EQ(result.runs.size(), 2u);
    for (const MultiStartRun& run : result.runs) {
      SCOPED_TRACE(run.start);
      EXPECT_TRUE(run.accepted) << run.result.message;
      EXPECT_LT((run.result.x - k_star).cwiseAbs().maxCoeff(), 1e-6) << run.result.x.transpose();
      EXPECT_NEAR(run.result.objective, j_star, 1e-7);
      EXPECT_NEAR(run.result.constraint_values[0], zeta, 1e-6);  // active
      EXPECT_LE(run.result.max_constraint_violation, 1e-6);
    }
    ASSERT_NE(result.best_run(), nullptr);
    EXPECT_NEAR(result.best_run()->result.objective, j_star, 1e-7);
  }
}

// Every marked block of this file appears unchanged in a ```cpp block of docs/add-a-problem.md.
TEST(WalkthroughProblem, DocumentShowsThisCode) {
  for (const std::string name : {"problem", "check", "solve"}) {
    EXPECT_EQ(test::walkthrough_mismatch("tests/problems/test_walkthrough_problem.cpp",
                                         "docs/add-a-problem.md", name),
              "");
  }
}

}  // namespace
}  // namespace keel
