// The solver backend of docs/add-a-solver.md, exactly as the document shows it: NLopt's
// preconditioned truncated Newton method with restarts (NLOPT_LD_TNEWTON_PRECOND_RESTART, which
// keel's registry does not offer) wrapped as a SolverBase. The code between the
// "walkthrough:begin/end" markers appears verbatim in the document
// (WalkthroughBackend.DocumentShowsThisCode checks it).
//
// The class lives in this test only; one test registers it at run time with one line
// (register_solver), as a user's own backend would be, and uses it by name. The tests put it
// through the checks every registered backend passes (test_solvers_optima.cpp,
// test_solvers_status.cpp): the Rosenbrock minimizer, budgets -> max_iterations, NaN -> failed,
// exceptions -> failed, time limit -> max_time, refusals when the problem needs what the backend
// lacks, silence, and multi-start. NLopt comes in through keel_solvers, which links it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <nlopt.h>

#include "base/error.hpp"
#include "solvers/monitored_problem.hpp"
#include "solvers/multistart.hpp"
#include "solvers/nlp_test_problems.hpp"
#include "solvers/registry.hpp"
#include "solvers/solver.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using test::contains;
using testing::expect_refused;

// walkthrough:begin backend
/// NLopt's LD_TNEWTON_PRECOND_RESTART (Dembo-Steihaug truncated Newton, L-BFGS preconditioner,
/// steepest-descent restarts; Luksan's code) behind keel::Solver: gradient needed, bounds
/// supported, no general constraints. One iteration = one objective evaluation, as for every
/// NLopt backend. backend_options: "vector_storage" (preconditioner memory, integer >= 1).
class NloptTruncatedNewton final : public SolverBase {
 public:
  std::string name() const override { return "nlopt:tnewton"; }
  SolverRequirements capabilities() const override {
    return {.needs_gradient = true, .supports_bounds = true};
  }

 protected:
  std::string check_backend_options(const Problem&, const SolverOptions& options) const override {
    for (const auto& [key, value] : options.backend_options) {
      if (key != "vector_storage") {
        return "unknown NLopt option '" + key + "' (accepted: vector_storage)";
      }
      if (vector_storage(value) == 0) {
        return "NLopt option 'vector_storage': invalid value '" + value + "' (expected >= 1)";
      }
    }
    return "";
  }

  BackendResult run(MonitoredProblem& problem, const Eigen::VectorXd& x0,
                    const SolverOptions& options) const override {
    const unsigned n = static_cast<unsigned>(x0.size());
    std::unique_ptr<nlopt_opt_s, void (*)(nlopt_opt)> opt(
        nlopt_create(NLOPT_LD_TNEWTON_PRECOND_RESTART, n), nlopt_destroy);
    BackendResult out;
    out.x = x0;
    if (!opt) {
      out.raw_status = "NLOPT_OUT_OF_MEMORY";
      out.message = "nlopt_create failed";
      return out;  // status Failed
    }
    const Eigen::VectorXd lb = problem.problem().lower_bounds();
    const Eigen::VectorXd ub = problem.problem().upper_bounds();
    nlopt_set_lower_bounds(opt.get(), lb.data());
    nlopt_set_upper_bounds(opt.get(), ub.data());
    // Every evaluation goes through the monitor; when it says stop, tell NLopt to stop.
    struct Context {
      MonitoredProblem* problem;
      nlopt_opt opt;
    } context{&problem, opt.get()};
    nlopt_set_min_objective(
        opt.get(),
        [](unsigned size, const double* x, double* grad, void* data) -> double {
          auto& c = *static_cast<Context*>(data);
          const Eigen::Map<const Eigen::VectorXd> xv(x, size);
          double f = 0.0;
          bool ok = c.problem->objective(xv, f);
          if (ok && grad != nullptr) {
            Eigen::Map<Eigen::VectorXd> g(grad, size);
            ok = c.problem->gradient(xv, g);
          }
          if (ok) return f;
          nlopt_force_stop(c.opt);
          if (grad != nullptr) std::fill(grad, grad + size, 0.0);
          return HUGE_VAL;
        },
        &context);
    // SolverOptions -> NLopt's stopping rules. The monitor enforces the same budget (NLopt may
    // overrun maxeval by one) and the time limit at every evaluation.
    const long budget = std::min<long>(options.max_iterations, options.max_evaluations);
    problem.limit_evaluations(budget);
    nlopt_set_ftol_rel(opt.get(), options.tolerance);
    nlopt_set_xtol_rel(opt.get(), options.tolerance);
    nlopt_set_maxeval(opt.get(), static_cast<int>(std::min<long>(budget, 2000000000L)));
    if (options.time_limit > 0.0) {
      nlopt_set_maxtime(opt.get(), std::max(options.time_limit - problem.elapsed_seconds(), 1e-6));
    }
    if (const auto it = options.backend_options.find("vector_storage");
        it != options.backend_options.end()) {
      nlopt_set_vector_storage(opt.get(), vector_storage(it->second));
    }

    double f = 0.0;
    const nlopt_result r = nlopt_optimize(opt.get(), out.x.data(), &f);
    out.iterations = static_cast<int>(problem.objective_evaluations());
    const char* result_name = nlopt_result_to_string(r);  // "FTOL_REACHED", ...
    out.raw_status = std::string("NLOPT_") + (result_name != nullptr ? result_name : "UNKNOWN");
    // The library's outcome -> keel's status. A FORCED_STOP from the monitor is re-mapped by
    // SolverBase (Failed / MaxTime / MaxIterations by the monitor's reason).
    switch (r) {
      case NLOPT_SUCCESS:
      case NLOPT_STOPVAL_REACHED:
      case NLOPT_FTOL_REACHED:
      case NLOPT_XTOL_REACHED:
        out.status = SolverStatus::Converged;
        break;
      case NLOPT_MAXEVAL_REACHED:
        out.status = SolverStatus::MaxIterations;
        break;
      case NLOPT_MAXTIME_REACHED:
        out.status = SolverStatus::MaxTime;
        break;
      case NLOPT_ROUNDOFF_LIMITED:
        out.status = SolverStatus::Stalled;
        break;
      default:  // FAILURE, INVALID_ARGS, OUT_OF_MEMORY, FORCED_STOP
        out.status = SolverStatus::Failed;
        break;
    }
    const char* error = nlopt_get_errmsg(opt.get());
    out.message = "LD_TNEWTON_PRECOND_RESTART: " + out.raw_status +
                  (error != nullptr ? std::string(" (") + error + ")" : std::string());
    return out;
  }

 private:
  /// The integer in `text` if it is one in [1, 10^6], else 0.
  static unsigned vector_storage(const std::string& text) {
    if (text.empty() || text.size() > 7 ||
        !std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); })) {
      return 0;
    }
    const unsigned long value = std::stoul(text);
    return value <= 1000000 ? static_cast<unsigned>(value) : 0;
  }
};
// walkthrough:end backend

using testing::Hs71;
using testing::ProductConstrained;
using testing::Rosenbrock;

const Eigen::Vector2d kStart(-1.2, 1.0);

// Before the one registration line the name is unknown; after it, the registry knows the solver
// without constructing one (requirements, backend, thread safety, no recommended options) and
// makes it by name; a second registration of the name is refused.
TEST(WalkthroughBackend, OneLineRegistersItByName) {
  const auto known = [] {
    const std::vector<std::string> names = solver_names();
    return std::find(names.begin(), names.end(), "nlopt:tnewton") != names.end();
  };
  if (!known()) {
    EXPECT_THROW(make_solver("nlopt:tnewton"), InvalidArgument);
    // walkthrough:begin register
    register_solver([] { return std::make_unique<NloptTruncatedNewton>(); });
    // walkthrough:end register
  }
  ASSERT_TRUE(known());
  EXPECT_EQ(solver_names().back(), "nlopt:tnewton");
  const SolverInfo& info = solver_info("nlopt:tnewton");
  EXPECT_EQ(info.backend, "nlopt");
  EXPECT_TRUE(info.requirements.needs_gradient);
  EXPECT_TRUE(info.requirements.supports_bounds);
  EXPECT_FALSE(info.requirements.supports_inequality_constraints);
  EXPECT_TRUE(info.thread_safe);
  EXPECT_TRUE(recommended_options("nlopt:tnewton", Rosenbrock()).empty());
  const std::unique_ptr<Solver> solver = make_solver("nlopt:tnewton");
  const SolverResult r = solver->solve(Rosenbrock(), kStart, SolverOptions{});
  EXPECT_EQ(r.status, SolverStatus::Converged) << r.message;
  EXPECT_EQ(r.solver, "nlopt:tnewton");
  EXPECT_LT((r.x - Eigen::Vector2d(1.0, 1.0)).norm(), 1e-4);
  try {
    register_solver([] { return std::make_unique<NloptTruncatedNewton>(); });
    FAIL() << "a second registration of the name was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(contains(e.what(), "'nlopt:tnewton' is already registered")) << e.what();
  }
}

// A registration whose name disagrees with the solver's own, or that has no factory, is refused.
TEST(WalkthroughBackend, InconsistentRegistrationsAreRefused) {
  RegisteredSolver wrong;
  wrong.info.name = "nlopt:not-tnewton";
  wrong.make = [] { return std::make_unique<NloptTruncatedNewton>(); };
  EXPECT_THROW(register_solver(wrong), InvalidArgument);
  RegisteredSolver empty;
  empty.info.name = "nlopt:nothing";
  EXPECT_THROW(register_solver(empty), InvalidArgument);
  EXPECT_THROW(register_solver(SolverFactory{}), InvalidArgument);
  const std::vector<std::string> names = solver_names();
  EXPECT_EQ(std::find(names.begin(), names.end(), "nlopt:not-tnewton"), names.end());
  EXPECT_EQ(std::find(names.begin(), names.end(), "nlopt:nothing"), names.end());
}

// Rosenbrock: unique minimizer (1, 1), f* = 0; the same tolerances as the registered gradient
// backends (|x - x*| < 1e-4, |f| < 1e-8), with and without the box [-2, 2]^2.
TEST(WalkthroughBackend, ReachesTheRosenbrockMinimizer) {
  const NloptTruncatedNewton solver;
  for (const bool bounded : {false, true}) {
    SCOPED_TRACE(bounded ? "bounded" : "unbounded");
    const Rosenbrock problem({.bounded = bounded});
    const SolverResult r = solver.solve(problem, kStart, {});
    EXPECT_EQ(r.status, SolverStatus::Converged) << r.message;
    EXPECT_EQ(r.solver, "nlopt:tnewton");
    EXPECT_LT((r.x - Eigen::Vector2d(1.0, 1.0)).cwiseAbs().maxCoeff(), 1e-4) << r.x.transpose();
    EXPECT_LT(r.objective, 1e-8);
    EXPECT_EQ(r.max_constraint_violation, 0.0);
    // Bookkeeping done by SolverBase: one history entry per evaluation, non-increasing.
    EXPECT_GT(r.objective_evaluations, 0);
    EXPECT_EQ(static_cast<long>(r.history.size()), r.objective_evaluations);
    EXPECT_TRUE(std::is_sorted(r.history.rbegin(), r.history.rend()));
    EXPECT_EQ(r.iterations, r.objective_evaluations);
    EXPECT_TRUE(r.raw_status == "NLOPT_SUCCESS" || r.raw_status == "NLOPT_FTOL_REACHED" ||
                r.raw_status == "NLOPT_XTOL_REACHED")
        << r.raw_status;
  }
}

// A minimizer on the boundary: Rosenbrock on [-2, 0.5] x [-2, 2]. On x1 = 0.5 the minimum over
// x2 is at x2 = x1^2 = 0.25 (f = 0.25); for x1 < 0.5, min over x2 gives (1 - x1)^2 > 0.25.
TEST(WalkthroughBackend, HonoursBoundsAtAnActiveBound) {
  struct Clipped : Rosenbrock {
    Eigen::VectorXd lower_bounds() const override { return Eigen::Vector2d(-2.0, -2.0); }
    Eigen::VectorXd upper_bounds() const override { return Eigen::Vector2d(0.5, 2.0); }
  } problem;
  const SolverResult r = NloptTruncatedNewton().solve(problem, kStart, {});
  EXPECT_EQ(r.status, SolverStatus::Converged) << r.message;
  EXPECT_LT((r.x - Eigen::Vector2d(0.5, 0.25)).cwiseAbs().maxCoeff(), 1e-4) << r.x.transpose();
  EXPECT_NEAR(r.objective, 0.25, 1e-8);
  EXPECT_LE(r.x[0], 0.5);
}

TEST(WalkthroughBackend, BudgetsAreMaxIterations) {
  const NloptTruncatedNewton solver;
  SolverOptions o;
  o.max_iterations = 3;
  SolverResult r = solver.solve(Rosenbrock(), kStart, o);
  EXPECT_EQ(r.status, SolverStatus::MaxIterations) << r.message;
  EXPECT_LE(r.iterations, 3);
  EXPECT_TRUE(std::isfinite(r.objective));

  o = {};
  o.max_evaluations = 5;
  r = solver.solve(Rosenbrock(), kStart, o);
  EXPECT_EQ(r.status, SolverStatus::MaxIterations) << r.message;
  EXPECT_LE(r.objective_evaluations, 5);
  EXPECT_TRUE(std::isfinite(r.objective));
}

TEST(WalkthroughBackend, NanObjectiveIsFailed) {
  const Rosenbrock problem({.fault = Rosenbrock::Fault::NaN});  // NaN once x1 > 0.5
  const SolverResult r = NloptTruncatedNewton().solve(problem, kStart, {});
  EXPECT_EQ(r.status, SolverStatus::Failed) << r.message;
  EXPECT_TRUE(contains(r.message, "objective returned nan")) << r.message;
}

TEST(WalkthroughBackend, ExceptionInObjectiveIsFailedWithMessage) {
  const Rosenbrock problem({.fault = Rosenbrock::Fault::Throw});  // throws once x1 > 0.5
  const SolverResult r = NloptTruncatedNewton().solve(problem, kStart, {});
  EXPECT_EQ(r.status, SolverStatus::Failed) << r.message;
  EXPECT_TRUE(contains(r.message, "objective threw at evaluation")) << r.message;
  EXPECT_TRUE(contains(r.message, "rosenbrock exploded")) << r.message;
  EXPECT_GT(r.objective_evaluations, 0);
}

TEST(WalkthroughBackend, TimeLimitIsMaxTime) {
  const Rosenbrock problem({.fault = Rosenbrock::Fault::Slow});  // 2 ms per evaluation
  SolverOptions o;
  o.time_limit = 0.02;
  const SolverResult r = NloptTruncatedNewton().solve(problem, kStart, o);
  EXPECT_EQ(r.status, SolverStatus::MaxTime) << r.message;
  EXPECT_LT(r.wall_time_seconds, 0.5);
  EXPECT_LT(r.objective_evaluations, 20);  // 0.02 s / 2 ms, plus slack
  EXPECT_TRUE(std::isfinite(r.objective));
}

TEST(WalkthroughBackend, RefusesWhatItCannotDo) {
  const NloptTruncatedNewton solver;
  expect_refused(solver.solve(Rosenbrock({.gradient = false}), kStart, {}), "no analytic gradient");
  const Hs71 hs71;
  expect_refused(solver.solve(hs71, hs71.starting_points()[0].x, {}),
                 "has inequality constraint 0 (c in [25, inf]) and this solver does not support");
  expect_refused(solver.solve(ProductConstrained(), Eigen::Vector3d(0.5, 3.0, 3.0), {}),
                 "does not support inequality constraints");
  // The reason is available before solving (benchmark runners list refusals with it).
  EXPECT_FALSE(solver.unsupported_reason(hs71).empty());
  EXPECT_TRUE(solver.unsupported_reason(Rosenbrock()).empty());

  SolverOptions o;
  o.backend_options["ftol_rell"] = "1e-6";
  expect_refused(solver.solve(Rosenbrock(), kStart, o), "unknown NLopt option 'ftol_rell'");
  o.backend_options = {{"vector_storage", "-3"}};
  expect_refused(solver.solve(Rosenbrock(), kStart, o),
                 "NLopt option 'vector_storage': invalid value '-3'");
  o.backend_options = {{"vector_storage", "5"}};
  EXPECT_EQ(solver.solve(Rosenbrock(), kStart, o).status, SolverStatus::Converged);
}

TEST(WalkthroughBackend, SilentAtVerbosityZero) {
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const SolverResult r = NloptTruncatedNewton().solve(Rosenbrock(), kStart, {});
  const std::string out = ::testing::internal::GetCapturedStdout();
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(r.status, SolverStatus::Converged) << r.message;
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
}

// The new backend drops into the multi-start driver like any registered one.
TEST(WalkthroughBackend, WorksWithMultiStart) {
  const NloptTruncatedNewton solver;
  const Rosenbrock problem({.bounded = true});
  const std::vector<StartingPoint> starts{{"classic", Eigen::Vector2d(-1.2, 1.0)},
                                          {"far", Eigen::Vector2d(2.0, -2.0)}};
  const MultiStartResult result = multi_start(solver, problem, starts, {});
  ASSERT_EQ(result.runs.size(), 2u);
  for (const MultiStartRun& run : result.runs) {
    EXPECT_TRUE(run.accepted) << run.start << ": " << run.result.message;
    EXPECT_LT((run.result.x - Eigen::Vector2d(1.0, 1.0)).cwiseAbs().maxCoeff(), 1e-4);
  }
  ASSERT_NE(result.best_run(), nullptr);
  EXPECT_LT(result.best_run()->result.objective, 1e-8);
}

// The backend class between the "walkthrough:begin backend" and "walkthrough:end backend"
// markers of this file appears unchanged in a ```cpp block of docs/add-a-solver.md.
TEST(WalkthroughBackend, DocumentShowsThisCode) {
  for (const char* block : {"backend", "register"}) {
    EXPECT_EQ(test::walkthrough_mismatch("tests/solvers/test_walkthrough_backend.cpp",
                                         "docs/add-a-solver.md", block),
              "");
  }
}

}  // namespace
}  // namespace keel
