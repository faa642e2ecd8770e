#include "studies/tune.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "models/quadrotor.hpp"
#include "models/quadrotor_control.hpp"
#include "solvers/multistart.hpp"
#include "solvers/registry.hpp"
#include "studies/json_util.hpp"

namespace keel::studies {

namespace {

using nlohmann::json;

std::string tune_fmt(double v, const char* f = "%.4g") {
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

json design_json(const LqrTunedDesign& d) {
  return {{"q", vector_json(d.q)},
          {"r", vector_json(d.r)},
          {"K", matrix_json(d.K)},
          {"eigenvalues", poles_json(d.eigenvalues)},
          {"psi_total", d.psi_total},
          {"real_radius", d.real_radius},
          {"spectral_abscissa", d.spectral_abscissa},
          {"cost", d.cost},
          {"cost_ratio", d.cost_ratio}};
}

double improvement(const LqrWeightTuning& problem, const LqrTunedDesign& d) {
  return problem.options().objective == LqrTuningObjective::Psi
             ? problem.nominal().psi_total / d.psi_total
             : d.real_radius / problem.nominal().real_radius;
}

std::string json_number(const json& v, const char* f = "%.4g") {
  return v.is_number() ? tune_fmt(v.get<double>(), f) : std::string("-");
}

}  // namespace

SolverOptions lqr_tuning_solver_options(const std::string& solver, const LqrWeightTuning& problem) {
  SolverOptions o;
  o.tolerance = 1e-8;
  o.max_iterations = 2000;
  o.time_limit = 20.0;
  o.backend_options = recommended_options(solver, problem);
  return o;
}

ResultValidator lqr_tuning_validator(const LqrWeightTuning& problem) {
  // Independent recomputation of a returned point (kernels, not the derivative code).
  return [&problem](const Eigen::VectorXd& x) -> std::string {
    const LqrTuningOptions& o = problem.options();
    const double abscissa_limit = -problem.sigma_min() + 1e-6;
    const double cost_limit = 1.0 + o.cost_margin + 1e-6;
    const LqrTunedDesign d = problem.design(x);
    if (d.spectral_abscissa > abscissa_limit) {
      return "recomputed spectral abscissa " + tune_fmt(d.spectral_abscissa) + " > " +
             tune_fmt(-problem.sigma_min());
    }
    if (d.cost_ratio > cost_limit)
      return "recomputed cost ratio " + tune_fmt(d.cost_ratio) + " > limit";
    const double f =
        o.objective == LqrTuningObjective::Psi ? std::log(d.psi_total) : -std::log(d.real_radius);
    if (std::abs(f - problem.objective(x)) > 1e-6 * std::max(1.0, std::abs(f))) {
      return "recomputed objective " + tune_fmt(f, "%.10g") + " differs";
    }
    return "";
  };
}

LqrWeightTuning quadrotor_lqr_tuning(const LqrTuningOptions& options) {
  const models::QuadrotorParameters p;
  const StateSpace rot = models::rotational_subsystem(
      models::linearize_quadrotor(models::QuadrotorState::Zero(), models::hover_input(p), p));
  const models::QuadrotorState X0 = models::seed_initial_condition();
  return LqrWeightTuning(rot, models::default_attitude_q().diagonal(),
                         models::default_attitude_r().diagonal(), X0.tail(6), options);
}

json lqr_tuning_report(const std::string& case_name, const LqrWeightTuning& problem,
                       const std::vector<std::string>& solvers,
                       const std::function<void(const std::string&)>& progress) {
  const LqrTuningOptions& o = problem.options();
  json report = {{"case", case_name},
                 {"objective", to_string(o.objective)},
                 {"sigma_min", problem.sigma_min()},
                 {"cost_margin", o.cost_margin},
                 {"log_range", o.log_range},
                 {"nominal", design_json(problem.nominal())},
                 {"runs", json::array()},
                 {"best", nullptr}};
  const ResultValidator validate = lqr_tuning_validator(problem);
  double best_objective = std::numeric_limits<double>::infinity();
  for (const std::string& name : solvers) {
    const std::unique_ptr<Solver> solver = make_solver(name);
    const std::string reason = solver->unsupported_reason(problem);
    if (!reason.empty()) {
      report["runs"].push_back({{"solver", name},
                                {"start", "-"},
                                {"status", "refused"},
                                {"message", reason},
                                {"accepted", false}});
      if (progress) progress(name + ": refused (" + reason + ")");
      continue;
    }
    const MultiStartResult ms = multi_start(*solver, problem, problem.starting_points(),
                                            lqr_tuning_solver_options(name, problem), validate);
    for (const MultiStartRun& run : ms.runs) {
      const SolverResult& r = run.result;
      json j = {{"solver", name},
                {"start", run.start},
                {"status", to_string(r.status)},
                {"message", r.message},
                {"objective_start", run.start_objective},
                {"objective", std::isfinite(r.objective) ? json(r.objective) : json(nullptr)},
                {"abscissa",
                 r.constraint_values.size() == 2 ? json(r.constraint_values[0]) : json(nullptr)},
                {"cost_ratio",
                 r.constraint_values.size() == 2 ? json(r.constraint_values[1]) : json(nullptr)},
                {"max_violation", std::isfinite(r.max_constraint_violation)
                                      ? json(r.max_constraint_violation)
                                      : json(nullptr)},
                {"iterations", r.iterations},
                {"objective_evaluations", r.objective_evaluations},
                {"gradient_evaluations", r.gradient_evaluations},
                {"wall_time_s", r.wall_time_seconds},
                {"accepted", run.accepted},
                {"improvement", nullptr}};
      if (run.accepted) {
        const LqrTunedDesign d = problem.design(r.x);
        j["improvement"] = improvement(problem, d);
        if (r.objective < best_objective) {
          best_objective = r.objective;
          report["best"] = {{"solver", name},
                            {"start", run.start},
                            {"improvement", improvement(problem, d)},
                            {"design", design_json(d)}};
        }
      }
      if (progress) {
        progress(
            name + " from " + run.start + ": " + to_string(r.status) +
            (run.accepted ? ", improvement x" + tune_fmt(j["improvement"].get<double>()) : "") +
            " (" + tune_fmt(r.wall_time_seconds, "%.3f") + " s)");
      }
      report["runs"].push_back(j);
    }
  }
  return report;
}

std::string lqr_tuning_markdown(const json& report) {
  std::ostringstream os;
  const bool psi = report["objective"] == "psi";
  os << "# LQR weight tuning: " << report["case"].get<std::string>() << ", objective "
     << (psi ? "min Psi_total" : "max r_R") << " with respect to K\n\n";
  os << "Variables: log of the diagonal entries of Q (6) and R (3), each within "
     << tune_fmt(std::exp(report["log_range"].get<double>())) << "x of the nominal value. "
     << "Constraints: spectral abscissa <= " << tune_fmt(-report["sigma_min"].get<double>())
     << " 1/s, cost from the seed initial condition under the nominal weights <= "
     << tune_fmt(1.0 + report["cost_margin"].get<double>()) << " x the optimal cost "
     << "(docs/lqr-tuning.md).\n\n";
  os << "| solver | start | status | f start | f | abscissa | cost ratio | improvement | "
        "iterations | f evals | grad evals | time (s) |\n";
  os << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : report["runs"]) {
    if (r["status"] == "refused") {
      os << "| " << r["solver"].get<std::string>()
         << " | - | refused: " << r["message"].get<std::string>() << " | | | | | | | | | |\n";
      continue;
    }
    os << "| " << r["solver"].get<std::string>() << " | " << r["start"].get<std::string>() << " | "
       << r["status"].get<std::string>() << (r["accepted"].get<bool>() ? "" : " (rejected)")
       << " | " << json_number(r["objective_start"], "%.6g") << " | "
       << json_number(r["objective"], "%.6g") << " | " << json_number(r["abscissa"]) << " | "
       << json_number(r["cost_ratio"], "%.5g") << " | " << json_number(r["improvement"]) << " | "
       << r["iterations"].get<int>() << " | " << r["objective_evaluations"].get<long>() << " | "
       << r["gradient_evaluations"].get<long>() << " | " << json_number(r["wall_time_s"], "%.3f")
       << " |\n";
  }
  os << "\nImprovement is given for accepted runs only (converged, and the independent "
        "recomputation of the design meets both constraints and reproduces f).\n";
  auto design_table = [&](const json& d, const std::string& title) {
    os << "\n## " << title << "\n\n";
    os << "q = diag(Q) = [";
    for (std::size_t i = 0; i < d["q"].size(); ++i) os << (i ? ", " : "") << tune_fmt(d["q"][i]);
    os << "], r = diag(R) = [";
    for (std::size_t i = 0; i < d["r"].size(); ++i) os << (i ? ", " : "") << tune_fmt(d["r"][i]);
    os << "]\n\nK (u2..u4 = -K [phi phid theta thetad psi psid]):\n\n```\n";
    for (const json& row : d["K"]) {
      for (const json& v : row) os << tune_fmt(v.get<double>(), "%11.4g");
      os << "\n";
    }
    os << "```\n\nPsi_total " << tune_fmt(d["psi_total"]) << ", r_R " << tune_fmt(d["real_radius"])
       << ", spectral abscissa " << tune_fmt(d["spectral_abscissa"]) << " 1/s, cost ratio "
       << tune_fmt(d["cost_ratio"], "%.5g") << "; eigenvalues:";
    for (const json& e : d["eigenvalues"]) {
      os << " " << tune_fmt(e[0]) << (e[1].get<double>() < 0 ? "" : "+") << tune_fmt(e[1]) << "j";
    }
    os << "\n";
  };
  design_table(report["nominal"], "Nominal design (default Q, R)");
  if (report["best"].is_null()) {
    os << "\nNo run was accepted: no tuned design.\n";
  } else {
    const json& b = report["best"];
    design_table(b["design"], "Tuned design (best accepted run: " + b["solver"].get<std::string>() +
                                  " from " + b["start"].get<std::string>() + ")");
    os << "\nImprovement: " << (psi ? "Psi_0 / Psi = " : "r_R / r_R0 = ")
       << tune_fmt(b["improvement"].get<double>()) << ".\n";
  }
  return os.str();
}

std::string lqr_tuning_csv(const json& report) {
  std::ostringstream os;
  os << "solver,start,status,objective_start,objective,abscissa,cost_ratio,improvement,"
        "iterations,objective_evaluations,gradient_evaluations,wall_time_s,accepted\n";
  for (const json& r : report["runs"]) {
    auto num = [&](const char* key) {
      return r.contains(key) && r[key].is_number() ? tune_fmt(r[key].get<double>(), "%.10g")
                                                   : std::string();
    };
    os << r["solver"].get<std::string>() << "," << r["start"].get<std::string>() << ","
       << r["status"].get<std::string>() << "," << num("objective_start") << "," << num("objective")
       << "," << num("abscissa") << "," << num("cost_ratio") << "," << num("improvement") << ","
       << num("iterations") << "," << num("objective_evaluations") << ","
       << num("gradient_evaluations") << "," << num("wall_time_s") << ","
       << (r["accepted"].get<bool>() ? "true" : "false") << "\n";
  }
  return os.str();
}

}  // namespace keel::studies
