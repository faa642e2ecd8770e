// Multi-start driver: one solver from several named starting points, every run recorded, the best
// accepted one kept. Acceptance needs status Converged and, when given, a solver-independent
// validator's approval; a failed validation turns the run into a failure (never an optimum).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "solvers/problem.hpp"
#include "solvers/solver.hpp"

namespace keel {

/// Returns an empty string if x is acceptable, else a one-line reason.
using ResultValidator = std::function<std::string(const Eigen::VectorXd& x)>;

struct MultiStartRun {
  std::string start;             ///< StartingPoint::name
  double start_objective = 0.0;  ///< f at the start
  SolverResult result;
  /// Converged and validated. When the validator rejects a converged point, result.status is
  /// set to Failed and `rejection` holds the reason.
  bool accepted = false;
  std::string rejection;
};

struct MultiStartResult {
  std::vector<MultiStartRun> runs;
  int best = -1;  ///< index into runs of the accepted run with the lowest objective; -1 if none
  const MultiStartRun* best_run() const { return best >= 0 ? &runs[best] : nullptr; }
};

/// Marks a run accepted if it converged and `validator` (when given) approves its point; a
/// rejected converged run becomes Failed with the reason in its message.
void accept_if_valid(MultiStartRun& run, const ResultValidator& validator);

/// Solves `problem` from each start in turn (sequentially, deterministic). keel::Interrupted
/// when the thread's interrupt flag is raised (base/interrupt.hpp).
MultiStartResult multi_start(const Solver& solver, const Problem& problem,
                             const std::vector<StartingPoint>& starts, const SolverOptions& options,
                             const ResultValidator& validator = {});

}  // namespace keel
