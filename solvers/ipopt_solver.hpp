// IpoptSolver: interior-point NLP solver (COIN-OR Ipopt 3.11) behind keel::Solver.
#pragma once

#include <string>

#include "solvers/registry.hpp"
#include "solvers/solver.hpp"

namespace keel {

/// Ipopt through a TNLP adapter: variable bounds, inequality and equality constraints with a
/// dense Jacobian (every entry in the structure), limited-memory (L-BFGS) Hessian.
///
/// Options: tolerance -> `tol`, max_iterations -> `max_iter`, time_limit -> `max_cpu_time`
/// (CPU seconds; the wall-clock limit is enforced by SolverBase at each iteration),
/// feasibility_tolerance -> `constr_viol_tol`, verbosity -> `print_level` (0 -> 0 and no
/// console journal, 1 -> 3, 2 -> 5, then +1 per level up to 12), `sb yes` always (no banner),
/// `hessian_approximation limited-memory`. backend_options: any registered Ipopt option by name;
/// the value is parsed as the option's type (number, integer, string) and applied last.
/// ipopt.opt files are not read; no multipliers are offered for a warm start.
///
/// Status mapping (raw_status is the ApplicationReturnStatus name):
///   Solve_Succeeded, Solved_To_Acceptable_Level            -> Converged
///   Maximum_Iterations_Exceeded                             -> MaxIterations
///   Maximum_CpuTime_Exceeded                                -> MaxTime
///   Infeasible_Problem_Detected                             -> Infeasible
///   Search_Direction_Becomes_Too_Small, Restoration_Failed,
///   Feasible_Point_Found                                    -> Stalled (no certificate)
///   Invalid_Option                                          -> Refused
///   User_Requested_Stop                                     -> what the monitor stopped for
///                                                              (Failed/MaxTime/MaxIterations)
///   Diverging_Iterates, Error_In_Step_Computation, Invalid_Number_Detected,
///   Not_Enough_Degrees_Of_Freedom, Invalid_Problem_Definition, exceptions, others -> Failed
class IpoptSolver final : public SolverBase {
 public:
  std::string name() const override { return "ipopt"; }
  SolverRequirements capabilities() const override;

 protected:
  std::string check_backend_options(const Problem& problem,
                                    const SolverOptions& options) const override;
  BackendResult run(MonitoredProblem& problem, const Eigen::VectorXd& x0,
                    const SolverOptions& options) const override;
};

/// The registry entry "ipopt" (not thread-safe: Ipopt 3.11 with MUMPS keeps global state).
std::vector<RegisteredSolver> ipopt_solvers();

}  // namespace keel
