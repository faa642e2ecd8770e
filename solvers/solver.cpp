#include "solvers/solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "base/interrupt.hpp"
#include "solvers/monitored_problem.hpp"
#include "solvers/registry.hpp"

namespace keel {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string interval(double lo, double hi) {
  // One stream, not "[" + string: GCC 12 at -O3 reports a false -Wrestrict on the latter.
  std::ostringstream s;
  s << '[' << lo << ", " << hi << ']';
  return s.str();
}

// Sizes and ordering of the bounds the problem declares; empty if consistent.
std::string definition_error(const Problem& p) {
  const Eigen::Index n = p.dimension();
  if (n < 1) return "problem '" + p.name() + "' has dimension " + std::to_string(n);
  const Eigen::VectorXd lb = p.lower_bounds(), ub = p.upper_bounds();
  if (lb.size() != n || ub.size() != n) {
    return "problem '" + p.name() + "': bounds have " + std::to_string(lb.size()) + "/" +
           std::to_string(ub.size()) + " entries, expected " + std::to_string(n);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (std::isnan(lb[i]) || std::isnan(ub[i]) || lb[i] > ub[i]) {
      return "problem '" + p.name() + "': bounds of x[" + std::to_string(i) + "] are " +
             interval(lb[i], ub[i]);
    }
  }
  const Eigen::Index m = p.constraint_count();
  if (m < 0) return "problem '" + p.name() + "' has a negative constraint count";
  if (m == 0) return "";
  const Eigen::VectorXd cl = p.constraint_lower_bounds(), cu = p.constraint_upper_bounds();
  if (cl.size() != m || cu.size() != m) {
    return "problem '" + p.name() + "': constraint bounds have " + std::to_string(cl.size()) + "/" +
           std::to_string(cu.size()) + " entries, expected " + std::to_string(m);
  }
  for (Eigen::Index i = 0; i < m; ++i) {
    if (std::isnan(cl[i]) || std::isnan(cu[i]) || cl[i] > cu[i] ||
        cl[i] == std::numeric_limits<double>::infinity() ||
        cu[i] == -std::numeric_limits<double>::infinity()) {
      return "problem '" + p.name() + "': bounds of constraint " + std::to_string(i) + " are " +
             interval(cl[i], cu[i]);
    }
  }
  return "";
}

std::string options_error(const SolverOptions& o) {
  if (!(std::isfinite(o.tolerance) && o.tolerance > 0.0)) {
    return "tolerance must be positive and finite, got " + fmt(o.tolerance);
  }
  if (o.max_iterations < 1) {
    return "max_iterations must be >= 1, got " + std::to_string(o.max_iterations);
  }
  if (o.max_evaluations < 1) {
    return "max_evaluations must be >= 1, got " + std::to_string(o.max_evaluations);
  }
  if (!(std::isfinite(o.time_limit) && o.time_limit >= 0.0)) {
    return "time_limit must be >= 0 (0 = none) and finite, got " + fmt(o.time_limit);
  }
  if (!(std::isfinite(o.feasibility_tolerance) && o.feasibility_tolerance > 0.0)) {
    return "feasibility_tolerance must be positive and finite, got " + fmt(o.feasibility_tolerance);
  }
  if (o.verbosity < 0) return "verbosity must be >= 0, got " + std::to_string(o.verbosity);
  return "";
}

double violation(const Eigen::VectorXd& v, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    worst = std::max({worst, lo[i] - v[i], v[i] - hi[i]});
  }
  return worst;
}

}  // namespace

std::string to_string(SolverStatus status) {
  switch (status) {
    case SolverStatus::Converged:
      return "converged";
    case SolverStatus::Stalled:
      return "stalled";
    case SolverStatus::MaxIterations:
      return "max_iterations";
    case SolverStatus::MaxTime:
      return "max_time";
    case SolverStatus::Infeasible:
      return "infeasible";
    case SolverStatus::Failed:
      return "failed";
    case SolverStatus::Refused:
      return "refused";
  }
  return "unknown";
}

std::string unsupported_reason(const SolverRequirements& req, const Problem& p) {
  if (std::string e = definition_error(p); !e.empty()) return e;
  const ProblemCapabilities caps = p.capabilities();
  const Eigen::Index n = p.dimension(), m = p.constraint_count();
  if (req.needs_gradient && !caps.gradient) {
    return "problem '" + p.name() +
           "' has no analytic gradient (capabilities().gradient is false) and this solver needs "
           "one";
  }
  if (req.needs_gradient && m > 0 && !caps.constraint_jacobian) {
    return "problem '" + p.name() +
           "' has constraints but no constraint Jacobian (capabilities().constraint_jacobian is "
           "false) and this solver needs one";
  }
  const Eigen::VectorXd lb = p.lower_bounds(), ub = p.upper_bounds();
  for (Eigen::Index i = 0; i < n; ++i) {
    const bool finite_bound = std::isfinite(lb[i]) || std::isfinite(ub[i]);
    if (finite_bound && !req.supports_bounds) {
      return "problem '" + p.name() + "' bounds x[" + std::to_string(i) + "] to " +
             interval(lb[i], ub[i]) + " and this solver does not support bounds";
    }
    if (req.global && !(std::isfinite(lb[i]) && std::isfinite(ub[i]))) {
      return "global method needs finite bounds on every variable, but problem '" + p.name() +
             "' has x[" + std::to_string(i) + "] in " + interval(lb[i], ub[i]);
    }
  }
  if (m > 0) {
    const Eigen::VectorXd cl = p.constraint_lower_bounds(), cu = p.constraint_upper_bounds();
    for (Eigen::Index i = 0; i < m; ++i) {
      if (cl[i] == cu[i]) {
        if (!req.supports_equality_constraints) {
          return "problem '" + p.name() + "' has equality constraint " + std::to_string(i) +
                 " (c = " + fmt(cl[i]) + ") and this solver does not support equality constraints";
        }
      } else if (std::isfinite(cl[i]) || std::isfinite(cu[i])) {
        if (!req.supports_inequality_constraints) {
          return "problem '" + p.name() + "' has inequality constraint " + std::to_string(i) +
                 " (c in " + interval(cl[i], cu[i]) +
                 ") and this solver does not support inequality constraints";
        }
      }
    }
  }
  return "";
}

std::string Solver::unsupported_reason(const Problem& problem) const {
  return keel::unsupported_reason(capabilities(), problem);
}

std::string SolverBase::check_backend_options(const Problem&, const SolverOptions& options) const {
  if (options.backend_options.empty()) return "";
  return "unknown backend option '" + options.backend_options.begin()->first +
         "' (this solver accepts none)";
}

SolverResult SolverBase::solve(const Problem& problem, const Eigen::VectorXd& x0,
                               const SolverOptions& options) const {
  const auto start = std::chrono::steady_clock::now();
  SolverResult r;
  r.solver = name();
  r.x = x0;
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  auto stop_early = [&](SolverStatus status, const std::string& message) {
    r.status = status;
    r.raw_status = to_string(status);
    r.message = r.solver + ": " + message;
    r.wall_time_seconds = seconds();
    return r;
  };

  // Solvers the registry does not call thread-safe run one at a time (their option parsing too);
  // recursive, so that a problem may still solve another problem inside its own callbacks.
  static std::recursive_mutex serial;
  std::unique_lock<std::recursive_mutex> serialized(serial, std::defer_lock);
  if (!solver_is_thread_safe(r.solver)) serialized.lock();
  throw_if_interrupted();

  // 1-2. Validation and capability checks: nothing is evaluated yet.
  Eigen::VectorXd lb, ub, cl, cu;
  Eigen::Index n = 0, m = 0;
  try {
    if (std::string e = options_error(options); !e.empty()) {
      return stop_early(SolverStatus::Refused, e);
    }
    if (std::string e = definition_error(problem); !e.empty()) {
      return stop_early(SolverStatus::Refused, e);
    }
    n = problem.dimension();
    m = problem.constraint_count();
    if (x0.size() != n) {
      return stop_early(SolverStatus::Refused, "x0 has " + std::to_string(x0.size()) +
                                                   " entries, expected " + std::to_string(n) +
                                                   " (dimension of '" + problem.name() + "')");
    }
    if (!x0.allFinite()) return stop_early(SolverStatus::Refused, "x0 has a NaN/Inf entry");
    if (std::string e = unsupported_reason(problem); !e.empty()) {
      return stop_early(SolverStatus::Refused, e);
    }
    if (std::string e = check_backend_options(problem, options); !e.empty()) {
      return stop_early(SolverStatus::Refused, e);
    }
    lb = problem.lower_bounds();
    ub = problem.upper_bounds();
    cl = m > 0 ? problem.constraint_lower_bounds() : Eigen::VectorXd(0);
    cu = m > 0 ? problem.constraint_upper_bounds() : Eigen::VectorXd(0);
  } catch (const std::exception& e) {
    return stop_early(SolverStatus::Failed, std::string("problem definition threw: ") + e.what());
  } catch (...) {
    return stop_early(SolverStatus::Failed, "problem definition threw an unknown exception");
  }

  // 3-4. Run the backend on the monitored problem from x0 projected onto the bounds.
  const Eigen::VectorXd start_x = x0.cwiseMax(lb).cwiseMin(ub);
  r.x = start_x;
  MonitoredProblem monitor(problem, options, start);
  BackendResult b;
  try {
    b = run(monitor, start_x, options);
  } catch (const Interrupted&) {
    monitor.request_stop(StopReason::Interrupted, "interrupted");
  } catch (const std::exception& e) {
    b = BackendResult{};
    b.raw_status = "exception";
    b.message = std::string("backend threw: ") + e.what();
  } catch (...) {
    b = BackendResult{};
    b.raw_status = "exception";
    b.message = "backend threw an unknown exception";
  }
  if (monitor.stop_reason() == StopReason::Interrupted) throw Interrupted{};
  r.raw_status = b.raw_status;
  r.iterations = b.iterations;
  switch (monitor.stop_reason()) {
    case StopReason::Interrupted:  // thrown above
    case StopReason::EvaluationError:
      r.status = SolverStatus::Failed;
      r.message = monitor.stop_message();
      break;
    case StopReason::TimeLimit:
      r.status = SolverStatus::MaxTime;
      r.message = monitor.stop_message();
      break;
    case StopReason::EvaluationBudget:
      r.status = SolverStatus::MaxIterations;
      r.message = monitor.stop_message();
      break;
    case StopReason::None:
      r.status = b.status;
      r.message = b.message;
      break;
  }
  if (b.x.size() == n) {
    r.x = b.x;
  } else if (r.status != SolverStatus::Failed) {
    r.status = SolverStatus::Failed;
    r.message = "backend returned no final point" + (b.message.empty() ? "" : "; " + b.message);
  }
  r.objective_evaluations = monitor.objective_evaluations();
  r.gradient_evaluations = monitor.gradient_evaluations();
  r.constraint_evaluations = monitor.constraint_evaluations();
  r.jacobian_evaluations = monitor.jacobian_evaluations();
  r.history = monitor.history();

  // 5. Re-evaluate at the returned point; never call a failure an optimum.
  std::string final_error;
  r.objective = kNaN;
  r.max_constraint_violation = kNaN;
  if (!r.x.allFinite()) {
    final_error = "the returned point has a NaN/Inf entry";
  } else {
    try {
      r.objective = problem.objective(r.x);
      if (m > 0) {
        r.constraint_values = problem.constraints(r.x);
        if (r.constraint_values.size() != m) {
          throw std::runtime_error("constraints() returned " +
                                   std::to_string(r.constraint_values.size()) + " entries");
        }
      }
      double v = violation(r.x, lb, ub);
      if (m > 0) v = std::max(v, violation(r.constraint_values, cl, cu));
      r.max_constraint_violation = v;
      if (!std::isfinite(r.objective)) {
        final_error = "objective at the returned point is " + fmt(r.objective);
      } else if (!std::isfinite(v)) {
        final_error = "constraints at the returned point are not finite";
      }
    } catch (const std::exception& e) {
      final_error = std::string("re-evaluation at the returned point threw: ") + e.what();
    } catch (...) {
      final_error = "re-evaluation at the returned point threw an unknown exception";
    }
  }
  if (!final_error.empty()) {
    if (r.status != SolverStatus::Failed) {
      r.message = final_error + (r.message.empty() ? "" : "; backend: " + r.message);
    }
    r.status = SolverStatus::Failed;
  } else if (r.status == SolverStatus::Converged &&
             !(r.max_constraint_violation <= options.feasibility_tolerance)) {
    r.status = SolverStatus::Stalled;
    r.message = "backend reported convergence (" + r.raw_status +
                ") but the point violates bounds/constraints by " +
                fmt(r.max_constraint_violation) + " > feasibility_tolerance " +
                fmt(options.feasibility_tolerance);
  }
  if (r.message.empty()) r.message = r.raw_status;
  r.wall_time_seconds = seconds();
  return r;
}

}  // namespace keel
