#include "solvers/multistart.hpp"

#include <cmath>
#include <limits>

#include "base/interrupt.hpp"

namespace keel {

void accept_if_valid(MultiStartRun& run, const ResultValidator& validator) {
  run.accepted = false;
  if (!run.result.converged()) return;
  if (validator) {
    try {
      run.rejection = validator(run.result.x);
    } catch (const std::exception& e) {
      run.rejection = std::string("validator threw: ") + e.what();
    }
  }
  if (run.rejection.empty()) {
    run.accepted = true;
  } else {
    run.result.status = SolverStatus::Failed;
    run.result.message = "validation failed: " + run.rejection;
  }
}

MultiStartResult multi_start(const Solver& solver, const Problem& problem,
                             const std::vector<StartingPoint>& starts, const SolverOptions& options,
                             const ResultValidator& validator) {
  MultiStartResult out;
  double best = std::numeric_limits<double>::infinity();
  for (const StartingPoint& s : starts) {
    throw_if_interrupted();  // between starts too (solve throws it inside one)
    MultiStartRun run;
    run.start = s.name;
    try {
      run.start_objective = problem.objective(s.x);
    } catch (const std::exception&) {
      run.start_objective = std::numeric_limits<double>::quiet_NaN();
    }
    run.result = solver.solve(problem, s.x, options);
    accept_if_valid(run, validator);
    if (run.accepted && run.result.objective < best) {
      best = run.result.objective;
      out.best = static_cast<int>(out.runs.size());
    }
    out.runs.push_back(std::move(run));
  }
  return out;
}

}  // namespace keel
