#include "solvers/ceres_solver.hpp"

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

#include <ceres/first_order_function.h>
#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>
#include <ceres/iteration_callback.h>
#include <ceres/types.h>
#include <glog/logging.h>

#include "solvers/monitored_problem.hpp"

namespace keel {

namespace {

// f and grad f through the monitor; a false return tells Ceres the evaluation failed.
class MonitoredFunction final : public ceres::FirstOrderFunction {
 public:
  explicit MonitoredFunction(MonitoredProblem& monitor) : monitor_(monitor) {}
  bool Evaluate(const double* const parameters, double* cost, double* gradient) const override {
    const Eigen::Map<const Eigen::VectorXd> x(parameters, monitor_.dimension());
    if (!monitor_.objective(x, *cost)) return false;
    if (gradient == nullptr) return true;
    Eigen::Map<Eigen::VectorXd> g(gradient, monitor_.dimension());
    return monitor_.gradient(x, g);
  }
  int NumParameters() const override { return static_cast<int>(monitor_.dimension()); }

 private:
  MonitoredProblem& monitor_;
};

// Aborts the solve once the monitor asks to stop (error, time limit, budget).
class StopCallback final : public ceres::IterationCallback {
 public:
  explicit StopCallback(MonitoredProblem& monitor) : monitor_(monitor) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return monitor_.keep_going() ? ceres::SOLVER_CONTINUE : ceres::SOLVER_ABORT;
  }

 private:
  MonitoredProblem& monitor_;
};

// Raises glog's minimum level for the lifetime of the guard (restores it afterwards).
class QuietGlog {
 public:
  explicit QuietGlog(bool active) : active_(active), saved_(FLAGS_minloglevel) {
    if (active_) FLAGS_minloglevel = google::GLOG_ERROR;
  }
  ~QuietGlog() {
    if (active_) FLAGS_minloglevel = saved_;
  }
  QuietGlog(const QuietGlog&) = delete;
  QuietGlog& operator=(const QuietGlog&) = delete;

 private:
  bool active_;
  int saved_;
};

const char* termination_name(ceres::TerminationType t) {
  switch (t) {
    case ceres::CONVERGENCE:
      return "CONVERGENCE";
    case ceres::NO_CONVERGENCE:
      return "NO_CONVERGENCE";
    case ceres::FAILURE:
      return "FAILURE";
    case ceres::USER_SUCCESS:
      return "USER_SUCCESS";
    case ceres::USER_FAILURE:
      return "USER_FAILURE";
  }
  return "UNKNOWN";
}

bool parse_double(const std::string& text, double& out) {
  errno = 0;
  char* end = nullptr;
  out = std::strtod(text.c_str(), &end);
  return !text.empty() && *end == '\0' && errno == 0 && std::isfinite(out);
}

bool parse_int(const std::string& text, int& out) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0 || v < INT_MIN || v > INT_MAX) return false;
  out = static_cast<int>(v);
  return true;
}

// Builds the Ceres options; empty on success, else the Refused message.
std::string build_options(CeresDirection direction, const SolverOptions& o,
                          ceres::GradientProblemSolver::Options& c) {
  switch (direction) {
    case CeresDirection::Lbfgs:
      c.line_search_direction_type = ceres::LBFGS;
      break;
    case CeresDirection::Bfgs:
      c.line_search_direction_type = ceres::BFGS;
      break;
    case CeresDirection::NonlinearConjugateGradient:
      c.line_search_direction_type = ceres::NONLINEAR_CONJUGATE_GRADIENT;
      break;
  }
  c.function_tolerance = o.tolerance;
  c.parameter_tolerance = o.tolerance;
  c.gradient_tolerance = 1e-4 * o.tolerance;
  c.max_num_iterations = o.max_iterations;
  if (o.time_limit > 0.0) c.max_solver_time_in_seconds = o.time_limit;
  c.logging_type = o.verbosity > 0 ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  c.minimizer_progress_to_stdout = o.verbosity > 0;
  for (const auto& [key, value] : o.backend_options) {
    const std::string bad = "Ceres option '" + key + "': invalid value '" + value + "'";
    if (key == "gradient_tolerance" || key == "parameter_tolerance") {
      double d = 0.0;
      if (!parse_double(value, d) || d < 0.0) return bad + " (expected a number >= 0)";
      (key == "gradient_tolerance" ? c.gradient_tolerance : c.parameter_tolerance) = d;
    } else if (key == "max_lbfgs_rank" || key == "max_num_line_search_step_size_iterations") {
      int v = 0;
      if (!parse_int(value, v)) return bad + " (expected an integer)";
      (key == "max_lbfgs_rank" ? c.max_lbfgs_rank : c.max_num_line_search_step_size_iterations) = v;
    } else if (key == "line_search_type") {
      if (value == "WOLFE") {
        c.line_search_type = ceres::WOLFE;
      } else if (value == "ARMIJO") {
        c.line_search_type = ceres::ARMIJO;
      } else {
        return bad + " (expected WOLFE or ARMIJO)";
      }
    } else if (key == "nonlinear_conjugate_gradient_type") {
      if (value == "FLETCHER_REEVES") {
        c.nonlinear_conjugate_gradient_type = ceres::FLETCHER_REEVES;
      } else if (value == "POLAK_RIBIERE") {
        c.nonlinear_conjugate_gradient_type = ceres::POLAK_RIBIERE;
      } else if (value == "HESTENES_STIEFEL") {
        c.nonlinear_conjugate_gradient_type = ceres::HESTENES_STIEFEL;
      } else {
        return bad + " (expected FLETCHER_REEVES, POLAK_RIBIERE or HESTENES_STIEFEL)";
      }
    } else if (key == "use_approximate_eigenvalue_bfgs_scaling") {
      if (value != "true" && value != "false") return bad + " (expected true or false)";
      c.use_approximate_eigenvalue_bfgs_scaling = value == "true";
    } else {
      return "unknown Ceres option '" + key +
             "' (accepted: gradient_tolerance, parameter_tolerance, max_lbfgs_rank, "
             "max_num_line_search_step_size_iterations, line_search_type, "
             "nonlinear_conjugate_gradient_type, use_approximate_eigenvalue_bfgs_scaling)";
    }
  }
  std::string error;
  if (!c.IsValid(&error)) return "invalid Ceres options: " + error;
  return "";
}

}  // namespace

std::string CeresSolver::name() const {
  switch (direction_) {
    case CeresDirection::Lbfgs:
      return "ceres:lbfgs";
    case CeresDirection::Bfgs:
      return "ceres:bfgs";
    case CeresDirection::NonlinearConjugateGradient:
      return "ceres:ncg";
  }
  return "ceres:unknown";
}

SolverRequirements CeresSolver::capabilities() const {
  SolverRequirements r;
  r.needs_gradient = true;
  return r;
}

std::string CeresSolver::check_backend_options(const Problem&, const SolverOptions& options) const {
  ceres::GradientProblemSolver::Options c;
  return build_options(direction_, options, c);
}

SolverBase::BackendResult CeresSolver::run(MonitoredProblem& problem, const Eigen::VectorXd& x0,
                                           const SolverOptions& options) const {
  BackendResult out;
  out.x = x0;
  ceres::GradientProblemSolver::Options c;
  if (std::string e = build_options(direction_, options, c); !e.empty()) {
    out.status = SolverStatus::Refused;
    out.raw_status = "refused";
    out.message = e;
    return out;
  }
  StopCallback stop(problem);
  c.callbacks.push_back(&stop);
  ceres::GradientProblem gradient_problem(new MonitoredFunction(problem));  // takes ownership
  ceres::GradientProblemSolver::Summary summary;
  {
    QuietGlog quiet(options.verbosity == 0);
    ceres::Solve(c, gradient_problem, out.x.data(), &summary);
  }
  if (options.verbosity >= 2) std::cout << summary.FullReport() << "\n";
  out.raw_status = termination_name(summary.termination_type);
  out.message = "Ceres: " + summary.message;
  out.iterations = summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
      out.status = SolverStatus::Converged;
      break;
    case ceres::NO_CONVERGENCE:
      out.status = summary.message.find("time") != std::string::npos ? SolverStatus::MaxTime
                                                                     : SolverStatus::MaxIterations;
      break;
    case ceres::FAILURE:
      out.status = SolverStatus::Stalled;  // evaluation failures are turned into Failed by the
                                           // monitor's reason in SolverBase
      break;
    case ceres::USER_SUCCESS:
      out.status = SolverStatus::Stalled;
      break;
    case ceres::USER_FAILURE:
      out.status = SolverStatus::Failed;
      break;
  }
  return out;
}

std::vector<RegisteredSolver> ceres_solvers() {
  std::vector<RegisteredSolver> out;
  for (CeresDirection d :
       {CeresDirection::Lbfgs, CeresDirection::Bfgs, CeresDirection::NonlinearConjugateGradient}) {
    const CeresSolver prototype(d);
    SolverInfo info;
    info.name = prototype.name();
    info.backend = "ceres";
    info.requirements = prototype.capabilities();
    out.push_back({info, [d] { return std::make_unique<CeresSolver>(d); }});
  }
  return out;
}

}  // namespace keel
