#include "studies/realize.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <variant>

#include "base/error.hpp"
#include "problems/case_file.hpp"
#include "solvers/multistart.hpp"
#include "solvers/registry.hpp"
#include "studies/bounds.hpp"
#include "studies/json_util.hpp"
#include "studies/report.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/stability_verdict.hpp"

namespace keel::studies {

namespace {

using nlohmann::json;

double get_or_nan(const json& v) {
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

// r_R is a distance to instability only for a loop known to be stable: where the search's
// stability is not established, every reported r_R is null with this note (and not computed).
bool reports_radius(const RealizationSearch& search) {
  return search.stability().verdict != StabilityVerdict::NotEstablished;
}
std::string not_established_note(const RealizationSearch& search) {
  return "stability not established: " + search.stability().reason;
}

// Psi and r_R of the standard forms (continuous realizations) in the loop of `search`
// (discretized like it).
// "l2_sensitivity", "noise_gain" and "delta_psi_total" of a realization, for a search whose
// objective uses them (null, with "fwl_note" saying why, where one could not be computed); no
// keys for a search that does not use them.
void add_fwl_measures(json& j, const RealizationSearch& search, double l2, double noise,
                      double delta_psi, const std::string& note = "") {
  if (search.uses_l2_sensitivity()) j["l2_sensitivity"] = number_or_null(l2);
  if (search.uses_noise_gain()) j["noise_gain"] = number_or_null(noise);
  if (search.uses_delta_form()) {
    j["delta_psi_total"] = number_or_null(delta_psi);
  }
  if (!note.empty()) j["fwl_note"] = note;
}

json standard_forms(const RealizationSearch& search, const std::vector<ControllerForm>& forms) {
  json out = json::array();
  const double h = search.sample_time();
  const bool radius = reports_radius(search);
  for (const ControllerForm& f : forms) {
    const StateSpace k = h > 0 && !f.system.is_discrete()
                             ? discretize(f.system, h, Discretization::Tustin)
                             : f.system;
    const RealizationMeasures m = search.measures(k, radius);
    out.push_back(
        {{"name", f.name},
         {"psi_total", number_or_null(m.psi)},
         {"real_radius", radius ? number_or_null(m.real_radius) : json(nullptr)},
         {"real_radius_certified", radius && m.real_radius_certified},
         {"real_radius_note", radius ? m.real_radius_note : not_established_note(search)}});
    add_fwl_measures(out.back(), search, m.l2, m.noise, m.delta_psi, m.fwl_note);
  }
  return out;
}

json run_json(const RealizationSearch& search, const MultiStartRun& r) {
  double psi = std::numeric_limits<double>::quiet_NaN(), rr = psi, l2 = psi, noise = psi;
  const bool uses_l2 = search.uses_l2_sensitivity(), uses_noise = search.uses_noise_gain();
  const bool uses_delta = search.uses_delta_form();
  double delta_psi = psi;
  if (r.result.x.size() == search.dimension() && r.result.x.allFinite()) {
    try {
      const Eigen::MatrixXd T = search.transform(r.result.x);
      psi = search.psi(T);
      if (reports_radius(search)) rr = search.real_radius(T);
      if (uses_l2) l2 = search.l2_sensitivity(T);
      if (uses_noise) noise = search.noise_gain(T);
      if (uses_delta) delta_psi = search.delta_psi(T);
    } catch (const std::exception&) {
    }
  }
  double psi0 = std::numeric_limits<double>::quiet_NaN();
  for (const StartingPoint& s : search.starting_points()) {
    if (s.name == r.start) {
      try {
        psi0 = search.psi(search.transform(s.x));
      } catch (const std::exception&) {
      }
    }
  }
  json run = {{"start", r.start},
              {"psi_start", number_or_null(psi0)},
              {"status", to_string(r.result.status)},
              {"raw_status", r.result.raw_status},
              {"message", r.result.message},
              {"objective_start", number_or_null(r.start_objective)},
              {"objective", number_or_null(r.result.objective)},
              {"psi_total", number_or_null(psi)},
              {"real_radius", number_or_null(rr)},
              {"iterations", r.result.iterations},
              {"objective_evaluations", r.result.objective_evaluations},
              {"gradient_evaluations", r.result.gradient_evaluations},
              {"wall_time_s", r.result.wall_time_seconds},
              {"accepted", r.accepted}};
  // An evaluation that failed leaves NaN: the key is there (null) whenever the search uses it.
  if (uses_l2) run["l2_sensitivity"] = number_or_null(l2);
  if (uses_noise) run["noise_gain"] = number_or_null(noise);
  if (uses_delta) run["delta_psi_total"] = number_or_null(delta_psi);
  return run;
}

// max r_R by the epigraph form with an exchange of frequencies: solve with the current set, add
// the true critical frequency of r_R at the solution, repeat until exp(-s) equals r_R(T) (to
// 1e-6 relative) or max_rounds. Evaluations, iterations and time are summed over rounds; the
// result's objective is -log r_R(T) (the search's objective), so runs compare with the
// derivative-free form.
MultiStartRun epigraph_run(const RealizationSearch& search, const Solver& solver,
                           const StartingPoint& start, const SolverOptions& options,
                           const ResultValidator& validate, int max_rounds = 12) {
  MultiStartRun run;
  run.start = start.name;
  run.start_objective = search.objective(start.x);
  std::vector<double> freqs{0.0};
  const RealStabilityRadius r0 = search.real_radius_detail(search.transform(start.x));
  freqs.push_back(r0.frequency);
  Eigen::VectorXd x = start.x;
  SolverResult total;
  total.solver = solver.name();
  for (int round = 0; round < max_rounds; ++round) {
    const RealRadiusEpigraph epi(search, freqs);
    Eigen::VectorXd z(x.size() + 1);
    z.head(x.size()) = x;
    z[x.size()] = epi.max_log_mu(x);
    const SolverResult r = solver.solve(epi, z, options);
    total.iterations += r.iterations;
    total.objective_evaluations += r.objective_evaluations;
    total.gradient_evaluations += r.gradient_evaluations;
    total.wall_time_seconds += r.wall_time_seconds;
    // No history: the epigraph objective s is an auxiliary variable, and its values at the
    // (infeasible) iterates are not values of -log r_R (a best-so-far of them runs far below).
    total.status = r.status;
    total.raw_status = r.raw_status;
    if (!r.converged()) {
      total.message = "epigraph round " + std::to_string(round + 1) + ": " + r.message;
      total.x = r.x.size() ? Eigen::VectorXd(r.x.head(x.size())) : x;
      break;
    }
    x = r.x.head(x.size());
    const RealStabilityRadius rr = search.real_radius_detail(search.transform(x));
    const double s = r.x[x.size()];
    total.x = x;
    total.objective = -std::log(rr.radius);
    total.message = std::to_string(round + 1) + " epigraph rounds, " +
                    std::to_string(freqs.size()) + " frequencies";
    if (-std::log(rr.radius) <= s + 1e-6) break;  // the set already holds the critical frequency
    const bool known = std::any_of(freqs.begin(), freqs.end(), [&](double w) {
      return std::abs(w - rr.frequency) <= 1e-9 * std::max(1.0, rr.frequency);
    });
    if (known || round + 1 == max_rounds) {
      total.status = SolverStatus::Stalled;
      total.message += known ? ": the exchange stopped adding frequencies before exp(-s) = r_R"
                             : ": round limit reached before exp(-s) = r_R";
      break;
    }
    freqs.push_back(rr.frequency);
  }
  run.result = total;
  accept_if_valid(run, validate);
  return run;
}

// multi_start, or the epigraph exchange for a gradient solver on the max-r_R objective.
MultiStartResult solve_all(const RealizationSearch& search, const Solver& solver,
                           const std::vector<StartingPoint>& starts, const SolverOptions& options) {
  const ResultValidator validate = realization_validator(search);
  if (search.options().objective != RealizationObjective::RealRadius ||
      !solver.capabilities().needs_gradient) {
    return multi_start(solver, search, starts, options, validate);
  }
  MultiStartResult out;
  double best = std::numeric_limits<double>::infinity();
  for (const StartingPoint& s : starts) {
    out.runs.push_back(epigraph_run(search, solver, s, options, validate));
    const MultiStartRun& r = out.runs.back();
    if (r.accepted && r.result.objective < best) {
      best = r.result.objective;
      out.best = static_cast<int>(out.runs.size()) - 1;
    }
  }
  return out;
}

// Shortest text that reads back as v ("0.5", "1e-05").
std::string num_text(double v) {
  for (int p = 1; p < 17; ++p) {
    std::ostringstream t;
    t << std::setprecision(p) << v;
    if (std::stod(t.str()) == v) return t.str();
  }
  std::ostringstream t;
  t << std::setprecision(17) << v;
  return t.str();
}

std::string sci(const json& v, int prec = 4) {
  if (!v.is_number()) return "undef";
  std::ostringstream os;
  os << std::setprecision(prec) << std::scientific << v.get<double>();
  return os.str();
}

}  // namespace

std::string why_no_accepted_run(const json& report) {
  const json& runs = report.at("runs");
  if (runs.empty()) return "no start to run";
  std::map<std::string, int> count;
  bool alike = true;
  for (const json& r : runs) {
    ++count[r.value("status", std::string("?"))];
    alike = alike && r.value("status", std::string()) == runs[0].value("status", std::string()) &&
            r.value("message", std::string()) == runs[0].value("message", std::string());
  }
  const std::string first = runs[0].value("message", std::string());
  if (alike) {
    return "every start " + runs[0].value("status", std::string("?")) +
           (first.empty() ? std::string() : ": " + first);
  }
  std::string out;
  for (const auto& [status, n] : count) {
    out += (out.empty() ? "" : ", ") + std::to_string(n) + " " + status;
  }
  for (const json& r : runs) {
    const std::string m = r.value("message", std::string());
    if (!m.empty()) {
      const std::string who =
          r.contains("start") ? r.value("start", std::string()) : r.value("solver", std::string());
      return out + " (" + who + ": " + m + ")";
    }
  }
  return out;
}

StateSpace best_realization(const RealizationSearch& search, const std::string& solver_name,
                            const std::string& label) {
  const std::unique_ptr<Solver> solver = make_solver(solver_name);
  const RealizeResult r = realize_search(
      label, search, *solver, realization_solver_options(solver_name, search, 1e-10), {});
  if (!r.best) {
    throw NumericalError("the " + to_string(search.options().objective) + " search on the " +
                         label + " loop accepted no run: " + why_no_accepted_run(r.report));
  }
  return *r.best;
}

json realization_record(const RealizationSearch& search, const Solver& solver,
                        const StartingPoint& start, const SolverOptions& options) {
  const MultiStartResult ms = solve_all(search, solver, {start}, options);
  const MultiStartRun& run = ms.runs.front();
  json r = run_json(search, run);
  r.erase("psi_start");
  r.erase("raw_status");
  r["solver"] = solver.name();
  const SolverResult& res = run.result;
  r["evaluation_time_s"] =
      res.objective_evaluations > 0
          ? json(res.wall_time_seconds / static_cast<double>(res.objective_evaluations))
          : json(nullptr);
  json history = json::array();
  for (double v : res.history) history.push_back(number_or_null(v));
  r["history"] = std::move(history);
  return r;
}

void require_stable_loop(const StateSpace& plant, const StateSpace& controller,
                         const std::string& field) {
  // The test the search applies (keel's verdict, stability_verdict), worded for the input that
  // set h.
  const ClosedLoop loop = form_closed_loop(plant, controller);
  const StabilityAssessment v = stability_verdict(loop);
  if (v.verdict != StabilityVerdict::Stable) {
    throw InvalidArgument(
        field + ": " +
        (loop.sample_time > 0.0
             ? "at sample time " + num_text(loop.sample_time) + " s the sampled loop"
             : std::string("the continuous loop")) +
        (v.verdict == StabilityVerdict::Unstable ? " is not stable: " : " is not proved stable: ") +
        v.reason + " (this study searches realizations of a stable loop)");
  }
}

RealizationSearch sampled_loop_search(const StateSpace& plant, const StateSpace& controller,
                                      const RealizationSearchOptions& options,
                                      const std::string& field) {
  require_stable_loop(plant, controller, field);
  return RealizationSearch(plant, controller, options);
}

RealizationSearch uh60_realization_search(models::Uh60Variant variant, double sample_time,
                                          const RealizationSearchOptions& options) {
  if (!(sample_time >= 0.0) || !std::isfinite(sample_time)) {
    throw InvalidArgument("--h: sample time " + std::to_string(sample_time) +
                          " s, expected 0 (continuous) or a positive number of seconds");
  }
  StateSpace plant = models::uh60_plant(variant);
  StateSpace ctrl = controllable_companion(models::uh60_pitch_controller());
  if (sample_time > 0.0) {
    plant = discretize(plant, sample_time);
    ctrl = discretize(ctrl, sample_time, Discretization::Tustin);
  }
  return sampled_loop_search(plant, ctrl, options, "--h");
}

std::string solver_unfit_reason(const std::string& solver, const RealizationSearch& search) {
  const SolverRequirements& req = solver_info(solver).requirements;
  // A gradient solver on max-r_R runs the epigraph exchange (solve_all), not the search itself:
  // a problem with inequality constraints.
  if (search.options().objective == RealizationObjective::RealRadius && req.needs_gradient) {
    return req.supports_inequality_constraints
               ? ""
               : "needs gradients, and the rs objective has them only as the epigraph exchange, "
                 "whose inequality constraints this solver does not support";
  }
  if (req.needs_gradient && !search.capabilities().gradient) {
    return "needs gradients, which the " + to_string(search.options().objective) +
           " objective does not have";
  }
  return unsupported_reason(req, search);
}

void require_fitting_solver(const std::string& solver, const RealizationSearch& search,
                            const std::string& option) {
  const std::string why = solver_unfit_reason(solver, search);
  if (why.empty()) return;
  std::string fitting;
  for (const std::string& name : solver_names()) {
    if (solver_unfit_reason(name, search).empty()) fitting += (fitting.empty() ? "" : ", ") + name;
  }
  throw InvalidArgument(option + ": " + solver + " cannot run the " +
                        to_string(search.options().objective) + " search: " + why + "; " +
                        (fitting.empty() ? std::string("no solver of this build can")
                                         : "solvers that can: " + fitting));
}

void require_fitting_case_solvers(const CaseFile& c, bool objective_given, bool solver_given) {
  if (!c.controller || c.sparse_plant) return;
  for (std::size_t i = 0; i < c.tasks.size(); ++i) {
    const auto* task = std::get_if<RealizeTask>(&c.tasks[i]);
    if (task == nullptr) continue;
    const std::string run = c.source + ": run[" + std::to_string(i) + "].";
    for (const RealizationObjective objective : task->objectives) {
      if (needs_discrete_loop(objective) && !(c.sample_time > 0.0)) {
        throw InvalidArgument((objective_given ? "--objective: " : run + "objectives: ") +
                              "objective " + to_string(objective) + " needs a discrete loop, and " +
                              c.source + " is continuous (give it a sample_time)");
      }
      RealizationSearchOptions o = task->options;
      o.objective = objective;
      const RealizationSearch search(c.plant, *c.controller, o);
      std::string names;
      bool any = false;
      for (const std::string& solver : task->solvers) {
        any = any || solver_unfit_reason(solver, search).rfind("needs gradients", 0) != 0;
        names += (names.empty() ? "" : ", ") + solver;
      }
      if (any || task->solvers.empty()) continue;
      std::string fitting;
      for (const std::string& name : solver_names()) {
        if (solver_unfit_reason(name, search).empty()) {
          fitting += (fitting.empty() ? "" : ", ") + name;
        }
      }
      throw InvalidArgument((solver_given      ? std::string("--solver: ")
                             : objective_given ? "--objective: "
                                               : run + "solvers: ") +
                            "none of " + names + " (run[" + std::to_string(i) +
                            "].solvers) can run the " + to_string(objective) +
                            " search: " + solver_unfit_reason(task->solvers.front(), search) +
                            "; give --solver with one that can: " + fitting);
    }
  }
}

SolverOptions realization_solver_options(const std::string& solver, const RealizationSearch& search,
                                         double tolerance) {
  SolverOptions so;
  so.tolerance = tolerance;
  so.backend_options = recommended_options(solver, search);
  // The delta form's search is derivative-free on n_c^2 variables: NLopt's sbplx on the UH-60
  // controller (9 variables) stops at the default 1000 evaluations before it converges.
  if (search.uses_delta_form()) {
    so.max_iterations = std::max(so.max_iterations, 20000);
  }
  return so;
}

json realize(const std::string& case_name, const RealizationSearch& search, const Solver& solver,
             const SolverOptions& options) {
  return realize(case_name, search, solver, options, uh60_controller_forms());
}

json realize(const std::string& case_name, const RealizationSearch& search, const Solver& solver,
             const SolverOptions& options, const std::vector<ControllerForm>& forms) {
  return realize_search(case_name, search, solver, options, forms).report;
}

RealizeResult realize_search(const std::string& case_name, const RealizationSearch& search,
                             const Solver& solver, const SolverOptions& options,
                             const std::vector<ControllerForm>& forms) {
  RealizeResult result;
  json& out = result.report;
  out["case"] = case_name;
  out["objective"] = to_string(search.options().objective);
  out["solver"] = solver.name();
  out["sample_time"] = search.sample_time();
  const Eigen::MatrixXd I =
      Eigen::MatrixXd::Identity(search.controller_order(), search.controller_order());
  RealStabilityRadius given_rr;
  given_rr.radius = std::numeric_limits<double>::quiet_NaN();
  given_rr.not_certified_reason = not_established_note(search);
  if (reports_radius(search)) given_rr = search.real_radius_detail(I);
  out["given"] = {{"psi_total", number_or_null(search.psi(I))},
                  {"real_radius", number_or_null(given_rr.radius)},
                  {"real_radius_certified", given_rr.certified},
                  {"real_radius_note", given_rr.not_certified_reason}};
  out["standard_forms"] = standard_forms(search, forms);
  out["bounds"] = realization_bounds_json(search.psi_bound(), search.radius_bound());
  const MultiStartResult ms = solve_all(search, solver, search.starting_points(), options);
  out["runs"] = json::array();
  for (const MultiStartRun& r : ms.runs) out["runs"].push_back(run_json(search, r));
  out["skipped_starts"] = search.skipped_starts();
  const MultiStartRun* best = ms.best_run();
  if (best == nullptr) {
    out["best"] = nullptr;
    return result;
  }
  const Eigen::MatrixXd T = search.transform(best->result.x);
  const StateSpace k = search.realization(T);
  const RealizationValidation v = validate_realization(search, best->result.x);
  result.best_start = best->start;
  result.best_T = T;
  result.best = k;
  result.best_psi = v.psi;
  result.best_real_radius =
      reports_radius(search) ? v.real_radius : std::numeric_limits<double>::quiet_NaN();
  double best_psi = std::numeric_limits<double>::infinity(), best_rr = 0.0;
  for (const json& f : out["standard_forms"]) {
    if (f["psi_total"].is_number()) best_psi = std::min(best_psi, f["psi_total"].get<double>());
    if (f["real_radius"].is_number()) best_rr = std::max(best_rr, f["real_radius"].get<double>());
  }
  const bool radius = reports_radius(search);
  out["best"] = {{"start", best->start},
                 {"psi_total", number_or_null(v.psi)},
                 {"real_radius", radius ? number_or_null(v.real_radius) : json(nullptr)},
                 {"real_radius_certified", radius && v.real_radius_certified},
                 {"real_radius_note", radius ? v.real_radius_note : not_established_note(search)},
                 {"T", matrix_json(T)},
                 {"A", matrix_json(k.A())},
                 {"B", matrix_json(k.B())},
                 {"C", matrix_json(k.C())},
                 {"D", matrix_json(k.D())},
                 {"validation",
                  {{"condition", v.condition},
                   {"eigenvalue_error", v.eigenvalue_error},
                   {"frequency_response_error", v.frequency_response_error}}},
                 {"psi_gain_over_best_standard", number_or_null(best_psi / v.psi)},
                 {"real_radius_gain_over_best_standard",
                  radius ? number_or_null(v.real_radius / best_rr) : json(nullptr)}};
  add_fwl_measures(out["best"], search, v.l2, v.noise, v.delta_psi);
  out["best"].update(
      certified_gaps_json(out["bounds"], out["best"]["psi_total"], out["best"]["real_radius"]));
  return result;
}

// " (r_R not certified: REASON)" after an r_R value whose peak the level sets did not certify.
static std::string not_certified(const json& m) {
  if (m.value("real_radius_certified", true)) return "";
  return " (r_R not certified: " + m.value("real_radius_note", std::string()) + ")";
}

// "  M_L2 X  noise Y" for a realization with the FWL measures of an l2 / noise / weighted search.
static std::string fwl_text(const json& m) {
  std::string s;
  if (m.contains("l2_sensitivity")) s += "  M_L2 " + sci(m["l2_sensitivity"]);
  if (m.contains("noise_gain")) s += "  noise gain " + sci(m["noise_gain"]);
  if (m.contains("delta_psi_total")) s += "  delta-form Psi " + sci(m["delta_psi_total"]);
  if (m.contains("fwl_note")) s += " (" + m["fwl_note"].get<std::string>() + ")";
  return s;
}

std::string realize_text(const json& r) {
  std::ostringstream os;
  os << "case " << r["case"].get<std::string>() << ", objective "
     << r["objective"].get<std::string>() << ", solver " << r["solver"].get<std::string>()
     << "\n\ngiven realization (TF form): Psi_total " << sci(r["given"]["psi_total"]) << ", r_R "
     << sci(r["given"]["real_radius"]) << not_certified(r["given"]) << "\n\nstandard forms:\n";
  for (const json& f : r["standard_forms"]) {
    os << "  " << std::left << std::setw(56) << f["name"].get<std::string>() << std::right
       << " Psi " << sci(f["psi_total"]) << "  r_R " << sci(f["real_radius"]) << not_certified(f)
       << fwl_text(f) << "\n";
  }
  os << "\nstart         Psi(start)    status          Psi_total     r_R        iters  evals   "
        "time_ms\n";
  for (const json& run : r["runs"]) {
    os << std::left << std::setw(14) << run["start"].get<std::string>() << std::right
       << std::setw(10) << sci(run["psi_start"], 3) << "    " << std::left << std::setw(14)
       << run["status"].get<std::string>() << std::right << std::setw(12) << sci(run["psi_total"])
       << std::setw(12) << sci(run["real_radius"]) << std::setw(7) << run["iterations"].get<int>()
       << std::setw(7) << run["objective_evaluations"].get<long>() << std::setw(10) << std::fixed
       << std::setprecision(3) << 1e3 * run["wall_time_s"].get<double>() << std::defaultfloat
       << "\n";
    if (run["status"] != "converged" && !run["message"].get<std::string>().empty()) {
      os << "              " << run["message"].get<std::string>() << "\n";
    }
  }
  if (r["best"].is_null()) {
    os << "\nno start converged to a validated realization: " << why_no_accepted_run(r) << "\n";
    return os.str();
  }
  const json& b = r["best"];
  os << "\nbest: start " << b["start"].get<std::string>() << ", Psi_total " << sci(b["psi_total"])
     << ", r_R " << sci(b["real_radius"]) << not_certified(b) << fwl_text(b)
     << "\n  best standard Psi / this Psi = " << std::setprecision(4)
     << get_or_nan(b["psi_gain_over_best_standard"])
     << ", this r_R / best standard r_R = " << get_or_nan(b["real_radius_gain_over_best_standard"])
     << "\n"
     << bounds_text(r["bounds"])
     << "\ncertified gap: Psi_total / bound - 1 = " << get_or_nan(b["psi_certified_gap"])
     << ", r_R / bound = " << get_or_nan(b["real_radius_certified_ratio"])
     << "\nvalidated: cond(T) " << sci(b["validation"]["condition"], 2) << ", eigenvalues moved "
     << sci(b["validation"]["eigenvalue_error"], 1) << ", frequency response changed "
     << sci(b["validation"]["frequency_response_error"], 1) << "\n";
  for (const char* name : {"A", "B", "C", "D"}) {
    os << name << "_c =\n";
    for (const json& row : b[name]) {
      os << " ";
      for (const json& v : row) os << std::setw(14) << std::setprecision(6) << v.get<double>();
      os << "\n";
    }
  }
  return os.str();
}

}  // namespace keel::studies
