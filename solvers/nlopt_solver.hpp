// NloptSolver: NLopt 2.7 algorithms (local gradient-based, local derivative-free, global)
// behind keel::Solver.
#pragma once

#include <string>

#include "solvers/registry.hpp"
#include "solvers/solver.hpp"

namespace keel {

/// The NLopt algorithms keel offers; registry names are "nlopt:" + nlopt_algorithm_key().
enum class NloptAlgorithm {
  Lbfgs,       ///< LD_LBFGS: limited-memory BFGS with bounds (gradient)
  Slsqp,       ///< LD_SLSQP: sequential quadratic programming (gradient; ineq + eq)
  Mma,         ///< LD_MMA: method of moving asymptotes (gradient; ineq only)
  Ccsaq,       ///< LD_CCSAQ: conservative convex separable quadratic approx. (gradient; ineq)
  Bobyqa,      ///< LN_BOBYQA: quadratic trust-region model (derivative-free; bounds)
  Cobyla,      ///< LN_COBYLA: linear approximations (derivative-free; ineq + eq)
  NelderMead,  ///< LN_NELDERMEAD: simplex (derivative-free; bounds)
  Sbplx,       ///< LN_SBPLX: subplex (derivative-free; bounds)
  Isres,       ///< GN_ISRES: evolution strategy (global; finite bounds; ineq + eq)
  DirectL,     ///< GN_DIRECT_L, then a local refinement (global; finite bounds; no constraints)
};

/// "lbfgs", "slsqp", "mma", "ccsaq", "bobyqa", "cobyla", "neldermead", "sbplx", "isres",
/// "direct_l".
std::string nlopt_algorithm_key(NloptAlgorithm algorithm);

/// One NLopt algorithm through the C API.
///
/// Constraints: a row with lower == upper is an equality constraint c(x) - lower = 0 (SLSQP,
/// COBYLA, ISRES only; others refuse); otherwise each finite side is one inequality,
/// c(x) - upper <= 0 and lower - c(x) <= 0 (vector-valued "mconstraints").
///
/// Stopping: ftol_rel = xtol_rel = tolerance, maxeval = min(max_iterations, max_evaluations)
/// (NLopt has no iterations: one iteration is one objective evaluation, and
/// SolverResult::iterations is the objective evaluation count), maxtime = time_limit.
///
/// direct_l: GN_DIRECT_L runs on `global_evaluations` evaluations (default: half of maxeval),
/// then LD_LBFGS (if the problem has a gradient, else LN_BOBYQA) refines from DIRECT's best
/// point with the rest of the budget and the usual tolerances; the status is the refinement's.
///
/// backend_options (all values numbers; any other key is refused):
///   xtol_rel (default tolerance), xtol_abs (0), ftol_abs (0), stopval (-inf),
///   constraint_tolerance (0.01 * feasibility_tolerance), initial_step (NLopt's heuristic),
///   population (NLopt's default), vector_storage (LBFGS/MMA memory; NLopt's default),
///   seed (random seed for stochastic algorithms, default 42: runs are reproducible; calls the
///   process-wide nlopt_srand), global_evaluations (direct_l only).
///
/// Status mapping (raw_status is the nlopt_result name, per phase for direct_l):
///   SUCCESS, STOPVAL_REACHED, FTOL_REACHED, XTOL_REACHED -> Converged
///   MAXEVAL_REACHED -> MaxIterations, MAXTIME_REACHED -> MaxTime,
///   ROUNDOFF_LIMITED -> Stalled,
///   FAILURE, INVALID_ARGS, OUT_OF_MEMORY, FORCED_STOP -> Failed (a FORCED_STOP caused by the
///   monitor becomes MaxTime / MaxIterations / Failed by the monitor's reason).
class NloptSolver final : public SolverBase {
 public:
  explicit NloptSolver(NloptAlgorithm algorithm) : algorithm_(algorithm) {}
  NloptAlgorithm algorithm() const { return algorithm_; }
  /// "nlopt:" + nlopt_algorithm_key(algorithm()).
  std::string name() const override;
  SolverRequirements capabilities() const override;

 protected:
  std::string check_backend_options(const Problem& problem,
                                    const SolverOptions& options) const override;
  BackendResult run(MonitoredProblem& problem, const Eigen::VectorXd& x0,
                    const SolverOptions& options) const override;

 private:
  NloptAlgorithm algorithm_;
};

/// The registry entries "nlopt:<key>" of every algorithm, in the order of NloptAlgorithm. They
/// recommend `initial_step` = Problem::initial_step() when the problem suggests one.
std::vector<RegisteredSolver> nlopt_solvers();

}  // namespace keel
