#include "solvers/ipopt_solver.hpp"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>

#include "solvers/monitored_problem.hpp"

namespace keel {

namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt treats bounds beyond +-1e19 (nlp_{lower,upper}_bound_inf) as infinite.
constexpr double kIpoptInfinity = 1e20;

double to_ipopt(double bound) {
  if (bound == std::numeric_limits<double>::infinity()) return kIpoptInfinity;
  if (bound == -std::numeric_limits<double>::infinity()) return -kIpoptInfinity;
  return bound;
}

// The Problem as an Ipopt TNLP; every evaluation goes through the monitor.
class ProblemTnlp final : public Ipopt::TNLP {
 public:
  ProblemTnlp(MonitoredProblem& monitor, const Eigen::VectorXd& x0)
      : monitor_(monitor), x0_(x0), n_(monitor.dimension()), m_(monitor.constraint_count()) {
    const Problem& p = monitor.problem();
    lb_ = p.lower_bounds();
    ub_ = p.upper_bounds();
    if (m_ > 0) {
      cl_ = p.constraint_lower_bounds();
      cu_ = p.constraint_upper_bounds();
      structure_ = p.constraint_jacobian_structure();
    }
    if (structure_.empty()) {  // dense: entry k = i * n + j is (row i, column j)
      for (Eigen::Index i = 0; i < m_; ++i)
        for (Eigen::Index j = 0; j < n_; ++j) structure_.emplace_back(i, j);
    }
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = static_cast<Index>(n_);
    m = static_cast<Index>(m_);
    nnz_jac_g = static_cast<Index>(structure_.size());
    nnz_h_lag = 0;  // limited-memory Hessian: eval_h is never called
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = to_ipopt(lb_[i]);
      x_u[i] = to_ipopt(ub_[i]);
    }
    for (Index i = 0; i < m; ++i) {
      g_l[i] = to_ipopt(cl_[i]);
      g_u[i] = to_ipopt(cu_[i]);
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (init_z || init_lambda) return false;  // no multiplier warm start offered
    if (init_x) Eigen::Map<Eigen::VectorXd>(x, n) = x0_;
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj_value) override {
    return monitor_.objective(Eigen::Map<const Eigen::VectorXd>(x, n), obj_value);
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad_f) override {
    Eigen::Map<Eigen::VectorXd> g(grad_f, n);
    return monitor_.gradient(Eigen::Map<const Eigen::VectorXd>(x, n), g);
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    Eigen::Map<Eigen::VectorXd> c(g, m);
    return monitor_.constraints(Eigen::Map<const Eigen::VectorXd>(x, n), c);
  }

  // The problem's declared structure (or dense): entry k is structure_[k].
  bool eval_jac_g(Index n, const Number* x, bool, Index, Index, Index* i_row, Index* j_col,
                  Number* values) override {
    if (values == nullptr) {
      for (std::size_t k = 0; k < structure_.size(); ++k) {
        i_row[k] = static_cast<Index>(structure_[k].first);
        j_col[k] = static_cast<Index>(structure_[k].second);
      }
      return true;
    }
    if (!monitor_.constraint_jacobian(Eigen::Map<const Eigen::VectorXd>(x, n), jacobian_)) {
      return false;
    }
    for (std::size_t k = 0; k < structure_.size(); ++k) {
      values[k] = jacobian_(structure_[k].first, structure_[k].second);
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    if (x != nullptr) x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number, Number, Number, Number,
                             Number, Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = static_cast<int>(iter);
    return monitor_.keep_going();
  }

  const Eigen::VectorXd& x() const { return x_; }
  int iterations() const { return iterations_; }

 private:
  MonitoredProblem& monitor_;
  Eigen::VectorXd x0_;
  Eigen::Index n_, m_;
  std::vector<std::pair<Eigen::Index, Eigen::Index>> structure_;
  Eigen::VectorXd lb_, ub_, cl_, cu_;
  Eigen::MatrixXd jacobian_;
  Eigen::VectorXd x_;
  int iterations_ = 0;
};

struct StatusInfo {
  SolverStatus status;
  const char* raw;
  const char* message;
};

StatusInfo map_status(Ipopt::ApplicationReturnStatus s) {
  using S = SolverStatus;
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return {S::Converged, "Solve_Succeeded", "optimal solution found (tol)"};
    case Ipopt::Solved_To_Acceptable_Level:
      return {S::Converged, "Solved_To_Acceptable_Level",
              "solved to the acceptable level (acceptable_tol), not to tol"};
    case Ipopt::Infeasible_Problem_Detected:
      return {S::Infeasible, "Infeasible_Problem_Detected",
              "converged to a point of local infeasibility"};
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return {S::Stalled, "Search_Direction_Becomes_Too_Small",
              "search direction became too small; optimality not certified"};
    case Ipopt::Diverging_Iterates:
      return {S::Failed, "Diverging_Iterates", "iterates diverged"};
    case Ipopt::User_Requested_Stop:
      return {S::Failed, "User_Requested_Stop", "stopped by the intermediate callback"};
    case Ipopt::Feasible_Point_Found:
      return {S::Stalled, "Feasible_Point_Found", "feasible point found; optimality not certified"};
    case Ipopt::Maximum_Iterations_Exceeded:
      return {S::MaxIterations, "Maximum_Iterations_Exceeded", "max_iter reached"};
    case Ipopt::Restoration_Failed:
      return {S::Stalled, "Restoration_Failed", "restoration phase failed"};
    case Ipopt::Error_In_Step_Computation:
      return {S::Failed, "Error_In_Step_Computation", "error in step computation"};
    case Ipopt::Maximum_CpuTime_Exceeded:
      return {S::MaxTime, "Maximum_CpuTime_Exceeded", "max_cpu_time reached"};
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return {S::Failed, "Not_Enough_Degrees_Of_Freedom", "too few degrees of freedom"};
    case Ipopt::Invalid_Problem_Definition:
      return {S::Failed, "Invalid_Problem_Definition", "invalid problem definition"};
    case Ipopt::Invalid_Option:
      return {S::Refused, "Invalid_Option", "invalid Ipopt option"};
    case Ipopt::Invalid_Number_Detected:
      return {S::Failed, "Invalid_Number_Detected", "invalid number (NaN/Inf) detected"};
    case Ipopt::Unrecoverable_Exception:
      return {S::Failed, "Unrecoverable_Exception", "unrecoverable exception inside Ipopt"};
    case Ipopt::NonIpopt_Exception_Thrown:
      return {S::Failed, "NonIpopt_Exception_Thrown", "non-Ipopt exception thrown"};
    case Ipopt::Insufficient_Memory:
      return {S::Failed, "Insufficient_Memory", "insufficient memory"};
    case Ipopt::Internal_Error:
      return {S::Failed, "Internal_Error", "internal error"};
  }
  return {S::Failed, "Unknown", "unknown Ipopt return status"};
}

// Applies one backend option by its registered type; empty on success, else the error.
std::string apply_option(Ipopt::IpoptApplication& app, const std::string& key,
                         const std::string& value) {
  Ipopt::SmartPtr<const Ipopt::RegisteredOption> option = app.RegOptions()->GetOption(key);
  if (Ipopt::IsNull(option)) return "unknown Ipopt option '" + key + "'";
  const std::string bad = "Ipopt option '" + key + "': invalid value '" + value + "'";
  bool ok = false;
  errno = 0;
  char* end = nullptr;
  switch (option->Type()) {
    case Ipopt::OT_Number: {
      const double v = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || errno != 0 || !std::isfinite(v)) {
        return bad + " (expected a number)";
      }
      ok = app.Options()->SetNumericValue(key, v);
      break;
    }
    case Ipopt::OT_Integer: {
      const long v = std::strtol(value.c_str(), &end, 10);
      if (value.empty() || *end != '\0' || errno != 0 || v < INT_MIN || v > INT_MAX) {
        return bad + " (expected an integer)";
      }
      ok = app.Options()->SetIntegerValue(key, static_cast<Index>(v));
      break;
    }
    case Ipopt::OT_String:
      ok = app.Options()->SetStringValue(key, value);
      break;
    case Ipopt::OT_Unknown:
      break;
  }
  return ok ? "" : bad;
}

// Sets keel's derived options, then the backend options; empty on success.
std::string configure(Ipopt::IpoptApplication& app, const SolverOptions& o) {
  Ipopt::OptionsList& opts = *app.Options();
  const int print_level = o.verbosity == 0   ? 0
                          : o.verbosity == 1 ? 3
                                             : std::min(12, 5 + (o.verbosity - 2));
  opts.SetIntegerValue("print_level", print_level);
  opts.SetStringValue("sb", "yes");
  opts.SetStringValue("hessian_approximation", "limited-memory");
  opts.SetNumericValue("tol", o.tolerance);
  opts.SetIntegerValue("max_iter", o.max_iterations);
  opts.SetNumericValue("constr_viol_tol", o.feasibility_tolerance);
  if (o.time_limit > 0.0) opts.SetNumericValue("max_cpu_time", o.time_limit);
  for (const auto& [key, value] : o.backend_options) {
    if (std::string e = apply_option(app, key, value); !e.empty()) return e;
  }
  return "";
}

}  // namespace

SolverRequirements IpoptSolver::capabilities() const {
  SolverRequirements r;
  r.needs_gradient = true;
  r.supports_bounds = true;
  r.supports_inequality_constraints = true;
  r.supports_equality_constraints = true;
  return r;
}

std::string IpoptSolver::check_backend_options(const Problem&, const SolverOptions& options) const {
  if (options.backend_options.empty()) return "";
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(false);
  return configure(*app, options);
}

SolverBase::BackendResult IpoptSolver::run(MonitoredProblem& problem, const Eigen::VectorXd& x0,
                                           const SolverOptions& options) const {
  BackendResult out;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app =
      new Ipopt::IpoptApplication(/*create_console_out=*/options.verbosity > 0);
  if (std::string e = configure(*app, options); !e.empty()) {
    out.status = SolverStatus::Refused;
    out.raw_status = "Invalid_Option";
    out.message = e;
    out.x = x0;
    return out;
  }
  Ipopt::ApplicationReturnStatus status = app->Initialize("");  // "": no ipopt.opt file
  if (status != Ipopt::Solve_Succeeded) {
    const StatusInfo info = map_status(status);
    out.status = info.status;
    out.raw_status = info.raw;
    out.message = std::string("Ipopt initialization failed: ") + info.message;
    out.x = x0;
    return out;
  }
  auto* tnlp = new ProblemTnlp(problem, x0);
  Ipopt::SmartPtr<Ipopt::TNLP> owner = tnlp;
  status = app->OptimizeTNLP(owner);
  const StatusInfo info = map_status(status);
  out.status = info.status;
  out.raw_status = info.raw;
  out.message = std::string("Ipopt: ") + info.message;
  out.iterations = tnlp->iterations();
  out.x = tnlp->x().size() == x0.size() ? tnlp->x() : Eigen::VectorXd();
  return out;
}

std::vector<RegisteredSolver> ipopt_solvers() {
  SolverInfo info;
  info.name = "ipopt";
  info.backend = "ipopt";
  info.requirements = IpoptSolver().capabilities();
  info.thread_safe = false;
  return {{info, [] { return std::make_unique<IpoptSolver>(); }}};
}

}  // namespace keel
