#include "solvers/monitored_problem.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>
#include <utility>

#include "base/interrupt.hpp"

namespace keel {

namespace {

std::string size_message(const char* what, Eigen::Index got, Eigen::Index expected) {
  return std::string(what) + " returned " + std::to_string(got) + " entries, expected " +
         std::to_string(expected);
}

std::string format_value(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Runs `body`; an exception becomes an EvaluationError stop naming `what` and the evaluation.
template <class Body>
bool guarded(MonitoredProblem& monitor, const char* what, long evaluation, Body&& body) {
  std::string error;
  try {
    body();
    return true;
  } catch (const Interrupted&) {
    monitor.request_stop(StopReason::Interrupted, std::string(what) + " interrupted");
    return false;
  } catch (const std::exception& e) {
    error = e.what();
  } catch (...) {
    error = "unknown exception";
  }
  monitor.request_stop(StopReason::EvaluationError, std::string(what) + " threw at evaluation " +
                                                        std::to_string(evaluation) + ": " + error);
  return false;
}

}  // namespace

MonitoredProblem::MonitoredProblem(const Problem& problem, const SolverOptions& options,
                                   std::chrono::steady_clock::time_point start)
    : problem_(problem),
      n_(problem.dimension()),
      m_(problem.constraint_count()),
      max_evaluations_(options.max_evaluations),
      time_limit_(options.time_limit),
      start_(start) {}

double MonitoredProblem::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void MonitoredProblem::request_stop(StopReason reason, std::string message) {
  if (stop_reason_ != StopReason::None || reason == StopReason::None) return;
  stop_reason_ = reason;
  stop_message_ = std::move(message);
}

bool MonitoredProblem::keep_going() {
  if (stop_reason_ != StopReason::None) return false;
  if (interrupted()) {
    request_stop(StopReason::Interrupted, "interrupted");
    return false;
  }
  if (time_limit_ > 0.0) {
    const double t = elapsed_seconds();
    if (t >= time_limit_) {
      request_stop(StopReason::TimeLimit, "time limit of " + format_value(time_limit_) +
                                              " s reached after " + format_value(t) + " s");
      return false;
    }
  }
  return true;
}

bool MonitoredProblem::may_evaluate(bool counts_against_budget) {
  if (!keep_going()) return false;
  if (counts_against_budget && objective_evaluations_ >= max_evaluations_) {
    request_stop(StopReason::EvaluationBudget, "evaluation budget of " +
                                                   std::to_string(max_evaluations_) +
                                                   " objective evaluations exhausted");
    return false;
  }
  return true;
}

bool MonitoredProblem::objective(const Eigen::Ref<const Eigen::VectorXd>& x, double& f) {
  if (!may_evaluate(true)) return false;
  const long k = ++objective_evaluations_;
  if (!guarded(*this, "objective", k, [&] { f = problem_.objective(x); })) return false;
  if (!std::isfinite(f)) {
    request_stop(StopReason::EvaluationError,
                 "objective returned " + format_value(f) + " at evaluation " + std::to_string(k));
    return false;
  }
  history_.push_back(history_.empty() ? f : std::min(history_.back(), f));
  return true;
}

bool MonitoredProblem::gradient(const Eigen::Ref<const Eigen::VectorXd>& x,
                                Eigen::Ref<Eigen::VectorXd> g) {
  if (!may_evaluate(false)) return false;
  const long k = ++gradient_evaluations_;
  Eigen::VectorXd value;
  if (!guarded(*this, "gradient", k, [&] { value = problem_.gradient(x); })) return false;
  if (value.size() != n_) {
    request_stop(StopReason::EvaluationError, size_message("gradient", value.size(), n_));
    return false;
  }
  if (!value.allFinite()) {
    request_stop(StopReason::EvaluationError,
                 "gradient has a NaN/Inf entry at evaluation " + std::to_string(k));
    return false;
  }
  g = value;
  return true;
}

bool MonitoredProblem::constraints(const Eigen::Ref<const Eigen::VectorXd>& x,
                                   Eigen::Ref<Eigen::VectorXd> c) {
  if (m_ == 0) return keep_going();
  if (c_x_.size() == x.size() && c_x_ == x && stop_reason_ == StopReason::None) {
    c = c_value_;
    return true;
  }
  if (!may_evaluate(false)) return false;
  const long k = ++constraint_evaluations_;
  Eigen::VectorXd value;
  if (!guarded(*this, "constraints", k, [&] { value = problem_.constraints(x); })) return false;
  if (value.size() != m_) {
    request_stop(StopReason::EvaluationError, size_message("constraints", value.size(), m_));
    return false;
  }
  if (!value.allFinite()) {
    request_stop(StopReason::EvaluationError,
                 "constraints have a NaN/Inf entry at evaluation " + std::to_string(k));
    return false;
  }
  c_x_ = x;
  c_value_ = value;
  c = value;
  return true;
}

bool MonitoredProblem::constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x,
                                           Eigen::MatrixXd& jacobian) {
  if (m_ == 0) {
    jacobian.resize(0, n_);
    return keep_going();
  }
  if (j_x_.size() == x.size() && j_x_ == x && stop_reason_ == StopReason::None) {
    jacobian = j_value_;
    return true;
  }
  if (!may_evaluate(false)) return false;
  const long k = ++jacobian_evaluations_;
  Eigen::MatrixXd value;
  if (!guarded(*this, "constraint_jacobian", k, [&] { value = problem_.constraint_jacobian(x); }))
    return false;
  if (value.rows() != m_ || value.cols() != n_) {
    request_stop(StopReason::EvaluationError, "constraint_jacobian returned " +
                                                  std::to_string(value.rows()) + "x" +
                                                  std::to_string(value.cols()) + ", expected " +
                                                  std::to_string(m_) + "x" + std::to_string(n_));
    return false;
  }
  if (!value.allFinite()) {
    request_stop(StopReason::EvaluationError,
                 "constraint_jacobian has a NaN/Inf entry at evaluation " + std::to_string(k));
    return false;
  }
  j_x_ = x;
  j_value_ = value;
  jacobian = std::move(value);
  return true;
}

}  // namespace keel
