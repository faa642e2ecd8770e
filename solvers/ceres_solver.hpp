// CeresSolver: Ceres 2.1 line-search minimizers (ceres::GradientProblemSolver) behind
// keel::Solver. Unconstrained problems with a gradient only.
#pragma once

#include <string>

#include "solvers/registry.hpp"
#include "solvers/solver.hpp"

namespace keel {

/// Ceres line search direction; registry names "ceres:lbfgs", "ceres:bfgs", "ceres:ncg".
enum class CeresDirection {
  Lbfgs,                       ///< limited-memory BFGS (max_lbfgs_rank = 20)
  Bfgs,                        ///< dense BFGS
  NonlinearConjugateGradient,  ///< nonlinear CG (Fletcher-Reeves by default)
};

/// ceres::GradientProblem with a FirstOrderFunction that evaluates the Problem through the
/// monitor. Refuses problems with any finite variable bound or any constraint.
///
/// Options: tolerance -> function_tolerance and parameter_tolerance, gradient_tolerance =
/// 1e-4 * tolerance (Ceres' recommendation), max_iterations -> max_num_iterations, time_limit
/// -> max_solver_time_in_seconds, verbosity 0 -> logging SILENT (and glog's minloglevel raised
/// to ERROR during the solve; a process-wide flag), >= 1 -> per-iteration progress on stdout, >= 2
/// -> also Ceres' FullReport().
///
/// backend_options (any other key is refused): gradient_tolerance, parameter_tolerance
/// (numbers), max_lbfgs_rank, max_num_line_search_step_size_iterations (integers),
/// line_search_type (WOLFE | ARMIJO; BFGS/LBFGS need WOLFE), nonlinear_conjugate_gradient_type
/// (FLETCHER_REEVES | POLAK_RIBIERE | HESTENES_STIEFEL),
/// use_approximate_eigenvalue_bfgs_scaling (true | false). Options Ceres considers invalid are
/// refused with Ceres' message.
///
/// Status mapping (raw_status is the TerminationType name):
///   CONVERGENCE -> Converged; NO_CONVERGENCE -> MaxTime if the solver time limit was hit,
///   else MaxIterations; FAILURE (line search could not make progress) -> Stalled, or Failed
///   when an evaluation failed; USER_SUCCESS -> Stalled (keel never requests it);
///   USER_FAILURE (the monitor aborted) -> Failed / MaxTime / MaxIterations by the reason.
class CeresSolver final : public SolverBase {
 public:
  explicit CeresSolver(CeresDirection direction) : direction_(direction) {}
  CeresDirection direction() const { return direction_; }
  /// "ceres:lbfgs", "ceres:bfgs" or "ceres:ncg".
  std::string name() const override;
  SolverRequirements capabilities() const override;

 protected:
  std::string check_backend_options(const Problem& problem,
                                    const SolverOptions& options) const override;
  BackendResult run(MonitoredProblem& problem, const Eigen::VectorXd& x0,
                    const SolverOptions& options) const override;

 private:
  CeresDirection direction_;
};

/// The registry entries "ceres:lbfgs", "ceres:bfgs", "ceres:ncg".
std::vector<RegisteredSolver> ceres_solvers();

}  // namespace keel
