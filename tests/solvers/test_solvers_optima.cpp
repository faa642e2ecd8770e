// Every backend against problems with known optima (Rosenbrock, HS71, an inequality-only
// problem). Expected values come from the mathematics (see nlp_test_problems.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>

#include "require_solvers.hpp"
#include "solvers/nlp_test_problems.hpp"
#include "solvers/registry.hpp"
#include "solvers/solver.hpp"

namespace keel {
namespace {

using testing::Hs71;
using testing::ProductConstrained;
using testing::Rosenbrock;

struct OptimumCase {
  std::string solver;
  bool bounded;          // Rosenbrock only: bounds [-2, 2]^2 (derivative-free / global)
  long max_evaluations;  // budget (also max_iterations for NLopt)
  double x_tolerance;    // on max_i |x_i - x*_i|
  double f_tolerance;    // on |f - f*|
};

// gtest prints parameters with this (ctest names show it after the test name).
void PrintTo(const OptimumCase& c, std::ostream* os) {
  *os << c.solver;
}

std::string case_name(const ::testing::TestParamInfo<OptimumCase>& info) {
  std::string s = info.param.solver;
  for (char& c : s) {
    if (c == ':') c = '_';
  }
  return s;
}

void report(const char* problem, const OptimumCase& c, const SolverResult& r, double x_error,
            double f_error) {
  std::printf(
      "[result] %-16s %-18s %-14s it=%-5d f_evals=%-6ld g_evals=%-5ld |x-x*|=%.2e "
      "|f-f*|=%.2e viol=%.1e t=%.4fs raw=%s\n",
      problem, c.solver.c_str(), to_string(r.status).c_str(), r.iterations, r.objective_evaluations,
      r.gradient_evaluations, x_error, f_error, r.max_constraint_violation, r.wall_time_seconds,
      r.raw_status.c_str());
}

SolverOptions budget_options(long budget) {
  SolverOptions o;
  o.max_evaluations = budget;
  o.max_iterations = static_cast<int>(budget);
  return o;
}

void expect_consistent_bookkeeping(const SolverResult& r) {
  EXPECT_EQ(static_cast<long>(r.history.size()), r.objective_evaluations);
  for (size_t k = 1; k < r.history.size(); ++k) {
    ASSERT_LE(r.history[k], r.history[k - 1]);
  }
  if (!r.history.empty()) {
    EXPECT_LE(r.history.back(), r.objective + 1e-12);
  }
  EXPECT_GT(r.iterations, 0);
  EXPECT_GT(r.wall_time_seconds, 0.0);
}

// ---------------------------------------------------------------------------------------------
class RosenbrockTest : public ::testing::TestWithParam<OptimumCase> {};

TEST_P(RosenbrockTest, ReachesTheMinimizer) {
  KEEL_REQUIRE_SOLVERS(GetParam().solver);
  const OptimumCase& c = GetParam();
  const Rosenbrock problem({.bounded = c.bounded});
  const auto solver = make_solver(c.solver);
  const SolverResult r = solver->solve(problem, problem.starting_points().front().x,
                                       budget_options(c.max_evaluations));
  const double x_error = (r.x - Eigen::Vector2d(1.0, 1.0)).cwiseAbs().maxCoeff();
  const double f_error = std::abs(r.objective - 0.0);
  report("rosenbrock", c, r, x_error, f_error);
  EXPECT_EQ(r.status, SolverStatus::Converged) << r.message;
  EXPECT_EQ(r.solver, c.solver);
  EXPECT_LT(x_error, c.x_tolerance);
  EXPECT_LT(f_error, c.f_tolerance);
  EXPECT_EQ(r.max_constraint_violation, 0.0);
  EXPECT_LE(r.objective_evaluations, c.max_evaluations);
  expect_consistent_bookkeeping(r);
}

// Gradient-based methods: |x - x*| < 1e-4, |f| < 1e-8 (f ~ |x - x*|^2 near the minimizer).
// MMA and CCSAQ crawl along the curved valley (several thousand evaluations) and stop on
// xtol_rel, so they get bounds [-2, 2]^2 (their asymptotes start from the box) and a 20000
// budget. Derivative-free local methods on [-2, 2]^2: 1e-3 (COBYLA's linear models need ~10^4
// evaluations, budget 50000). Global methods on [-2, 2]^2 with a budget: DIRECT-L is refined by
// LBFGS (1e-4); ISRES is a stochastic search (1e-2; fixed default seed).
INSTANTIATE_TEST_SUITE_P(solvers, RosenbrockTest,
                         ::testing::Values(OptimumCase{"ipopt", false, 1000, 1e-4, 1e-8},
                                           OptimumCase{"nlopt:lbfgs", false, 1000, 1e-4, 1e-8},
                                           OptimumCase{"nlopt:slsqp", false, 1000, 1e-4, 1e-8},
                                           OptimumCase{"nlopt:mma", true, 20000, 1e-4, 1e-8},
                                           OptimumCase{"nlopt:ccsaq", true, 20000, 1e-4, 1e-8},
                                           OptimumCase{"ceres:lbfgs", false, 1000, 1e-4, 1e-8},
                                           OptimumCase{"ceres:bfgs", false, 1000, 1e-4, 1e-8},
                                           OptimumCase{"ceres:ncg", false, 20000, 1e-4, 1e-8},
                                           OptimumCase{"nlopt:bobyqa", true, 5000, 1e-3, 1e-6},
                                           OptimumCase{"nlopt:cobyla", true, 50000, 1e-3, 1e-6},
                                           OptimumCase{"nlopt:neldermead", true, 5000, 1e-3, 1e-6},
                                           OptimumCase{"nlopt:sbplx", true, 5000, 1e-3, 1e-6},
                                           OptimumCase{"nlopt:direct_l", true, 4000, 1e-4, 1e-8},
                                           OptimumCase{"nlopt:isres", true, 50000, 1e-2, 1e-3}),
                         case_name);

// ---------------------------------------------------------------------------------------------
class Hs71Test : public ::testing::TestWithParam<OptimumCase> {};

TEST_P(Hs71Test, ReachesTheKnownOptimum) {
  KEEL_REQUIRE_SOLVERS(GetParam().solver);
  const OptimumCase& c = GetParam();
  const Hs71 problem;
  const SolverResult r = make_solver(c.solver)->solve(problem, problem.starting_points()[0].x,
                                                      budget_options(c.max_evaluations));
  const double x_error = (r.x - Hs71::optimum()).cwiseAbs().maxCoeff();
  const double f_error = std::abs(r.objective - Hs71::kOptimalValue);
  report("hs71", c, r, x_error, f_error);
  EXPECT_EQ(r.status, SolverStatus::Converged) << r.message;
  EXPECT_LT(x_error, c.x_tolerance);
  EXPECT_LT(f_error, c.f_tolerance);
  EXPECT_LE(r.max_constraint_violation, 1e-6);
  ASSERT_EQ(r.constraint_values.size(), 2);
  EXPECT_NEAR(r.constraint_values[1], 40.0, 1e-6);
  EXPECT_GE(r.constraint_values[0], 25.0 - 1e-6);
  expect_consistent_bookkeeping(r);
}

// x* and f* are published to 7-8 digits, so 1e-6 / 1e-6 is the tightest meaningful check.
// ISRES stops on ftol_rel once its population stagnates; it is only checked to be near the
// optimum (|f - f*| < 0.05, i.e. 0.3%, and |x - x*| < 0.25; HS71 is flat along its constraint
// manifold).
INSTANTIATE_TEST_SUITE_P(solvers, Hs71Test,
                         ::testing::Values(OptimumCase{"ipopt", false, 1000, 1e-6, 1e-6},
                                           OptimumCase{"nlopt:slsqp", false, 1000, 1e-6, 1e-6},
                                           OptimumCase{"nlopt:cobyla", false, 5000, 1e-4, 1e-5},
                                           OptimumCase{"nlopt:isres", false, 60000, 0.25, 5e-2}),
                         case_name);

// ---------------------------------------------------------------------------------------------
class ProductConstrainedTest : public ::testing::TestWithParam<OptimumCase> {};

TEST_P(ProductConstrainedTest, ReachesTheDerivedOptimum) {
  KEEL_REQUIRE_SOLVERS(GetParam().solver);
  const OptimumCase& c = GetParam();
  const ProductConstrained problem;
  const SolverResult r = make_solver(c.solver)->solve(problem, problem.starting_points()[0].x,
                                                      budget_options(c.max_evaluations));
  const double x_error = (r.x - ProductConstrained::optimum()).cwiseAbs().maxCoeff();
  const double f_error = std::abs(r.objective - ProductConstrained::optimal_value());
  report("product", c, r, x_error, f_error);
  EXPECT_EQ(r.status, SolverStatus::Converged) << r.message;
  EXPECT_LT(x_error, c.x_tolerance);
  EXPECT_LT(f_error, c.f_tolerance);
  EXPECT_LE(r.max_constraint_violation, 1e-6);
  expect_consistent_bookkeeping(r);
}

INSTANTIATE_TEST_SUITE_P(solvers, ProductConstrainedTest,
                         ::testing::Values(OptimumCase{"nlopt:mma", false, 2000, 1e-5, 1e-6},
                                           OptimumCase{"nlopt:ccsaq", false, 2000, 1e-5, 1e-6},
                                           OptimumCase{"ipopt", false, 1000, 1e-6, 1e-6},
                                           OptimumCase{"nlopt:slsqp", false, 1000, 1e-6, 1e-6},
                                           OptimumCase{"nlopt:cobyla", false, 5000, 1e-4, 1e-5}),
                         case_name);

}  // namespace
}  // namespace keel
