// The solver interface: a backend takes a keel::Problem and a starting point and returns a
// SolverResult with a normalized status. Backends (Ipopt, NLopt, Ceres) derive from SolverBase,
// which does the shared plumbing (validation, capability checks, counting, time limit, failure
// detection, final constraint violation) so that each backend file only translates between the
// Problem and its library.
#pragma once

#include <limits>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "solvers/problem.hpp"

namespace keel {

class MonitoredProblem;

/// Normalized outcome of a solve. Only Converged means "the backend's own optimality test
/// passed at a point that is feasible within SolverOptions::feasibility_tolerance".
enum class SolverStatus {
  Converged,      ///< optimality test passed at a feasible point with a finite objective
  Stalled,        ///< stopped without a certificate (no progress, roundoff, line search failure)
  MaxIterations,  ///< iteration or evaluation budget exhausted
  MaxTime,        ///< SolverOptions::time_limit reached
  Infeasible,     ///< the backend detected (local) infeasibility of the constraints
  Failed,         ///< error: exception or NaN/Inf in a callback, backend error
  Refused,        ///< not attempted: problem/options not supported by this solver
};

/// Lower-case name of a status: "converged", "stalled", "max_iterations", "max_time",
/// "infeasible", "failed", "refused".
std::string to_string(SolverStatus status);

/// Options common to all backends. Every field has its default in place.
struct SolverOptions {
  /// Relative objective / optimality tolerance. Ipopt: `tol`; NLopt: `ftol_rel` and `xtol_rel`;
  /// Ceres: `function_tolerance` and `parameter_tolerance` (gradient_tolerance = 1e-4 * this).
  double tolerance = 1e-8;
  /// Iteration limit. NLopt has no iterations: there one iteration is one objective evaluation,
  /// so NLopt's maxeval is min(max_iterations, max_evaluations).
  int max_iterations = 1000;
  /// Limit on objective evaluations (all backends; Ipopt/Ceres: enforced by the monitor, which
  /// stops the backend when the budget is spent -> MaxIterations).
  long max_evaluations = 100000;
  /// Wall-clock limit in seconds; 0 = none. Checked at every evaluation and iteration; the
  /// backends also get their native limit (Ipopt max_cpu_time, NLopt maxtime, Ceres
  /// max_solver_time_in_seconds).
  double time_limit = 0.0;
  /// Absolute tolerance on bound and constraint violation: a backend's "converged" at a point
  /// violating bounds or constraints by more than this is reported as Stalled. Also passed to
  /// Ipopt (`constr_viol_tol`) and NLopt (constraint tolerances).
  double feasibility_tolerance = 1e-6;
  /// 0 = silent; 1 = backend summary/progress; higher = more backend output.
  int verbosity = 0;
  /// Backend-specific options by name. Ipopt: any registered Ipopt option (the value is parsed
  /// as the option's type; overrides the values derived from the fields above). NLopt/Ceres:
  /// only the keys documented in nlopt_solver.hpp / ceres_solver.hpp. An unknown key or an
  /// unparsable value makes solve() return Refused with a message naming the key.
  std::map<std::string, std::string> backend_options;
};

/// Outcome of Solver::solve.
struct SolverResult {
  SolverStatus status = SolverStatus::Failed;
  std::string raw_status;  ///< the backend's own status name, e.g. "Solve_Succeeded"
  std::string message;     ///< one line: why it stopped (empty only when nothing to add)
  /// Returned point: the backend's final point; x0 as given when refused before solving; x0
  /// projected onto the bounds when the backend returned no point.
  Eigen::VectorXd x;
  /// f(x), re-evaluated at the returned x; NaN when not available (refused, failed evaluation).
  double objective = std::numeric_limits<double>::quiet_NaN();
  /// c(x), re-evaluated at the returned x (size constraint_count(); empty when unavailable).
  Eigen::VectorXd constraint_values;
  /// max over variables and constraints of the absolute bound violation
  /// max(0, lower - v, v - upper) at the returned x; NaN when unavailable.
  double max_constraint_violation = std::numeric_limits<double>::quiet_NaN();
  /// Backend iterations (Ipopt: iterations incl. restoration; Ceres: line-search iterations;
  /// NLopt: objective evaluations).
  int iterations = 0;
  long objective_evaluations = 0;  ///< calls of Problem::objective by the backend
  long gradient_evaluations = 0;   ///< calls of Problem::gradient by the backend
  long constraint_evaluations =
      0;                           ///< calls of Problem::constraints (repeats at the same x cached)
  long jacobian_evaluations = 0;   ///< calls of Problem::constraint_jacobian (same caching)
  double wall_time_seconds = 0.0;  ///< whole solve() call, including the final re-evaluation
  /// history[k] = lowest objective value among the first k+1 objective evaluations (one entry
  /// per evaluation, any backend). Feasibility is not considered, so for constrained problems it
  /// is a lower envelope of the evaluated values, not a feasible best.
  std::vector<double> history;
  std::string solver;  ///< registry name of the solver, e.g. "nlopt:slsqp"

  /// True iff status == Converged.
  bool converged() const { return status == SolverStatus::Converged; }
};

/// What a solver needs from and supports in a Problem; SolverBase refuses problems that do not
/// fit before anything is evaluated.
struct SolverRequirements {
  /// Needs Problem::gradient (and constraint_jacobian when the problem has constraints).
  bool needs_gradient = false;
  bool supports_bounds = false;                  ///< finite variable bounds
  bool supports_inequality_constraints = false;  ///< rows with lower < upper (one side may be inf)
  bool supports_equality_constraints = false;    ///< rows with lower == upper
  bool derivative_free = false;                  ///< uses function values only (may use gradients)
  bool global = false;                           ///< global search: needs every bound finite
};

/// Abstract solver backend. solve() never throws for problem or option issues: it reports them
/// as Refused / Failed in the result. It throws keel::Interrupted (base/interrupt.hpp) when the
/// calling thread's interrupt flag is raised during the solve.
class Solver {
 public:
  virtual ~Solver() = default;
  /// Registry name, e.g. "ipopt", "nlopt:slsqp", "ceres:lbfgs".
  virtual std::string name() const = 0;
  /// What the solver needs and supports.
  virtual SolverRequirements capabilities() const = 0;
  /// Why `problem` cannot be solved by this solver (missing gradient, bounds on an unbounded
  /// method, equality constraints, infinite bounds for a global method); empty if it can.
  virtual std::string unsupported_reason(const Problem& problem) const;
  /// Minimize `problem` from `x0` (size problem.dimension()).
  virtual SolverResult solve(const Problem& problem, const Eigen::VectorXd& x0,
                             const SolverOptions& options) const = 0;
};

/// Empty if `problem` fits `requirements`, else a one-line reason (used by Solver and by
/// benchmark runners that skip unsupported pairs). Throws what the Problem methods throw.
std::string unsupported_reason(const SolverRequirements& requirements, const Problem& problem);

/// Shared plumbing. solve() (1) validates the options, the problem's bounds and x0 (size,
/// finiteness) -> Refused; (2) checks capabilities and backend options -> Refused; (3) projects
/// x0 onto the bounds; (4) runs the backend on a MonitoredProblem that counts evaluations,
/// records the history, stops on exceptions and NaN/Inf values (-> Failed, message kept), on
/// the time limit (-> MaxTime) and on the evaluation budget (-> MaxIterations); (5) re-evaluates
/// f and c at the returned x (not counted) and computes the violation; a non-finite f is
/// Failed, and Converged with a violation above feasibility_tolerance becomes Stalled. No
/// exception escapes solve() but keel::Interrupted, thrown when the thread's interrupt flag
/// stopped the backend (base/interrupt.hpp). The solves of a solver that is not thread-safe
/// (solver_is_thread_safe(name()) false: Ipopt 3.11 with MUMPS) are serialized process-wide:
/// one at a time, whichever thread calls.
class SolverBase : public Solver {
 public:
  SolverResult solve(const Problem& problem, const Eigen::VectorXd& x0,
                     const SolverOptions& options) const final;

 protected:
  /// What a backend returns; SolverBase fills in the rest of the SolverResult.
  struct BackendResult {
    SolverStatus status = SolverStatus::Failed;
    std::string raw_status;
    std::string message;
    Eigen::VectorXd x;  ///< final point (size dimension()); empty = no point (-> Failed)
    int iterations = 0;
  };

  /// Backend-specific check of options.backend_options (and of anything else the backend needs
  /// to know before it starts); empty if acceptable, else the one-line Refused message.
  /// Default: every key is unknown.
  virtual std::string check_backend_options(const Problem& problem,
                                            const SolverOptions& options) const;

  /// Run the backend from x0 (inside the bounds). Evaluate only through `problem`; when one of
  /// its methods returns false, stop as soon as the library allows.
  virtual BackendResult run(MonitoredProblem& problem, const Eigen::VectorXd& x0,
                            const SolverOptions& options) const = 0;
};

}  // namespace keel
