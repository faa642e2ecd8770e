#include "solvers/nlopt_solver.hpp"
#include "base/numbers.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlopt.h>

#include "solvers/monitored_problem.hpp"

namespace keel {

namespace {

const char* result_name(nlopt_result r) {
  switch (r) {
    case NLOPT_FAILURE:
      return "NLOPT_FAILURE";
    case NLOPT_INVALID_ARGS:
      return "NLOPT_INVALID_ARGS";
    case NLOPT_OUT_OF_MEMORY:
      return "NLOPT_OUT_OF_MEMORY";
    case NLOPT_ROUNDOFF_LIMITED:
      return "NLOPT_ROUNDOFF_LIMITED";
    case NLOPT_FORCED_STOP:
      return "NLOPT_FORCED_STOP";
    case NLOPT_SUCCESS:
      return "NLOPT_SUCCESS";
    case NLOPT_STOPVAL_REACHED:
      return "NLOPT_STOPVAL_REACHED";
    case NLOPT_FTOL_REACHED:
      return "NLOPT_FTOL_REACHED";
    case NLOPT_XTOL_REACHED:
      return "NLOPT_XTOL_REACHED";
    case NLOPT_MAXEVAL_REACHED:
      return "NLOPT_MAXEVAL_REACHED";
    case NLOPT_MAXTIME_REACHED:
      return "NLOPT_MAXTIME_REACHED";
    default:
      return "NLOPT_UNKNOWN";
  }
}

SolverStatus map_result(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS:
    case NLOPT_STOPVAL_REACHED:
    case NLOPT_FTOL_REACHED:
    case NLOPT_XTOL_REACHED:
      return SolverStatus::Converged;
    case NLOPT_MAXEVAL_REACHED:
      return SolverStatus::MaxIterations;
    case NLOPT_MAXTIME_REACHED:
      return SolverStatus::MaxTime;
    case NLOPT_ROUNDOFF_LIMITED:
      return SolverStatus::Stalled;
    default:
      return SolverStatus::Failed;
  }
}

const char* result_message(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS:
      return "success";
    case NLOPT_STOPVAL_REACHED:
      return "stopval reached";
    case NLOPT_FTOL_REACHED:
      return "relative/absolute objective tolerance reached";
    case NLOPT_XTOL_REACHED:
      return "relative/absolute step tolerance reached";
    case NLOPT_MAXEVAL_REACHED:
      return "maxeval reached";
    case NLOPT_MAXTIME_REACHED:
      return "maxtime reached";
    case NLOPT_ROUNDOFF_LIMITED:
      return "roundoff limited progress";
    case NLOPT_FORCED_STOP:
      return "forced stop";
    case NLOPT_INVALID_ARGS:
      return "invalid arguments";
    case NLOPT_OUT_OF_MEMORY:
      return "out of memory";
    default:
      return "generic failure";
  }
}

nlopt_algorithm nlopt_id(NloptAlgorithm a) {
  switch (a) {
    case NloptAlgorithm::Lbfgs:
      return NLOPT_LD_LBFGS;
    case NloptAlgorithm::Slsqp:
      return NLOPT_LD_SLSQP;
    case NloptAlgorithm::Mma:
      return NLOPT_LD_MMA;
    case NloptAlgorithm::Ccsaq:
      return NLOPT_LD_CCSAQ;
    case NloptAlgorithm::Bobyqa:
      return NLOPT_LN_BOBYQA;
    case NloptAlgorithm::Cobyla:
      return NLOPT_LN_COBYLA;
    case NloptAlgorithm::NelderMead:
      return NLOPT_LN_NELDERMEAD;
    case NloptAlgorithm::Sbplx:
      return NLOPT_LN_SBPLX;
    case NloptAlgorithm::Isres:
      return NLOPT_GN_ISRES;
    case NloptAlgorithm::DirectL:
      return NLOPT_GN_DIRECT_L;
  }
  return NLOPT_LD_LBFGS;
}

const char* short_name(nlopt_algorithm a) {
  switch (a) {
    case NLOPT_LD_LBFGS:
      return "LD_LBFGS";
    case NLOPT_LD_SLSQP:
      return "LD_SLSQP";
    case NLOPT_LD_MMA:
      return "LD_MMA";
    case NLOPT_LD_CCSAQ:
      return "LD_CCSAQ";
    case NLOPT_LN_BOBYQA:
      return "LN_BOBYQA";
    case NLOPT_LN_COBYLA:
      return "LN_COBYLA";
    case NLOPT_LN_NELDERMEAD:
      return "LN_NELDERMEAD";
    case NLOPT_LN_SBPLX:
      return "LN_SBPLX";
    case NLOPT_GN_ISRES:
      return "GN_ISRES";
    case NLOPT_GN_DIRECT_L:
      return "GN_DIRECT_L";
    default:
      return "NLOPT";
  }
}

// Parsed backend options (see nlopt_solver.hpp).
struct Settings {
  double xtol_rel = 0.0;
  double xtol_abs = 0.0;
  double ftol_abs = 0.0;
  double stopval = -kInf;
  double constraint_tolerance = 0.0;
  double initial_step = 0.0;  // 0 = NLopt's heuristic
  long population = 0;        // 0 = NLopt's default
  long vector_storage = 0;    // 0 = NLopt's default
  unsigned long seed = 42;
  long global_evaluations = 0;  // 0 = half of the budget
};

const std::vector<std::string> kKeys = {
    "xtol_rel",     "xtol_abs",   "ftol_abs",       "stopval", "constraint_tolerance",
    "initial_step", "population", "vector_storage", "seed",    "global_evaluations"};

std::string key_list() {
  std::string s;
  for (const auto& k : kKeys) s += (s.empty() ? "" : ", ") + k;
  return s;
}

bool parse_double_or_inf(const std::string& text, double& out) {
  errno = 0;
  char* end = nullptr;
  out = std::strtod(text.c_str(), &end);
  return !text.empty() && *end == '\0' && errno == 0 && !std::isnan(out);
}

bool parse_count(const std::string& text, long& out) {
  errno = 0;
  char* end = nullptr;
  out = std::strtol(text.c_str(), &end, 10);
  return !text.empty() && *end == '\0' && errno == 0 && out >= 0;
}

// Empty on success, else the Refused message.
std::string parse_settings(NloptAlgorithm algorithm, const SolverOptions& o, Settings& s) {
  s.xtol_rel = o.tolerance;
  s.constraint_tolerance = 0.01 * o.feasibility_tolerance;
  for (const auto& [key, value] : o.backend_options) {
    const std::string bad = "NLopt option '" + key + "': invalid value '" + value + "'";
    double d = 0.0;
    long c = 0;
    if (key == "xtol_rel" || key == "xtol_abs" || key == "ftol_abs" ||
        key == "constraint_tolerance" || key == "initial_step") {
      if (!parse_double_or_inf(value, d) || d < 0.0 || !std::isfinite(d)) {
        return bad + " (expected a finite number >= 0)";
      }
      if (key == "xtol_rel") s.xtol_rel = d;
      if (key == "xtol_abs") s.xtol_abs = d;
      if (key == "ftol_abs") s.ftol_abs = d;
      if (key == "constraint_tolerance") s.constraint_tolerance = d;
      if (key == "initial_step") s.initial_step = d;
    } else if (key == "stopval") {
      if (!parse_double_or_inf(value, d)) return bad + " (expected a number)";
      s.stopval = d;
    } else if (key == "population" || key == "vector_storage" || key == "seed" ||
               key == "global_evaluations") {
      if (!parse_count(value, c)) return bad + " (expected an integer >= 0)";
      if (key == "population") s.population = c;
      if (key == "vector_storage") s.vector_storage = c;
      if (key == "seed") s.seed = static_cast<unsigned long>(c);
      if (key == "global_evaluations") {
        if (algorithm != NloptAlgorithm::DirectL) {
          return "NLopt option 'global_evaluations' applies to nlopt:direct_l only";
        }
        s.global_evaluations = c;
      }
    } else {
      return "unknown NLopt option '" + key + "' (accepted: " + key_list() + ")";
    }
  }
  return "";
}

// One inequality row of NLopt's g(x) <= 0 form: sign * (c_row(x) - bound).
struct Row {
  Eigen::Index row;
  double sign;
  double bound;
};

struct Context {
  MonitoredProblem* monitor = nullptr;
  nlopt_opt opt = nullptr;
  std::vector<Row> inequalities, equalities;
  Eigen::VectorXd c;
  Eigen::MatrixXd jacobian;
};

double objective_callback(unsigned n, const double* x, double* grad, void* data) {
  auto& ctx = *static_cast<Context*>(data);
  const Eigen::Map<const Eigen::VectorXd> xv(x, n);
  double f = 0.0;
  bool ok = ctx.monitor->objective(xv, f);
  if (ok && grad != nullptr) {
    Eigen::Map<Eigen::VectorXd> g(grad, n);
    ok = ctx.monitor->gradient(xv, g);
  }
  if (!ok) {
    nlopt_force_stop(ctx.opt);
    if (grad != nullptr) std::fill(grad, grad + n, 0.0);
    return HUGE_VAL;
  }
  return f;
}

void rows_callback(const std::vector<Row>& rows, Context& ctx, unsigned m, double* result,
                   unsigned n, const double* x, double* grad) {
  const Eigen::Map<const Eigen::VectorXd> xv(x, n);
  ctx.c.resize(ctx.monitor->constraint_count());
  bool ok = ctx.monitor->constraints(xv, ctx.c);
  if (ok && grad != nullptr) ok = ctx.monitor->constraint_jacobian(xv, ctx.jacobian);
  if (!ok) {
    nlopt_force_stop(ctx.opt);
    std::fill(result, result + m, 0.0);
    if (grad != nullptr) std::fill(grad, grad + static_cast<size_t>(m) * n, 0.0);
    return;
  }
  for (unsigned k = 0; k < m; ++k) {
    const Row& r = rows[k];
    result[k] = r.sign * (ctx.c[r.row] - r.bound);
    if (grad != nullptr) {
      for (unsigned j = 0; j < n; ++j) grad[k * n + j] = r.sign * ctx.jacobian(r.row, j);
    }
  }
}

void inequality_callback(unsigned m, double* result, unsigned n, const double* x, double* grad,
                         void* data) {
  auto& ctx = *static_cast<Context*>(data);
  rows_callback(ctx.inequalities, ctx, m, result, n, x, grad);
}

void equality_callback(unsigned m, double* result, unsigned n, const double* x, double* grad,
                       void* data) {
  auto& ctx = *static_cast<Context*>(data);
  rows_callback(ctx.equalities, ctx, m, result, n, x, grad);
}

struct OptDeleter {
  void operator()(nlopt_opt opt) const { nlopt_destroy(opt); }
};
using OptPtr = std::unique_ptr<std::remove_pointer_t<nlopt_opt>, OptDeleter>;

struct PhaseResult {
  nlopt_result result = NLOPT_FAILURE;
  std::string error;  // nlopt_get_errmsg, if any
};

// One nlopt_optimize call; `x` is updated in place with NLopt's best point.
PhaseResult run_phase(nlopt_algorithm algorithm, Context& ctx, const Settings& s,
                      const SolverOptions& o, long maxeval, bool local_tolerances,
                      Eigen::VectorXd& x) {
  const unsigned n = static_cast<unsigned>(x.size());
  OptPtr opt(nlopt_create(algorithm, n));
  PhaseResult out;
  if (!opt) {
    out.result = NLOPT_OUT_OF_MEMORY;
    return out;
  }
  ctx.opt = opt.get();
  const Problem& p = ctx.monitor->problem();
  const Eigen::VectorXd lb = p.lower_bounds(), ub = p.upper_bounds();
  nlopt_set_lower_bounds(opt.get(), lb.data());
  nlopt_set_upper_bounds(opt.get(), ub.data());
  nlopt_set_min_objective(opt.get(), objective_callback, &ctx);
  if (!ctx.inequalities.empty()) {
    const std::vector<double> tol(ctx.inequalities.size(), s.constraint_tolerance);
    nlopt_add_inequality_mconstraint(opt.get(), static_cast<unsigned>(ctx.inequalities.size()),
                                     inequality_callback, &ctx, tol.data());
  }
  if (!ctx.equalities.empty()) {
    const std::vector<double> tol(ctx.equalities.size(), s.constraint_tolerance);
    nlopt_add_equality_mconstraint(opt.get(), static_cast<unsigned>(ctx.equalities.size()),
                                   equality_callback, &ctx, tol.data());
  }
  if (local_tolerances) {
    nlopt_set_ftol_rel(opt.get(), o.tolerance);
    nlopt_set_xtol_rel(opt.get(), s.xtol_rel);
    nlopt_set_ftol_abs(opt.get(), s.ftol_abs);
    nlopt_set_xtol_abs1(opt.get(), s.xtol_abs);
  }
  nlopt_set_stopval(opt.get(), s.stopval);
  nlopt_set_maxeval(opt.get(), static_cast<int>(std::min<long>(maxeval, 2000000000L)));
  if (o.time_limit > 0.0) {
    nlopt_set_maxtime(opt.get(), std::max(o.time_limit - ctx.monitor->elapsed_seconds(), 1e-6));
  }
  if (s.initial_step > 0.0) nlopt_set_initial_step1(opt.get(), s.initial_step);
  if (s.population > 0) nlopt_set_population(opt.get(), static_cast<unsigned>(s.population));
  if (s.vector_storage > 0) {
    nlopt_set_vector_storage(opt.get(), static_cast<unsigned>(s.vector_storage));
  }
  nlopt_srand(s.seed);
  double f = 0.0;
  out.result = nlopt_optimize(opt.get(), x.data(), &f);
  if (const char* msg = nlopt_get_errmsg(opt.get()); msg != nullptr) out.error = msg;
  ctx.opt = nullptr;
  return out;
}

std::string describe(nlopt_algorithm a, const PhaseResult& r) {
  std::string s = std::string(short_name(a)) + ": " + result_message(r.result);
  if (!r.error.empty()) s += " (" + r.error + ")";
  return s;
}

}  // namespace

std::string nlopt_algorithm_key(NloptAlgorithm algorithm) {
  switch (algorithm) {
    case NloptAlgorithm::Lbfgs:
      return "lbfgs";
    case NloptAlgorithm::Slsqp:
      return "slsqp";
    case NloptAlgorithm::Mma:
      return "mma";
    case NloptAlgorithm::Ccsaq:
      return "ccsaq";
    case NloptAlgorithm::Bobyqa:
      return "bobyqa";
    case NloptAlgorithm::Cobyla:
      return "cobyla";
    case NloptAlgorithm::NelderMead:
      return "neldermead";
    case NloptAlgorithm::Sbplx:
      return "sbplx";
    case NloptAlgorithm::Isres:
      return "isres";
    case NloptAlgorithm::DirectL:
      return "direct_l";
  }
  return "unknown";
}

std::string NloptSolver::name() const {
  return "nlopt:" + nlopt_algorithm_key(algorithm_);
}

SolverRequirements NloptSolver::capabilities() const {
  SolverRequirements r;
  r.supports_bounds = true;
  switch (algorithm_) {
    case NloptAlgorithm::Lbfgs:
      r.needs_gradient = true;
      break;
    case NloptAlgorithm::Slsqp:
      r.needs_gradient = true;
      r.supports_inequality_constraints = true;
      r.supports_equality_constraints = true;
      break;
    case NloptAlgorithm::Mma:
    case NloptAlgorithm::Ccsaq:
      r.needs_gradient = true;
      r.supports_inequality_constraints = true;
      break;
    case NloptAlgorithm::Bobyqa:
    case NloptAlgorithm::NelderMead:
    case NloptAlgorithm::Sbplx:
      r.derivative_free = true;
      break;
    case NloptAlgorithm::Cobyla:
      r.derivative_free = true;
      r.supports_inequality_constraints = true;
      r.supports_equality_constraints = true;
      break;
    case NloptAlgorithm::Isres:
      r.derivative_free = true;
      r.global = true;
      r.supports_inequality_constraints = true;
      r.supports_equality_constraints = true;
      break;
    case NloptAlgorithm::DirectL:
      r.derivative_free = true;
      r.global = true;
      break;
  }
  return r;
}

std::string NloptSolver::check_backend_options(const Problem&, const SolverOptions& options) const {
  Settings s;
  return parse_settings(algorithm_, options, s);
}

SolverBase::BackendResult NloptSolver::run(MonitoredProblem& problem, const Eigen::VectorXd& x0,
                                           const SolverOptions& options) const {
  Settings s;
  BackendResult out;
  out.x = x0;
  if (std::string e = parse_settings(algorithm_, options, s); !e.empty()) {
    out.status = SolverStatus::Refused;
    out.raw_status = "refused";
    out.message = e;
    return out;
  }
  Context ctx;
  ctx.monitor = &problem;
  const Problem& p = problem.problem();
  if (problem.constraint_count() > 0) {
    const Eigen::VectorXd cl = p.constraint_lower_bounds(), cu = p.constraint_upper_bounds();
    for (Eigen::Index i = 0; i < cl.size(); ++i) {
      if (cl[i] == cu[i]) {
        ctx.equalities.push_back({i, 1.0, cl[i]});
        continue;
      }
      if (std::isfinite(cu[i])) ctx.inequalities.push_back({i, 1.0, cu[i]});
      if (std::isfinite(cl[i])) ctx.inequalities.push_back({i, -1.0, cl[i]});
    }
  }
  const long budget = std::min<long>(options.max_iterations, options.max_evaluations);
  problem.limit_evaluations(budget);  // some NLopt algorithms overrun maxeval by one
  const nlopt_algorithm main = nlopt_id(algorithm_);

  if (algorithm_ != NloptAlgorithm::DirectL) {
    const PhaseResult r = run_phase(main, ctx, s, options, budget, true, out.x);
    out.status = map_result(r.result);
    out.raw_status = result_name(r.result);
    out.message = describe(main, r);
    out.iterations = static_cast<int>(problem.objective_evaluations());
    return out;
  }

  // DIRECT-L on part of the budget, then a local refinement from its best point.
  long global = s.global_evaluations > 0 ? s.global_evaluations : budget / 2;
  global = std::clamp(global, 1L, budget);
  const PhaseResult g = run_phase(main, ctx, s, options, global, false, out.x);
  out.raw_status = std::string(short_name(main)) + ": " + result_name(g.result);
  out.message = describe(main, g);
  out.iterations = static_cast<int>(problem.objective_evaluations());
  const bool global_ok =
      g.result == NLOPT_MAXEVAL_REACHED || map_result(g.result) == SolverStatus::Converged;
  if (!global_ok) {
    out.status = map_result(g.result);
    return out;
  }
  const long remaining = budget - problem.objective_evaluations();
  if (remaining <= 0) {
    out.status = SolverStatus::MaxIterations;
    out.message += "; no evaluations left for the local refinement";
    return out;
  }
  const nlopt_algorithm local = p.capabilities().gradient ? NLOPT_LD_LBFGS : NLOPT_LN_BOBYQA;
  const PhaseResult l = run_phase(local, ctx, s, options, remaining, true, out.x);
  out.status = map_result(l.result);
  out.raw_status += std::string("; ") + short_name(local) + ": " + result_name(l.result);
  out.message += "; " + describe(local, l);
  out.iterations = static_cast<int>(problem.objective_evaluations());
  return out;
}

std::vector<RegisteredSolver> nlopt_solvers() {
  std::vector<RegisteredSolver> out;
  for (NloptAlgorithm a :
       {NloptAlgorithm::Lbfgs, NloptAlgorithm::Slsqp, NloptAlgorithm::Mma, NloptAlgorithm::Ccsaq,
        NloptAlgorithm::Bobyqa, NloptAlgorithm::Cobyla, NloptAlgorithm::NelderMead,
        NloptAlgorithm::Sbplx, NloptAlgorithm::Isres, NloptAlgorithm::DirectL}) {
    const NloptSolver prototype(a);
    SolverInfo info;
    info.name = prototype.name();
    info.backend = "nlopt";
    info.requirements = prototype.capabilities();
    info.recommended_options = [](const Problem& problem) {
      std::map<std::string, std::string> o;
      const double step = problem.initial_step();
      if (std::isfinite(step) && step > 0.0) {
        char buf[32];
        const auto r = std::to_chars(buf, buf + sizeof buf, step);  // shortest round trip
        o["initial_step"] = std::string(buf, r.ptr);
      }
      return o;
    };
    out.push_back({info, [a] { return std::make_unique<NloptSolver>(a); }});
  }
  return out;
}

}  // namespace keel
