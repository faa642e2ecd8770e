// Status mapping: budgets, infeasibility, refusals, NaN/exceptions in callbacks, time limit,
// silence at verbosity 0, and the registry.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "require_solvers.hpp"
#include "solvers/monitored_problem.hpp"
#include "solvers/nlp_test_problems.hpp"
#include "solvers/problem.hpp"
#include "solvers/registry.hpp"
#include "solvers/solver.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using test::contains;
using testing::expect_refused;

using testing::Hs71;
using testing::InfeasibleLinear;
using testing::ProductConstrained;
using testing::Rosenbrock;

const Eigen::Vector2d kRosenbrockStart(-1.2, 1.0);

bool is_ceres(const std::string& name) {
  return name.rfind("ceres:", 0) == 0;
}

// Rosenbrock variant every solver accepts: Ceres gets no bounds, the others [-2, 2]^2.
Rosenbrock rosenbrock_for(const std::string& solver, Rosenbrock::Fault fault) {
  return Rosenbrock({.bounded = !is_ceres(solver), .gradient = true, .fault = fault});
}

TEST(solvers, TestProblemDerivativesMatchFiniteDifferences) {
  EXPECT_TRUE(check_derivatives(Rosenbrock(), kRosenbrockStart).passed);
  EXPECT_TRUE(check_derivatives(Hs71(), Eigen::Vector4d(1.5, 4.0, 3.5, 1.2)).passed);
  EXPECT_TRUE(check_derivatives(ProductConstrained(), Eigen::Vector3d(0.5, 3.0, 3.0)).passed);
  EXPECT_TRUE(check_derivatives(InfeasibleLinear(), Eigen::Vector2d(0.3, 0.7)).passed);
}

// ---------------------------------------------------------------------------------------------
TEST(solvers, RegistryNamesAndUnknownName) {
  // The built-in backends first, in this order, each only when built (KEEL_WITH_*, set for this
  // test target by tests/CMakeLists.txt).
  struct Backend {
    bool built;
    std::vector<std::string> names;
    const char* library;
    const char* option;
  };
  const std::vector<Backend> backends = {
      {KEEL_WITH_IPOPT != 0, {"ipopt"}, "Ipopt", "KEEL_WITH_IPOPT"},
      {KEEL_WITH_NLOPT != 0,
       {"nlopt:lbfgs", "nlopt:slsqp", "nlopt:mma", "nlopt:ccsaq", "nlopt:bobyqa", "nlopt:cobyla",
        "nlopt:neldermead", "nlopt:sbplx", "nlopt:isres", "nlopt:direct_l"},
       "NLopt",
       "KEEL_WITH_NLOPT"},
      {KEEL_WITH_CERES != 0,
       {"ceres:lbfgs", "ceres:bfgs", "ceres:ncg"},
       "Ceres",
       "KEEL_WITH_CERES"}};
  std::vector<std::string> expected;
  std::string valid;
  for (const Backend& b : backends) {
    if (!b.built) continue;
    for (const std::string& n : b.names) {
      expected.push_back(n);
      valid += (valid.empty() ? "" : ", ") + n;
    }
  }
  // A test of the same process may have registered the walk-through backend after them
  // (test_walkthrough_backend.cpp).
  std::vector<std::string> names = solver_names();
  if (names.size() > expected.size() && names.back() == "nlopt:tnewton") names.pop_back();
  EXPECT_EQ(names, expected);
  for (const std::string& name : expected) {
    EXPECT_EQ(make_solver(name)->name(), name);
    const SolverInfo& info = solver_info(name);
    EXPECT_EQ(info.name, name);
    EXPECT_EQ(info.backend, name.substr(0, name.find(':')));
    // The registry's requirements are the solver's own, and only Ipopt must be serialized.
    const SolverRequirements r = make_solver(name)->capabilities();
    EXPECT_EQ(info.requirements.needs_gradient, r.needs_gradient) << name;
    EXPECT_EQ(info.requirements.supports_bounds, r.supports_bounds) << name;
    EXPECT_EQ(info.requirements.supports_inequality_constraints, r.supports_inequality_constraints)
        << name;
    EXPECT_EQ(info.requirements.supports_equality_constraints, r.supports_equality_constraints)
        << name;
    EXPECT_EQ(info.requirements.derivative_free, r.derivative_free) << name;
    EXPECT_EQ(info.requirements.global, r.global) << name;
    EXPECT_EQ(info.thread_safe, name != "ipopt") << name;
    EXPECT_EQ(solver_not_built_reason(name), "") << name;
  }
  // A backend left out lists none of its names, and asking for one says how to build it in.
  for (const Backend& b : backends) {
    if (b.built) continue;
    for (const std::string& name : b.names) {
      EXPECT_EQ(solver_not_built_reason(name), std::string("this keel is built without ") +
                                                   b.library + " (configure with -D" + b.option +
                                                   "=ON)");
      try {
        make_solver(name);
        FAIL() << name << ": expected InvalidArgument";
      } catch (const InvalidArgument& e) {
        EXPECT_TRUE(contains(e.what(), std::string("built without ") + b.library)) << e.what();
        EXPECT_TRUE(contains(e.what(), std::string("-D") + b.option + "=ON")) << e.what();
        EXPECT_TRUE(contains(e.what(), "valid names: " + valid)) << e.what();
      }
    }
  }
  // "nlopt:magic" is unknown in every build (with NLopt, or without: then a name of NLopt's).
  EXPECT_THROW(solver_info("nlopt:magic"), InvalidArgument);
  EXPECT_THROW(solver_info("magic"), InvalidArgument);
  try {
    make_solver("magic");
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(contains(e.what(), "unknown solver 'magic'; valid names: " + valid)) << e.what();
  }
}

// NLopt recommends the problem's own initial step (shortest decimal that reads back as the same
// double); Ipopt and Ceres recommend nothing; a problem without a suggestion gets none.
TEST(solvers, RecommendedOptionsComeFromTheProblem) {
  KEEL_REQUIRE_SOLVERS("ceres:lbfgs", "ipopt", "nlopt:bobyqa", "nlopt:sbplx", "nlopt:slsqp");
  class Scaled : public testing::Rosenbrock {
   public:
    explicit Scaled(double step) : step_(step) {}
    double initial_step() const override { return step_; }

   private:
    double step_;
  };
  using Options = std::map<std::string, std::string>;
  EXPECT_EQ(recommended_options("nlopt:bobyqa", Scaled(0.1)), (Options{{"initial_step", "0.1"}}));
  EXPECT_EQ(recommended_options("nlopt:slsqp", Scaled(0.5)), (Options{{"initial_step", "0.5"}}));
  EXPECT_EQ(std::stod(recommended_options("nlopt:sbplx", Scaled(1.0 / 3.0)).at("initial_step")),
            1.0 / 3.0);
  EXPECT_TRUE(recommended_options("nlopt:bobyqa", testing::Rosenbrock()).empty());
  EXPECT_TRUE(recommended_options("ipopt", Scaled(0.1)).empty());
  EXPECT_TRUE(recommended_options("ceres:lbfgs", Scaled(0.1)).empty());
  EXPECT_THROW(recommended_options("nlopt:magic", Scaled(0.1)), InvalidArgument);
  // What NLopt recommends it accepts: the solve is not refused.
  SolverOptions o;
  o.backend_options = recommended_options("nlopt:bobyqa", Scaled(0.1));
  EXPECT_NE(make_solver("nlopt:bobyqa")->solve(Scaled(0.1), Eigen::Vector2d(-1.2, 1.0), o).status,
            SolverStatus::Refused);
}

TEST(solvers, StatusNames) {
  EXPECT_EQ(to_string(SolverStatus::Converged), "converged");
  EXPECT_EQ(to_string(SolverStatus::Stalled), "stalled");
  EXPECT_EQ(to_string(SolverStatus::MaxIterations), "max_iterations");
  EXPECT_EQ(to_string(SolverStatus::MaxTime), "max_time");
  EXPECT_EQ(to_string(SolverStatus::Infeasible), "infeasible");
  EXPECT_EQ(to_string(SolverStatus::Failed), "failed");
  EXPECT_EQ(to_string(SolverStatus::Refused), "refused");
}

// ---------------------------------------------------------------------------------------------
TEST(solvers, TinyIterationLimitIsMaxIterations) {
  for (const std::string& name : solver_names()) {
    SCOPED_TRACE(name);
    const Rosenbrock problem = rosenbrock_for(name, Rosenbrock::Fault::None);
    SolverOptions o;
    o.max_iterations = 3;
    const SolverResult r = make_solver(name)->solve(problem, kRosenbrockStart, o);
    EXPECT_EQ(r.status, SolverStatus::MaxIterations) << r.message;
    EXPECT_LE(r.iterations, 3);
    EXPECT_TRUE(std::isfinite(r.objective));
    EXPECT_EQ(r.x.size(), 2);
  }
}

TEST(solvers, EvaluationBudgetIsMaxIterations) {
  for (const std::string& name : solver_names()) {
    SCOPED_TRACE(name);
    const Rosenbrock problem = rosenbrock_for(name, Rosenbrock::Fault::None);
    SolverOptions o;
    o.max_evaluations = 5;
    const SolverResult r = make_solver(name)->solve(problem, kRosenbrockStart, o);
    EXPECT_EQ(r.status, SolverStatus::MaxIterations) << r.message;
    EXPECT_LE(r.objective_evaluations, 5);
    EXPECT_TRUE(std::isfinite(r.objective));
  }
}

TEST(solvers, IpoptDetectsInfeasibleConstraints) {
  KEEL_REQUIRE_SOLVERS("ipopt");
  const InfeasibleLinear problem;
  const SolverResult r =
      make_solver("ipopt")->solve(problem, problem.starting_points()[0].x, SolverOptions{});
  EXPECT_EQ(r.status, SolverStatus::Infeasible) << r.message;
  EXPECT_EQ(r.raw_status, "Infeasible_Problem_Detected");
  // x1 >= 1 and x1 <= 0: every point violates one of them by at least 1/2.
  EXPECT_GE(r.max_constraint_violation, 0.5 - 1e-9);
}

TEST(solvers, NoSolverCallsAnInfeasibleProblemConverged) {
  KEEL_REQUIRE_SOLVERS("ipopt", "nlopt:ccsaq", "nlopt:cobyla", "nlopt:isres", "nlopt:mma",
                       "nlopt:slsqp");
  const InfeasibleLinear unbounded;
  struct Boxed : InfeasibleLinear {
    Eigen::VectorXd lower_bounds() const override { return Eigen::VectorXd::Constant(2, -3.0); }
    Eigen::VectorXd upper_bounds() const override { return Eigen::VectorXd::Constant(2, 3.0); }
  } boxed;
  for (const std::string name :
       {"ipopt", "nlopt:slsqp", "nlopt:mma", "nlopt:ccsaq", "nlopt:cobyla", "nlopt:isres"}) {
    SCOPED_TRACE(name);
    SolverOptions o;
    o.max_evaluations = 20000;
    o.max_iterations = 20000;
    const Problem& p =
        name == std::string("nlopt:isres") ? static_cast<const Problem&>(boxed) : unbounded;
    const SolverResult r = make_solver(name)->solve(p, Eigen::Vector2d(0.3, 0.3), o);
    EXPECT_NE(r.status, SolverStatus::Converged) << r.message;
    EXPECT_NE(r.status, SolverStatus::Refused) << r.message;
    EXPECT_GE(r.max_constraint_violation, 0.5 - 1e-9);
  }
}

// ---------------------------------------------------------------------------------------------
TEST(solvers, CeresRefusesBoundsAndConstraints) {
  KEEL_REQUIRE_SOLVERS("ceres:bfgs", "ceres:lbfgs", "ceres:ncg");
  for (const std::string name : {"ceres:lbfgs", "ceres:bfgs", "ceres:ncg"}) {
    SCOPED_TRACE(name);
    const auto solver = make_solver(name);
    expect_refused(solver->solve(Rosenbrock({.bounded = true}), kRosenbrockStart, {}),
                   "does not support bounds");
    expect_refused(solver->solve(InfeasibleLinear(), Eigen::Vector2d(0.3, 0.3), {}),
                   "does not support inequality constraints");
    EXPECT_FALSE(solver->unsupported_reason(Hs71()).empty());
    EXPECT_TRUE(solver->unsupported_reason(Rosenbrock()).empty());
  }
}

TEST(solvers, GradientSolversRefuseProblemsWithoutGradient) {
  KEEL_REQUIRE_SOLVERS("nlopt:direct_l");
  const Rosenbrock no_gradient({.bounded = true, .gradient = false});
  const Rosenbrock no_gradient_unbounded({.bounded = false, .gradient = false});
  for (const std::string& name : solver_names()) {
    SCOPED_TRACE(name);
    const auto solver = make_solver(name);
    const Problem& p = is_ceres(name) ? no_gradient_unbounded : no_gradient;
    if (solver->capabilities().needs_gradient) {
      expect_refused(solver->solve(p, kRosenbrockStart, {}), "no analytic gradient");
    } else {
      EXPECT_TRUE(solver->unsupported_reason(p).empty()) << solver->unsupported_reason(p);
    }
  }
  // Without a gradient, DIRECT-L refines with BOBYQA.
  SolverOptions o;
  o.max_evaluations = o.max_iterations = 4000;
  const SolverResult r = make_solver("nlopt:direct_l")->solve(no_gradient, kRosenbrockStart, o);
  EXPECT_EQ(r.status, SolverStatus::Converged) << r.message;
  EXPECT_TRUE(contains(r.raw_status, "LN_BOBYQA")) << r.raw_status;
  EXPECT_EQ(r.gradient_evaluations, 0);
  EXPECT_LT((r.x - Eigen::Vector2d(1.0, 1.0)).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(solvers, GlobalMethodsNeedFiniteBounds) {
  KEEL_REQUIRE_SOLVERS("nlopt:direct_l", "nlopt:isres");
  for (const std::string name : {"nlopt:isres", "nlopt:direct_l"}) {
    SCOPED_TRACE(name);
    expect_refused(make_solver(name)->solve(Rosenbrock(), kRosenbrockStart, {}),
                   "needs finite bounds");
  }
}

TEST(solvers, RefusesConstraintKindsItCannotHandle) {
  KEEL_REQUIRE_SOLVERS("nlopt:bobyqa", "nlopt:ccsaq", "nlopt:direct_l", "nlopt:lbfgs", "nlopt:mma",
                       "nlopt:neldermead", "nlopt:sbplx");
  const Hs71 hs71;
  for (const std::string name : {"nlopt:mma", "nlopt:ccsaq"}) {
    SCOPED_TRACE(name);
    expect_refused(make_solver(name)->solve(hs71, hs71.starting_points()[0].x, {}),
                   "has equality constraint 1 (c = 40) and this solver does not support equality");
  }
  for (const std::string name :
       {"nlopt:lbfgs", "nlopt:bobyqa", "nlopt:neldermead", "nlopt:sbplx", "nlopt:direct_l"}) {
    SCOPED_TRACE(name);
    expect_refused(make_solver(name)->solve(hs71, hs71.starting_points()[0].x, {}),
                   "has inequality constraint 0 (c in [25, inf]) and this solver does not support");
  }
  expect_refused(
      make_solver("nlopt:lbfgs")->solve(ProductConstrained(), Eigen::Vector3d(1, 1, 1), {}),
      "does not support inequality constraints");
}

TEST(solvers, RefusesUnknownOrInvalidBackendOptions) {
  KEEL_REQUIRE_SOLVERS("ceres:bfgs", "ceres:lbfgs", "ceres:ncg", "ipopt", "nlopt:cobyla",
                       "nlopt:lbfgs", "nlopt:slsqp");
  const Rosenbrock bounded({.bounded = true});
  const Rosenbrock unbounded;
  struct Case {
    std::string solver, key, value, message;
  };
  const std::vector<Case> cases = {
      {"ipopt", "no_such_option", "1", "unknown Ipopt option 'no_such_option'"},
      {"ipopt", "max_iter", "many", "Ipopt option 'max_iter': invalid value 'many'"},
      {"ipopt", "mu_strategy", "psychic", "Ipopt option 'mu_strategy': invalid value"},
      {"nlopt:slsqp", "ftol_rell", "1e-6", "unknown NLopt option 'ftol_rell'"},
      {"nlopt:lbfgs", "vector_storage", "-3", "NLopt option 'vector_storage': invalid value"},
      {"nlopt:cobyla", "global_evaluations", "10", "applies to nlopt:direct_l only"},
      {"ceres:lbfgs", "max_lbfgs_rnak", "5", "unknown Ceres option 'max_lbfgs_rnak'"},
      {"ceres:ncg", "line_search_type", "FOO", "Ceres option 'line_search_type'"},
      {"ceres:bfgs", "line_search_type", "ARMIJO", "invalid Ceres options"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.solver + " " + c.key);
    SolverOptions o;
    o.backend_options[c.key] = c.value;
    const Problem& p = is_ceres(c.solver) ? static_cast<const Problem&>(unbounded) : bounded;
    expect_refused(make_solver(c.solver)->solve(p, kRosenbrockStart, o), c.message);
  }
}

TEST(solvers, RefusesBadStartAndOptions) {
  KEEL_REQUIRE_SOLVERS("ipopt");
  const auto solver = make_solver("ipopt");
  expect_refused(solver->solve(Rosenbrock(), Eigen::Vector3d(0, 0, 0), {}),
                 "x0 has 3 entries, expected 2");
  expect_refused(solver->solve(Rosenbrock(), Eigen::Vector2d(NAN, 0), {}), "NaN/Inf");
  SolverOptions o;
  o.tolerance = -1.0;
  expect_refused(solver->solve(Rosenbrock(), kRosenbrockStart, o), "tolerance must be positive");
  o = {};
  o.time_limit = -1.0;
  expect_refused(solver->solve(Rosenbrock(), kRosenbrockStart, o), "time_limit");
}

TEST(solvers, ValidBackendOptionsAreApplied) {
  KEEL_REQUIRE_SOLVERS("ceres:lbfgs", "ipopt", "nlopt:lbfgs");
  SolverOptions o;
  o.backend_options["max_iter"] = "2";  // overrides max_iterations = 1000
  SolverResult r = make_solver("ipopt")->solve(Rosenbrock(), kRosenbrockStart, o);
  EXPECT_EQ(r.status, SolverStatus::MaxIterations) << r.message;
  EXPECT_EQ(r.iterations, 2);

  o.backend_options = {{"stopval", "0.5"}};  // f(-1.2, 1) = 24.2; stop once f <= 0.5
  r = make_solver("nlopt:lbfgs")->solve(Rosenbrock(), kRosenbrockStart, o);
  EXPECT_EQ(r.raw_status, "NLOPT_STOPVAL_REACHED");
  EXPECT_LE(r.objective, 0.5);

  o.backend_options = {{"max_lbfgs_rank", "3"}, {"line_search_type", "WOLFE"}};
  r = make_solver("ceres:lbfgs")->solve(Rosenbrock(), kRosenbrockStart, o);
  EXPECT_EQ(r.status, SolverStatus::Converged) << r.message;
}

// ---------------------------------------------------------------------------------------------
TEST(solvers, NanObjectiveIsFailed) {
  for (const std::string& name : solver_names()) {
    SCOPED_TRACE(name);
    const Rosenbrock problem = rosenbrock_for(name, Rosenbrock::Fault::NaN);
    SolverOptions o;
    o.max_evaluations = o.max_iterations = 20000;
    const SolverResult r = make_solver(name)->solve(problem, kRosenbrockStart, o);
    EXPECT_EQ(r.status, SolverStatus::Failed) << r.message;
    EXPECT_TRUE(contains(r.message, "objective returned nan")) << r.message;
  }
}

TEST(solvers, ExceptionInObjectiveIsFailedWithMessage) {
  for (const std::string& name : solver_names()) {
    SCOPED_TRACE(name);
    const Rosenbrock problem = rosenbrock_for(name, Rosenbrock::Fault::Throw);
    SolverOptions o;
    o.max_evaluations = o.max_iterations = 20000;
    const SolverResult r = make_solver(name)->solve(problem, kRosenbrockStart, o);
    EXPECT_EQ(r.status, SolverStatus::Failed) << r.message;
    EXPECT_TRUE(contains(r.message, "objective threw at evaluation")) << r.message;
    EXPECT_TRUE(contains(r.message, "rosenbrock exploded")) << r.message;
    EXPECT_GT(r.objective_evaluations, 0);
  }
}

TEST(solvers, ExceptionInConstraintsIsFailed) {
  KEEL_REQUIRE_SOLVERS("ipopt", "nlopt:cobyla", "nlopt:isres", "nlopt:slsqp");
  struct BrokenConstraints : Hs71 {
    Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>&) const override {
      throw std::runtime_error("constraint model broke");
    }
  } problem;
  for (const std::string name : {"ipopt", "nlopt:slsqp", "nlopt:cobyla", "nlopt:isres"}) {
    SCOPED_TRACE(name);
    const SolverResult r = make_solver(name)->solve(problem, problem.starting_points()[0].x, {});
    EXPECT_EQ(r.status, SolverStatus::Failed) << r.message;
    EXPECT_TRUE(contains(r.message, "constraints threw at evaluation 1: constraint model broke"))
        << r.message;
    EXPECT_TRUE(std::isnan(r.max_constraint_violation));
  }
}

TEST(solvers, TimeLimitIsMaxTime) {
  for (const std::string& name : solver_names()) {
    SCOPED_TRACE(name);
    const Rosenbrock problem = rosenbrock_for(name, Rosenbrock::Fault::Slow);  // 2 ms per f
    SolverOptions o;
    o.time_limit = 0.02;
    o.max_evaluations = o.max_iterations = 100000;
    const SolverResult r = make_solver(name)->solve(problem, kRosenbrockStart, o);
    EXPECT_EQ(r.status, SolverStatus::MaxTime) << r.message;
    EXPECT_LT(r.wall_time_seconds, 0.5);
    EXPECT_LT(r.objective_evaluations, 20);  // 0.02 s / 2 ms, plus slack
    EXPECT_TRUE(std::isfinite(r.objective));
  }
}

// ---------------------------------------------------------------------------------------------
TEST(solvers, SilentAtVerbosityZero) {
  const Rosenbrock rosenbrock;
  const Hs71 hs71;
  for (const std::string& name : registered_solvers({"ipopt", "nlopt:slsqp", "ceres:lbfgs"})) {
    SCOPED_TRACE(name);
    ::testing::internal::CaptureStdout();
    ::testing::internal::CaptureStderr();
    const Problem& p = is_ceres(name) ? static_cast<const Problem&>(rosenbrock) : hs71;
    const SolverResult r = make_solver(name)->solve(p, p.starting_points()[0].x, {});
    const std::string out = ::testing::internal::GetCapturedStdout();
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(r.status, SolverStatus::Converged) << r.message;
    EXPECT_EQ(out, "");
    EXPECT_EQ(err, "");
  }
}

TEST(solvers, MonitorCountsHistoryCacheAndBudget) {
  SolverOptions o;
  o.max_evaluations = 3;
  const Hs71 hs71;
  MonitoredProblem m(hs71, o, std::chrono::steady_clock::now());
  const Eigen::Vector4d a(1, 5, 5, 1), b(1, 4.7429994, 3.8211503, 1.3794082);
  double f = 0.0;
  ASSERT_TRUE(m.objective(b, f));
  ASSERT_TRUE(m.objective(a, f));
  EXPECT_DOUBLE_EQ(f, 16.0);  // 1 * 1 * (1 + 5 + 5) + 5 (infeasible: sum of squares is 52)
  ASSERT_TRUE(m.objective(b, f));
  EXPECT_EQ(m.history(), (std::vector<double>{hs71.objective(b), 16.0, 16.0}));
  Eigen::VectorXd c(2);
  ASSERT_TRUE(m.constraints(a, c));
  ASSERT_TRUE(m.constraints(a, c));  // same x: cached
  EXPECT_EQ(m.constraint_evaluations(), 1);
  EXPECT_DOUBLE_EQ(c[0], 25.0);
  EXPECT_DOUBLE_EQ(c[1], 52.0);
  EXPECT_FALSE(m.objective(b, f));  // 4th evaluation: over budget
  EXPECT_EQ(m.stop_reason(), StopReason::EvaluationBudget);
  EXPECT_EQ(m.objective_evaluations(), 3);
  EXPECT_FALSE(m.keep_going());
}

}  // namespace
}  // namespace keel
