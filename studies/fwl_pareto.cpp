#include "studies/fwl_pareto.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numeric>
#include <sstream>

#include "base/error.hpp"
#include "problems/case_file.hpp"
#include "solvers/multistart.hpp"
#include "solvers/registry.hpp"
#include "studies/form_responses.hpp"
#include "studies/gnuplot.hpp"
#include "studies/json_util.hpp"
#include "studies/realize.hpp"
#include "studies/report.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/implicit_form.hpp"

namespace keel::studies {

namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json fp_num(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

std::string fp_sci(double v, int prec = 3) {
  if (std::isnan(v)) return "n/a";
  std::ostringstream os;
  os << std::setprecision(prec) << std::scientific << v;
  return os.str();
}

// The three measures of the loop closed by k (all of them, whatever the search used).
void fp_measures(const StateSpace& plant_d, const StateSpace& k, const RealizationSearchOptions& o,
                 FwlParetoPoint& p) {
  const ClosedLoop cl = form_closed_loop(plant_d, k);
  p.psi = psi_total(cl, o.fragility);
  p.l2 = l2_sensitivity(cl, o.l2);
  p.noise = roundoff_noise(cl, o.noise).gain;
}

// Checks of one structure of the realization k: Psi_total of the structure's coefficients and
// check_form_implementation (the bit-exact simulator with per-signal formats), the same code for
// the shift-operator state space and the delta-operator form, so that the two compare like for
// like.
FwlImplementationChecks fp_form_checks(const StateSpace& plant_d, const ImplicitForm& form,
                                       const FwlParetoOptions& o) {
  FwlImplementationChecks c;
  try {
    c.psi = form_psi_total(form_closed_loop(plant_d, form), form, o.search.fragility);
    static_cast<FormImplementationCheck&>(c) =
        check_form_implementation(plant_d, form, o.word_length, o.responses);
  } catch (const std::exception& e) {
    c.error = e.what();
  }
  return c;
}

// a dominates b: no worse in every measure, better in one.
bool fp_dominates(const FwlParetoPoint& a, const FwlParetoPoint& b) {
  const double av[3] = {a.psi, a.l2, a.noise}, bv[3] = {b.psi, b.l2, b.noise};
  bool better = false;
  for (int i = 0; i < 3; ++i) {
    if (av[i] > bv[i]) return false;
    if (av[i] < bv[i]) better = true;
  }
  return better;
}

// Average ranks (1-based, ties share the mean rank).
std::vector<double> fp_ranks(const std::vector<double>& v) {
  std::vector<std::size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < idx.size();) {
    std::size_t j = i;
    while (j + 1 < idx.size() && v[idx[j + 1]] == v[idx[i]]) ++j;
    for (std::size_t k = i; k <= j; ++k) r[idx[k]] = 0.5 * static_cast<double>(i + j) + 1.0;
    i = j + 1;
  }
  return r;
}

// Spearman's rho: the Pearson correlation of the average ranks. NaN for fewer than 3 pairs or a
// constant variable.
double fp_spearman(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() < 3) return kNaN;
  const std::vector<double> rx = fp_ranks(x), ry = fp_ranks(y);
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(rx.begin(), rx.end(), 0.0) / n,
               my = std::accumulate(ry.begin(), ry.end(), 0.0) / n;
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < rx.size(); ++i) {
    sxy += (rx[i] - mx) * (ry[i] - my);
    sxx += (rx[i] - mx) * (rx[i] - mx);
    syy += (ry[i] - my) * (ry[i] - my);
  }
  return sxx > 0.0 && syy > 0.0 ? sxy / std::sqrt(sxx * syy) : kNaN;
}

void fp_check_options(const FwlParetoOptions& o) {
  if (o.grid_steps < 1 || o.grid_steps > 20) {
    throw InvalidArgument("FwlParetoOptions.grid_steps: " + std::to_string(o.grid_steps) +
                          ", expected 1..20");
  }
  if (o.word_length < 2 || o.word_length > 32) {
    throw InvalidArgument("FwlParetoOptions.word_length: " + std::to_string(o.word_length) +
                          ", expected 2..32");
  }
  if (!(o.tolerance > 0.0) || !std::isfinite(o.tolerance)) {
    throw InvalidArgument("FwlParetoOptions.tolerance: expected a positive number");
  }
  if (!(o.delta >= 0.0) || !std::isfinite(o.delta)) {
    throw InvalidArgument("FwlParetoOptions.delta: expected 0 (automatic) or a positive step");
  }
}

}  // namespace

FwlParetoResult fwl_pareto(const std::string& case_name, const StateSpace& plant_d,
                           const StateSpace& controller,
                           const std::vector<NamedRealization>& references,
                           const FwlParetoOptions& options) {
  fp_check_options(options);
  if (!controller.is_discrete() || !plant_d.is_discrete()) {
    throw InvalidArgument("fwl_pareto: the plant and the controller must be discrete");
  }
  const double h = controller.sample_time();
  if (std::abs(plant_d.sample_time() - h) > 1e-12 * h) {
    throw InvalidArgument("fwl_pareto: the plant's sample time differs from the controller's");
  }
  const std::unique_ptr<Solver> solver = make_solver(options.solver);
  auto say = [&](const std::string& s) {
    if (options.progress) options.progress(s);
  };

  FwlParetoResult out;
  out.case_name = case_name;
  out.sample_time = h;
  out.delta = options.delta > 0.0 ? options.delta : std::exp2(std::round(std::log2(h)));
  out.word_length = options.word_length;
  out.solver = solver->name();

  // The sweep: one weighted search per grid point, every start, the best validated run kept.
  const int g = options.grid_steps;
  const int total = (g + 1) * (g + 2) / 2;
  for (int i = 0; i <= g; ++i) {
    for (int j = 0; i + j <= g; ++j) {
      FwlParetoPoint p;
      p.w_psi = static_cast<double>(i) / g;
      p.w_l2 = static_cast<double>(j) / g;
      p.w_noise = static_cast<double>(g - i - j) / g;
      std::ostringstream label;
      label << std::setprecision(3) << "w=(" << p.w_psi << "," << p.w_l2 << "," << p.w_noise << ")";
      p.label = label.str();
      say("pareto: search " + std::to_string(out.points.size() + 1) + "/" + std::to_string(total) +
          " " + p.label);
      RealizationSearchOptions so = options.search;
      so.objective = RealizationObjective::Weighted;
      so.weights = {p.w_psi, p.w_l2, p.w_noise};
      const RealizationSearch search(plant_d, controller, so);
      const SolverOptions sopt = realization_solver_options(out.solver, search, options.tolerance);
      const MultiStartResult ms = multi_start(*solver, search, search.starting_points(), sopt,
                                              realization_validator(search));
      if (const MultiStartRun* best = ms.best_run()) {
        p.accepted = true;
        p.start = best->start;
        p.controller = search.realization(search.transform(best->result.x));
        fp_measures(plant_d, *p.controller, options.search, p);
      } else {
        p.message = "no start converged to a validated realization";
        for (const MultiStartRun& r : ms.runs) {
          if (!r.result.message.empty()) {
            p.message += " (" + r.start + ": " + r.result.message + ")";
            break;
          }
        }
      }
      out.points.push_back(std::move(p));
    }
  }
  // The delta structure's own similarity search: min Psi_total of the delta form over T.
  std::vector<NamedRealization> refs = references;
  if (!options.delta_solver.empty()) {
    say("pareto: delta-form search (" + options.delta_solver + ")");
    RealizationSearchOptions so = options.search;
    so.objective = RealizationObjective::DeltaPsi;
    so.delta_step = out.delta;
    const RealizationSearch search(plant_d, controller, so);
    const std::unique_ptr<Solver> dsolver = make_solver(options.delta_solver);
    const MultiStartResult ms =
        multi_start(*dsolver, search, search.starting_points(),
                    realization_solver_options(dsolver->name(), search, options.tolerance),
                    realization_validator(search));
    if (const MultiStartRun* best = ms.best_run()) {
      refs.push_back({"min delta-form Psi (" + dsolver->name() + ")",
                      search.realization(search.transform(best->result.x))});
    } else {
      FwlParetoPoint p;
      p.label = "min delta-form Psi (" + dsolver->name() + ")";
      p.swept = false;
      p.message = "no start converged to a validated realization";
      out.points.push_back(std::move(p));
    }
  }
  for (const NamedRealization& r : refs) {
    FwlParetoPoint p;
    p.label = r.name;
    p.swept = false;
    p.controller = r.controller;
    try {
      fp_measures(plant_d, r.controller, options.search, p);
      p.accepted = true;
    } catch (const std::exception& e) {
      p.message = e.what();
    }
    out.points.push_back(std::move(p));
  }

  // The front, then the checks of every accepted point.
  for (FwlParetoPoint& p : out.points) {
    if (!p.accepted) continue;
    p.on_front = std::none_of(out.points.begin(), out.points.end(), [&](const FwlParetoPoint& q) {
      return q.accepted && &q != &p && fp_dominates(q, p);
    });
  }
  int checked = 0, to_check = 0;
  for (const FwlParetoPoint& p : out.points) to_check += p.accepted ? 1 : 0;
  for (FwlParetoPoint& p : out.points) {
    if (!p.accepted) continue;
    say("pareto: checks " + std::to_string(++checked) + "/" + std::to_string(to_check) + " " +
        p.label);
    p.shift = fp_form_checks(plant_d, state_space_form(*p.controller), options);
    try {
      p.delta = fp_form_checks(plant_d, delta_form(*p.controller, out.delta), options);
    } catch (const std::exception& e) {
      p.delta.error = e.what();
    }
  }

  // Rank correlations over the accepted points with complete shift-form checks.
  const std::vector<std::pair<std::string, double FwlParetoPoint::*>> measures{
      {"psi_total", &FwlParetoPoint::psi},
      {"l2_sensitivity", &FwlParetoPoint::l2},
      {"noise_gain", &FwlParetoPoint::noise}};
  const std::vector<std::string> outcomes{"min_stable_word_length", "mae_chirp", "mae_random",
                                          "mae_step"};
  auto outcome_value = [](const FwlImplementationChecks& c, const std::string& name) {
    if (name == "min_stable_word_length") {
      return c.min_stable_word_length > 0 ? static_cast<double>(c.min_stable_word_length) : kNaN;
    }
    if (name == "mae_chirp") return c.mae_chirp;
    if (name == "mae_random") return c.mae_random;
    return c.mae_step;
  };
  for (const char* over : {"front", "all"}) {
    for (const std::string& outcome : outcomes) {
      for (const auto& [name, member] : measures) {
        std::vector<double> x, y;
        for (const FwlParetoPoint& p : out.points) {
          if (!p.accepted || !p.shift.error.empty()) continue;
          if (std::string(over) == "front" && !p.on_front) continue;
          const double m = p.*member, v = outcome_value(p.shift, outcome);
          if (std::isfinite(m) && std::isfinite(v)) {
            x.push_back(m);
            y.push_back(v);
          }
        }
        out.correlations.push_back(
            {name, outcome, fp_spearman(x, y), static_cast<int>(x.size()), over});
      }
    }
  }
  // The best predictors: from the front's correlations where defined, else from all points'.
  std::map<std::string, double> mean_rho;
  std::map<std::string, int> rho_count;
  for (const std::string& outcome : outcomes) {
    for (const char* over : {"front", "all"}) {
      double best_rho = -2.0;
      for (const FwlRankCorrelation& c : out.correlations) {
        if (c.outcome != outcome || c.over != over || !std::isfinite(c.rho)) continue;
        if (c.rho > best_rho) {
          best_rho = c.rho;
          out.best_predictor[outcome] = c.measure;
        }
        mean_rho[c.measure] += c.rho;
        ++rho_count[c.measure];
      }
      if (best_rho > -2.0) break;
    }
  }
  double best_mean = -2.0;
  for (const auto& [name, member] : measures) {
    (void)member;
    if (rho_count[name] == 0) continue;
    const double m = mean_rho[name] / rho_count[name];
    if (m > best_mean) {
      best_mean = m;
      out.best_overall = name;
    }
  }
  return out;
}

FwlParetoResult uh60_fwl_pareto(models::Uh60Variant variant, double h, FwlParetoOptions options) {
  require_sample_time(h);
  if (!(h > 0.0)) throw InvalidArgument("--h: the Pareto study needs a sample time > 0");
  const StateSpace plant = discretize(models::uh60_plant(variant), h);
  const StateSpace ctrl = discretize(controllable_companion(models::uh60_pitch_controller()), h,
                                     Discretization::Tustin);
  std::vector<NamedRealization> refs;
  require_stable_loop(plant, ctrl, "--h");
  for (NamedRealization& f : uh60_discrete_standard_forms(h)) refs.push_back(std::move(f));
  options.responses.step_duration = step_run_length(plant, ctrl, options.responses.step_duration);
  options.responses.chirp_f1 = std::min(options.responses.chirp_f1, 0.8 * 0.5 / h);
  return fwl_pareto(variant == models::Uh60Variant::RadianConsistent ? "uh60" : "uh60-deg", plant,
                    ctrl, refs, options);
}

FwlParetoResult case_fwl_pareto(const CaseFile& c, double h, FwlParetoOptions options) {
  if (!c.controller) throw InvalidArgument(c.source + ": the case defines no controller");
  if (!(h > 0.0)) {
    throw InvalidArgument("--h: the Pareto study needs a sample time > 0 (the case is continuous)");
  }
  const auto [plant, ctrl] = case_models_at(c, h);
  std::vector<NamedRealization> refs;
  require_stable_loop(plant, ctrl, study_sample_time_field(c, "--h"));
  for (NamedRealization& f : case_named_realizations(ctrl)) refs.push_back(std::move(f));
  options.responses.step_duration = step_run_length(plant, ctrl, options.responses.step_duration);
  options.responses.chirp_f1 = std::min(options.responses.chirp_f1, 0.8 * 0.5 / h);
  return fwl_pareto(c.name, plant, ctrl, refs, options);
}

namespace {

json fp_checks_json(const FwlImplementationChecks& c) {
  if (!c.error.empty()) return {{"error", c.error}};
  return {{"psi_total", fp_num(c.psi)},        {"min_stable_word_length", c.min_stable_word_length},
          {"mae_chirp", fp_num(c.mae_chirp)},  {"mae_random", fp_num(c.mae_random)},
          {"mae_step", fp_num(c.mae_step)},    {"certified_stable", c.certified_stable},
          {"certificate", c.certificate_note}, {"saturations", c.saturations}};
}

std::string fp_wl(int w) {
  return w > 0 ? std::to_string(w) : "> 32";
}

}  // namespace

json fwl_pareto_json(const FwlParetoResult& r) {
  json points = json::array();
  for (const FwlParetoPoint& p : r.points) {
    json j = {{"label", p.label},
              {"swept", p.swept},
              {"weights", {p.w_psi, p.w_l2, p.w_noise}},
              {"accepted", p.accepted},
              {"message", p.message},
              {"start", p.start},
              {"psi_total", fp_num(p.psi)},
              {"l2_sensitivity", fp_num(p.l2)},
              {"noise_gain", fp_num(p.noise)},
              {"on_front", p.on_front}};
    if (p.accepted) {
      j["shift"] = fp_checks_json(p.shift);
      j["delta"] = fp_checks_json(p.delta);
      j["A"] = matrix_json(p.controller->A());
      j["B"] = matrix_json(p.controller->B());
      j["C"] = matrix_json(p.controller->C());
      j["D"] = matrix_json(p.controller->D());
    }
    points.push_back(std::move(j));
  }
  json corr = json::array();
  for (const FwlRankCorrelation& c : r.correlations) {
    corr.push_back({{"measure", c.measure},
                    {"outcome", c.outcome},
                    {"rho", fp_num(c.rho)},
                    {"points", c.points},
                    {"over", c.over}});
  }
  return {{"case", r.case_name},
          {"sample_time", r.sample_time},
          {"delta", r.delta},
          {"word_length", r.word_length},
          {"solver", r.solver},
          {"points", points},
          {"rank_correlations", corr},
          {"best_predictor", r.best_predictor},
          {"best_overall", r.best_overall}};
}

std::string fwl_pareto_markdown(const FwlParetoResult& r) {
  std::ostringstream os;
  const std::string W = std::to_string(r.word_length);
  os << "# Pareto front of the realization: " << r.case_name << "\n\n"
     << "Sample time h = " << r.sample_time << " s; scalarization w_psi log Psi_total + w_l2 log "
     << "M_L2 + w_noise log G swept over the weights, solver " << r.solver
     << "; every point checked in fixed point (W = " << W
     << " for the errors) as the shift-operator state space and as the delta-operator form "
     << "(Delta = " << r.delta << " s).\n\n"
     << "| realization | front | Psi_total | M_L2 | G | Psi_total of the delta form | shift: min W "
        "| delta: min W | shift "
        "MAE chirp | delta MAE chirp | shift MAE random | delta MAE random | shift MAE step | "
        "delta MAE step | W = "
     << W << " certified (shift / delta) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const FwlParetoPoint& p : r.points) {
    os << "| " << p.label << (p.swept ? "" : " (reference)") << " | ";
    if (!p.accepted) {
      os << (p.swept ? "not found: " : "measures undefined: ") << p.message << " |||||||||||||\n";
      continue;
    }
    auto wl = [](const FwlImplementationChecks& c) {
      return c.error.empty() ? fp_wl(c.min_stable_word_length) : "error";
    };
    auto cert = [](const FwlImplementationChecks& c) {
      return c.error.empty() ? (c.certified_stable ? "yes" : "no") : "error";
    };
    os << (p.on_front ? "yes" : "") << " | " << fp_sci(p.psi) << " | " << fp_sci(p.l2) << " | "
       << fp_sci(p.noise) << " | " << fp_sci(p.delta.psi) << " | " << wl(p.shift) << " | "
       << wl(p.delta) << " | " << fp_sci(p.shift.mae_chirp) << " | " << fp_sci(p.delta.mae_chirp)
       << " | " << fp_sci(p.shift.mae_random) << " | " << fp_sci(p.delta.mae_random) << " | "
       << fp_sci(p.shift.mae_step) << " | " << fp_sci(p.delta.mae_step) << " | " << cert(p.shift)
       << " / " << cert(p.delta) << " |\n";
  }
  for (const FwlParetoPoint& p : r.points) {
    for (const auto* c : {&p.shift, &p.delta}) {
      if (p.accepted && !c->error.empty()) {
        os << "\n"
           << p.label << ": " << (c == &p.shift ? "shift" : "delta")
           << " checks not run: " << c->error << "\n";
      }
    }
  }
  os << "\n## Which measure predicts the measured errors\n\n"
     << "Spearman rank correlation of each measure with each outcome of the shift-form checks "
        "(1 = the measure orders the realizations exactly as the outcome does; in brackets the "
        "number of realizations).\n";
  for (const char* over : {"front", "all"}) {
    os << "\n"
       << (std::string(over) == "front" ? "Over the front" : "Over every accepted point")
       << ":\n\n| outcome | psi_total | l2_sensitivity | noise_gain |"
       << (std::string(over) == "front" ? " best |" : "") << "\n|---|---|---|---|"
       << (std::string(over) == "front" ? "---|" : "") << "\n";
    std::map<std::string, std::map<std::string, FwlRankCorrelation>> table;
    for (const FwlRankCorrelation& c : r.correlations) {
      if (c.over == over) table[c.outcome][c.measure] = c;
    }
    for (const char* outcome : {"min_stable_word_length", "mae_chirp", "mae_random", "mae_step"}) {
      os << "| " << outcome;
      for (const char* m : {"psi_total", "l2_sensitivity", "noise_gain"}) {
        const auto it = table[outcome].find(m);
        if (it == table[outcome].end() || std::isnan(it->second.rho)) {
          os << " | undefined (" << (it == table[outcome].end() ? 0 : it->second.points) << ")";
        } else {
          os << " | " << std::fixed << std::setprecision(2) << it->second.rho << std::defaultfloat
             << " (" << it->second.points << ")";
        }
      }
      if (std::string(over) == "front") {
        const auto b = r.best_predictor.find(outcome);
        os << " | " << (b == r.best_predictor.end() ? "none" : b->second);
      }
      os << " |\n";
    }
  }
  os << "\nBest predictor over all outcomes (largest mean rho): "
     << (r.best_overall.empty() ? "none (no correlation defined)" : r.best_overall) << ".\n";
  // Delta against shift, over the accepted points with both checks.
  int both = 0, fewer = 0, same = 0, more = 0;
  std::vector<double> ratio;
  for (const FwlParetoPoint& p : r.points) {
    if (!p.accepted || !p.shift.error.empty() || !p.delta.error.empty()) continue;
    ++both;
    const int s = p.shift.min_stable_word_length, d = p.delta.min_stable_word_length;
    const int s_eff = s > 0 ? s : 33, d_eff = d > 0 ? d : 33;
    if (d_eff < s_eff) ++fewer;
    if (d_eff == s_eff) ++same;
    if (d_eff > s_eff) ++more;
    if (std::isfinite(p.shift.mae_step) && std::isfinite(p.delta.mae_step) &&
        p.shift.mae_step > 0.0) {
      ratio.push_back(p.delta.mae_step / p.shift.mae_step);
    }
  }
  os << "\n## Delta against shift\n\nOver " << both
     << " realizations: the delta form needs fewer bits to stay stable for " << fewer
     << ", as many for " << same << ", more for " << more << ".";
  if (!ratio.empty()) {
    std::sort(ratio.begin(), ratio.end());
    os << " Median of (delta MAE step) / (shift MAE step) at W = " << W << ": "
       << fp_sci(ratio[ratio.size() / 2]) << ".";
  }
  os << "\n";
  return os.str();
}

std::map<std::string, std::string> fwl_pareto_files(const FwlParetoResult& r) {
  std::map<std::string, std::string> files;
  files["pareto.md"] = fwl_pareto_markdown(r) + "\n![front](front.png)\n";
  files["pareto.json"] = fwl_pareto_json(r).dump(2) + "\n";
  std::ostringstream csv;
  csv << std::setprecision(10)
      << "index,label,swept,on_front,w_psi,w_l2,w_noise,psi_total,l2_sensitivity,noise_gain,"
         "shift_min_w,delta_min_w,shift_mae_chirp,delta_mae_chirp,shift_mae_random,"
         "delta_mae_random,shift_mae_step,delta_mae_step\n";
  int index = 0;
  for (const FwlParetoPoint& p : r.points) {
    ++index;
    if (!p.accepted) continue;
    auto v = [](double x) { return std::isfinite(x) ? std::to_string(x) : std::string("nan"); };
    std::string label = p.label;  // gnuplot reads the CSV too: no commas inside a field
    std::replace(label.begin(), label.end(), ',', ' ');
    csv << index << "," << label << "," << p.swept << "," << p.on_front << "," << p.w_psi << ","
        << p.w_l2 << "," << p.w_noise << "," << p.psi << "," << p.l2 << "," << p.noise << ","
        << p.shift.min_stable_word_length << "," << p.delta.min_stable_word_length << ","
        << v(p.shift.mae_chirp) << "," << v(p.delta.mae_chirp) << "," << v(p.shift.mae_random)
        << "," << v(p.delta.mae_random) << "," << v(p.shift.mae_step) << "," << v(p.delta.mae_step)
        << "\n";
  }
  files["pareto.csv"] = csv.str();
  const std::string script =
      "set terminal pngcairo size 1200,900\nset output 'front.png'\nset datafile separator ','\n"
      "set key autotitle columnhead\nset multiplot layout 2,2 title 'Pareto front: " +
      r.case_name + ", h = " + fp_sci(r.sample_time, 2) +
      " s'\nset logscale xy\nset xlabel 'Psi_{total}'\n"
      "set ylabel 'M_{L2}'\nplot 'pareto.csv' using 8:($4==1?$9:1/0) with points pt 7 title "
      "'front', '' using 8:($4==0?$9:1/0) with points pt 6 title 'dominated'\n"
      "set xlabel 'M_{L2}'\nset ylabel 'noise gain G'\nplot 'pareto.csv' using "
      "9:($4==1?$10:1/0) with points pt 7 title 'front', '' using 9:($4==0?$10:1/0) with points "
      "pt 6 title 'dominated'\nunset logscale\nset xlabel 'realization (row of pareto.csv)'\n"
      "set ylabel 'min stable W (bits)'\nplot 'pareto.csv' using 1:($11>0?$11:1/0) with "
      "points pt 7 title 'shift', '' using 1:($12>0?$12:1/0) with points pt 5 title 'delta'\n"
      "set logscale xy\nset xlabel 'noise gain G'\nset ylabel 'MAE step at W = " +
      std::to_string(r.word_length) +
      "'\nplot 'pareto.csv' using 10:17 with points pt 7 title 'shift', '' using 10:18 with "
      "points pt 5 title 'delta'\nunset multiplot\n";
  files["front.gp"] = script;
  render_gnuplot(files, "front.gp", {"front.png"});
  return files;
}

}  // namespace keel::studies
