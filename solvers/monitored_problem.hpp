// MonitoredProblem: the Problem as a backend sees it inside SolverBase::solve. It counts
// evaluations, records the best-so-far history, and turns exceptions, NaN/Inf values, the time
// limit, the evaluation budget and an interruption into a stop request that the backend must
// honour.
#pragma once

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "solvers/problem.hpp"
#include "solvers/solver.hpp"

namespace keel {

/// Why the monitor asked the backend to stop. The first reason recorded wins.
enum class StopReason {
  None,              ///< keep going
  EvaluationError,   ///< a callback threw or returned NaN/Inf (-> Failed)
  TimeLimit,         ///< SolverOptions::time_limit reached (-> MaxTime)
  EvaluationBudget,  ///< SolverOptions::max_evaluations objective evaluations done
                     ///< (-> MaxIterations)
  Interrupted,       ///< the thread's interrupt flag (base/interrupt.hpp) was raised
                     ///< (-> Solver::solve throws keel::Interrupted)
};

/// Counting, timing, failure-detecting wrapper around a Problem (one per solve, not shared
/// between threads). Each evaluation method returns false, without calling the Problem, once a
/// stop has been requested; it also returns false (and requests the stop) when the Problem
/// throws or returns a non-finite value, or when the time limit or the budget is reached.
class MonitoredProblem {
 public:
  /// `start` is the time origin for the time limit (the start of SolverBase::solve).
  MonitoredProblem(const Problem& problem, const SolverOptions& options,
                   std::chrono::steady_clock::time_point start);

  const Problem& problem() const { return problem_; }
  Eigen::Index dimension() const { return n_; }
  Eigen::Index constraint_count() const { return m_; }

  /// f(x) into `f`.
  bool objective(const Eigen::Ref<const Eigen::VectorXd>& x, double& f);
  /// grad f(x) into `g` (size dimension()).
  bool gradient(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> g);
  /// c(x) into `c` (size constraint_count()). A repeated call at the same x is served from a
  /// one-entry cache and not counted (NLopt asks for equality and inequality rows separately).
  bool constraints(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> c);
  /// dc/dx at x into `jacobian` (constraint_count() x dimension()); same caching as
  /// constraints().
  bool constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::MatrixXd& jacobian);

  /// Lower the objective-evaluation budget (initially SolverOptions::max_evaluations), e.g. to
  /// min(max_iterations, max_evaluations) for backends whose iterations are evaluations.
  void limit_evaluations(long budget) { max_evaluations_ = std::min(max_evaluations_, budget); }
  /// For iteration callbacks: false if a stop was requested, the time limit is reached now or
  /// the thread's interrupt flag is raised (base/interrupt.hpp).
  bool keep_going();
  /// Record a stop (ignored if one is already recorded).
  void request_stop(StopReason reason, std::string message);
  StopReason stop_reason() const { return stop_reason_; }
  /// One line describing the stop, e.g. "objective threw at evaluation 3: boom".
  const std::string& stop_message() const { return stop_message_; }

  /// Seconds since `start`.
  double elapsed_seconds() const;
  long objective_evaluations() const { return objective_evaluations_; }
  long gradient_evaluations() const { return gradient_evaluations_; }
  long constraint_evaluations() const { return constraint_evaluations_; }
  long jacobian_evaluations() const { return jacobian_evaluations_; }
  /// history()[k] = min of the first k+1 objective values.
  const std::vector<double>& history() const { return history_; }

 private:
  bool may_evaluate(bool counts_against_budget);

  const Problem& problem_;
  const Eigen::Index n_;
  const Eigen::Index m_;
  long max_evaluations_;
  const double time_limit_;
  const std::chrono::steady_clock::time_point start_;

  StopReason stop_reason_ = StopReason::None;
  std::string stop_message_;
  long objective_evaluations_ = 0;
  long gradient_evaluations_ = 0;
  long constraint_evaluations_ = 0;
  long jacobian_evaluations_ = 0;
  std::vector<double> history_;

  Eigen::VectorXd c_x_, c_value_;  // one-entry caches
  Eigen::VectorXd j_x_;
  Eigen::MatrixXd j_value_;
};

}  // namespace keel
