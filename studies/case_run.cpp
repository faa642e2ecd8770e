#include "studies/case_run.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <memory>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "base/error.hpp"
#include "base/interrupt.hpp"
#include "problems/realization_search.hpp"
#include "solvers/registry.hpp"
#include "studies/bounds.hpp"
#include "studies/json_util.hpp"
#include "studies/realize.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/realization_bounds.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/stability_verdict.hpp"

namespace keel::studies {

namespace {

// The measured costs of keel analyze on large sparse chains (docs/large-plants.md, "Cost").
constexpr const char* kSparseMeasured =
    "keel analyze measured on 2 cores: 35 CPU-s and 0.16 GB at 10^5 states, 492 CPU-s and "
    "1.26 GB at 10^6";

}  // namespace

using json = nlohmann::json;

namespace {

std::string num(const json& v) {
  if (v.is_null()) return "-";
  std::ostringstream os;
  os << std::setprecision(4) << v.get<double>();
  return os.str();
}

// "stable", "UNSTABLE (reason)" or "stability NOT ESTABLISHED (reason)".
std::string stability_text(const json& st) {
  if (!st.is_object()) return "(no verdict)";
  const std::string v = st["verdict"].get<std::string>();
  if (v == "stable") return "stable";
  return (v == "unstable" ? "UNSTABLE (" : "stability NOT ESTABLISHED (") +
         st["reason"].get<std::string>() + ")";
}

// A radius cell: the value, "not established" where the loop's stability is not, and a note
// reference [k] when the value is not certified (its reason appended to `notes` once).
std::string radius_cell(const json& row, const std::string& key, std::vector<std::string>& notes) {
  const std::string note = row[key + "_note"].get<std::string>();
  if (row[key].is_null() && !note.empty()) return "not established";
  std::string cell = num(row[key]);
  if (!row[key + "_certified"].get<bool>() && !note.empty()) {
    const std::string text =
        (key == "real_radius" ? "r_R" : "r_C") + std::string(" not certified: ") + note;
    auto it = std::find(notes.begin(), notes.end(), text);
    if (it == notes.end()) it = notes.insert(notes.end(), text);
    cell += " [" + std::to_string(it - notes.begin() + 1) + "]";
  }
  return cell;
}

const StateSpace& require_controller(const CaseFile& c) {
  if (!c.controller) throw InvalidArgument(c.source + ": the case defines no controller");
  return *c.controller;
}

}  // namespace

std::vector<ControllerForm> case_controller_forms(const StateSpace& k,
                                                  std::vector<std::string>* skipped) {
  std::vector<ControllerForm> out{{"given", k, 0.0}};
  if (k.order() == 0) return out;
  auto add = [&](const std::string& name, const std::function<TransformedRealization()>& make) {
    try {
      const TransformedRealization t = make();
      out.push_back({name, t.system, t.structure_residual});
    } catch (const std::exception& e) {
      if (skipped) skipped->push_back(name + ": " + e.what());
    }
  };
  add("modal", [&] { return modal_form(k); });
  add("normalized modal", [&] { return normalized_modal_form(k); });
  add("Schur", [&] { return schur_form(k); });
  add("balanced", [&] { return balanced_realization(k); });
  return out;
}

namespace {

// One row of the analyze table, with the certified gaps against `bounds`. A loop whose stability
// is not established gets no radii (null, with the reason): a radius is a distance to
// instability only for a stable loop. A radius the level sets did not certify carries its
// reason in real_radius_note / complex_radius_note (empty when certified).
json form_row(const std::string& name, const json& psi, const RealStabilityRadius& rr,
              const ComplexStabilityRadius& rc, const json& bounds,
              const StabilityAssessment& stability) {
  const bool established = stability.verdict != StabilityVerdict::NotEstablished;
  const std::string not_established = "stability not established: " + stability.reason;
  json row = {{"name", name},
              {"psi_total", psi},
              {"real_radius", established ? number_or_null(rr.radius) : json(nullptr)},
              {"real_radius_frequency", established ? number_or_null(rr.frequency) : json(nullptr)},
              {"real_radius_certified", established && rr.certified},
              {"real_radius_note", established ? rr.not_certified_reason : not_established},
              {"complex_radius", established ? number_or_null(rc.radius) : json(nullptr)},
              {"complex_radius_certified", established && rc.certified},
              {"complex_radius_note", established ? rc.not_certified_reason : not_established}};
  row.update(certified_gaps_json(bounds, row["psi_total"], row["real_radius"]));
  return row;
}

// The case's fragility options by their case-file names, and as one line for a report.
json fragility_options_json(const FragilityOptions& o) {
  const std::string weights = case_name_of(o.eigenvalue_weighting);
  const std::string summary =
      (weights == "stability_margin" ? "stability-margin" : weights) + " eigenvalue weights, " +
      case_name_of(o.perturbation) + " perturbation, " +
      (o.sensitivity_of == SensitivityOf::Eigenvalue ? "eigenvalue" : "stability-distance") +
      " sensitivity, " +
      (o.parameter_weighting == ParameterWeighting::All ? "all entries of X weighted"
                                                        : "entries exactly 0 or +-1 weighted 0");
  return {{"perturbation", case_name_of(o.perturbation)},
          {"sensitivity_of", case_name_of(o.sensitivity_of)},
          {"parameter_weighting", case_name_of(o.parameter_weighting)},
          {"eigenvalue_weighting", weights},
          {"summary", summary}};
}

json stability_json(const StabilityAssessment& a) {
  return {{"verdict", to_string(a.verdict)}, {"exact", a.exact}, {"reason", a.reason}};
}

// analyze_case for a sparse_state_space plant: the partial spectrum of the given loop once (the
// closed-loop eigenvalues are the same in every realization), then per form the partial Psi
// (its own eigenvectors) and the radii from one sampling of its response. The word-length
// columns need every eigenvalue and are left null with the reason.
json analyze_sparse_loop(const CaseFile& c, const StateSpace& k,
                         const std::vector<ControllerForm>& forms) {
  const SparseStateSpace& plant = *c.sparse_plant;
  const StabilityRadiusOptions radius = c.stability_radius.value_or(StabilityRadiusOptions{});
  const SparseClosedLoop loop = form_sparse_closed_loop(plant, k);
  const SparseSpectrum sp = sparse_boundary_spectrum(loop.A_cl, loop.sample_time);
  StabilityAssessment stability;
  stability.verdict = sp.verdict;
  stability.reason = sp.verdict_reason;
  json bounds;
  {
    const PartialEigenSensitivities ps = partial_eigen_sensitivities(loop, sp, c.fragility);
    bounds = realization_bounds_json(
        psi_lower_bound(ps.sensitivities, loop.controller_order, loop.sample_time, c.fragility),
        real_radius_upper_bound(loop, sp));
  }
  FragilityOptions skip = c.fragility;
  skip.parameter_weighting = ParameterWeighting::SkipTrivial;
  json rows = json::array();
  for (const ControllerForm& f : forms) {
    throw_if_interrupted();  // between forms (keel's Python module on Ctrl-C; base/interrupt.hpp)
    const SparseClosedLoop cl = form_sparse_closed_loop(plant, f.system);
    json psi = nullptr, psi_skip = nullptr;
    const PartialEigenSensitivities ps = partial_eigen_sensitivities(cl, sp, c.fragility);
    if (ps.sensitivities.well_defined) {
      psi = number_or_null(psi_terms(ps.sensitivities, cl.X, cl.sample_time, c.fragility).sum());
      psi_skip = number_or_null(psi_terms(ps.sensitivities, cl.X, cl.sample_time, skip).sum());
    }
    // The radii are distances to instability of a loop known to be stable: where stability is
    // not established form_row reports them null with the reason, so they are not computed.
    RealStabilityRadius rr;
    ComplexStabilityRadius rc;
    if (stability.verdict != StabilityVerdict::NotEstablished) {
      const StabilityRadiiOfTransform radii = sparse_radii_of_transform(cl, radius, {}, &sp);
      const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(cl.controller_order, cl.controller_order);
      rr = radii.real(I);
      rc = radii.complex(I);
    }
    json row = form_row(f.name, psi, rr, rc, bounds, stability);
    row["psi_total_skip_trivial"] = psi_skip;
    row["fwl_mu"] = nullptr;
    row["fwl_bits"] = nullptr;
    row["fwl_note"] =
        "not computed for a sparse plant (the margin needs every closed-loop eigenvalue)";
    rows.push_back(std::move(row));
  }
  return {{"loop", loop.sample_time > 0.0 ? "discrete" : "continuous"},
          {"sample_time", loop.sample_time},
          {"discretization", nullptr},
          {"closed_loop_poles", poles_json(sp.eigenvalues)},
          {"closed_loop_stable", sp.verdict == StabilityVerdict::Stable},
          {"stability", stability_json(stability)},
          {"sparse",
           {{"plant_nonzeros", plant.nonzeros()},
            {"spectrum_method", sp.method},
            {"eigenvalues_found", sp.eigenvalues.size()},
            {"partial", sp.eigenvalues.size() < loop.A_cl.rows()},
            {"unconverged_shifts", sp.unconverged_shifts}}},
          {"bounds", bounds},
          {"forms", rows}};
}

// One dense loop of the analyze table: every form of `controller` closed around `plant`.
// `discretization` is null for the case's models as given, and names the methods for a loop the
// study sampled itself.
json analyze_dense_loop(const CaseFile& c, const StateSpace& plant, const StateSpace& controller,
                        const std::vector<ControllerForm>& forms, json discretization) {
  const ClosedLoop loop = form_closed_loop(plant, controller);
  const Eigen::VectorXcd poles = loop.A_cl().eigenvalues();
  const StabilityAssessment stability = stability_verdict(loop);
  const json bounds = realization_bounds_json(loop, c.fragility);
  FragilityOptions skip = c.fragility;
  skip.parameter_weighting = ParameterWeighting::SkipTrivial;
  json rows = json::array();
  for (const ControllerForm& f : forms) {
    throw_if_interrupted();  // between forms (keel's Python module on Ctrl-C; base/interrupt.hpp)
    const ClosedLoop cl = form_closed_loop(plant, f.system);
    // One eigendecomposition per form for Psi_total, Psi(skip) and the FWL margin (the
    // sensitivities do not depend on the parameter weighting).
    EigenSensitivities sens;
    try {
      sens = closed_loop_eigen_sensitivity(cl, c.fragility);
    } catch (const NumericalError&) {
      // defective or nearly defective closed-loop eigenvalues: every measure undefined
    }
    auto psi_of = [&](const FragilityOptions& o) -> json {
      return sens.well_defined ? number_or_null(psi_terms(sens, cl.X, cl.sample_time, o).sum())
                               : json(nullptr);
    };
    const RealStabilityRadius rr =
        real_stability_radius(cl, c.stability_radius.value_or(StabilityRadiusOptions{}));
    json row =
        form_row(f.name, psi_of(c.fragility), rr, complex_stability_radius(cl), bounds, stability);
    row["psi_total_skip_trivial"] = psi_of(skip);
    const FwlStability fwl = fwl_stability_measure(sens, cl.X, cl.sample_time, c.fragility);
    const bool margin = fwl.mu > 0.0;
    row["fwl_mu"] = margin ? number_or_null(fwl.mu) : json(nullptr);
    row["fwl_bits"] = margin ? json(fwl.bits) : json(nullptr);
    row["fwl_note"] = margin ? ""
                      : stability.verdict == StabilityVerdict::Stable
                          ? "undefined: the closed-loop eigenvalue sensitivities are not defined"
                          : "no margin: the loop is not proved stable";
    rows.push_back(std::move(row));
  }
  return {{"loop", loop.sample_time > 0.0 ? "discrete" : "continuous"},
          {"sample_time", loop.sample_time},
          {"discretization", std::move(discretization)},
          {"closed_loop_poles", poles_json(poles)},
          {"closed_loop_stable", stability.verdict == StabilityVerdict::Stable},
          {"stability", stability_json(stability)},
          {"bounds", bounds},
          {"forms", rows}};
}

}  // namespace

std::vector<ControllerForm> analyze_controller_forms(const StateSpace& k,
                                                     std::vector<std::string>* skipped) {
  std::vector<ControllerForm> out = case_controller_forms(k, skipped);
  if (k.order() == 0) return out;
  const std::string adjoint = "adjoint (given transposed)";
  if (k.inputs() == 1 && k.outputs() == 1) {
    const StateSpace t(k.A().transpose(), k.C().transpose(), k.B().transpose(), k.D(),
                       k.sample_time());
    out.insert(out.begin() + 1, ControllerForm{adjoint, t, 0.0});
  } else if (skipped) {
    skipped->push_back(adjoint +
                       ": realizes the transposed transfer matrix, the same one only for a "
                       "single-input single-output controller");
  }
  const std::string unit = "modal, unit output gains";
  try {
    ModalOptions o;
    o.scaling = ModalScaling::UnitOutputGain;
    const TransformedRealization t = modal_form(k, o);
    auto at = std::find_if(out.begin(), out.end(),
                           [](const ControllerForm& f) { return f.name == "normalized modal"; });
    out.insert(at == out.end() ? out.end() : at + 1,
               ControllerForm{unit, t.system, t.structure_residual});
  } catch (const std::exception& e) {
    if (skipped) skipped->push_back(unit + ": " + e.what());
  }
  return out;
}

AnalyzeOptions analyze_options(const CaseFile& c, std::optional<double> h,
                               const std::string& option) {
  AnalyzeOptions o;
  if (c.sparse_plant) {
    if (h) {
      throw InvalidArgument(option +
                            ": does not apply to a sparse_state_space plant (it is analyzed as "
                            "given)");
    }
    return o;
  }
  o.sample_time = study_sample_time(c, h, 0.01, option);
  if (!(o.sample_time > 0.0) || !std::isfinite(o.sample_time)) {
    throw InvalidArgument(option + ": sample time " + std::to_string(o.sample_time) +
                          " s, expected a positive number of seconds");
  }
  return o;
}

std::string sparse_work_check(const CaseFile& c, const std::string& command) {
  if (!c.sparse_plant) return "";
  const long n = c.sparse_plant->order();
  // keel analyze of scripts/make-chain-case.sh N (order-3 controller), one run each on the 2-core
  // test machine (docs/large-plants.md, "Cost").
  const std::string measured = kSparseMeasured;
  const long cap = max_sparse_states();
  if (n > cap) {
    throw InvalidArgument(c.source + ": a sparse plant of " + std::to_string(n) +
                          " states, above the cap of " + std::to_string(cap) + " states for " +
                          command + " (" + measured + "); KEEL_MAX_SPARSE_STATES=N raises the cap");
  }
  if (n <= 100000) return "";
  return c.source + ": a sparse plant of " + std::to_string(n) + " states (" + measured + ")";
}

json analyze_case(const CaseFile& c, const AnalyzeOptions& options) {
  (void)sparse_work_check(c, "analyze");  // before any work
  const StateSpace& k = require_controller(c);
  const double h = options.sample_time;
  if (!(h >= 0.0) || !std::isfinite(h)) {
    throw InvalidArgument("analyze: sample_time " + std::to_string(h) +
                          ", expected 0 (the case's loop only) or a sample time > 0 s");
  }
  const bool models_discrete = c.sample_time > 0.0 && !c.continuous_controller;
  if (h > 0.0 && h != c.sample_time && (c.sample_time > 0.0 || c.sparse_plant)) {
    throw InvalidArgument(
        c.sparse_plant
            ? "analyze: sample_time: a sparse_state_space plant is analyzed as given only"
            : "analyze: sample_time " + std::to_string(h) + " s: the case's loop is discrete at " +
                  std::to_string(c.sample_time) + " s");
  }
  std::vector<std::string> skipped;
  json loops = json::array();
  if (c.sparse_plant) {
    loops.push_back(analyze_sparse_loop(c, k, case_controller_forms(k, &skipped)));
  } else if (models_discrete) {
    loops.push_back(
        analyze_dense_loop(c, c.plant, k, analyze_controller_forms(k, &skipped), nullptr));
  } else {
    // The continuous loop as given, and the sampled one: at the file's sample time, or at h.
    const auto [plant, controller] = case_models_at(c, 0.0);
    loops.push_back(analyze_dense_loop(c, plant, controller,
                                       analyze_controller_forms(controller, &skipped), nullptr));
    const double hs = c.sample_time > 0.0 ? c.sample_time : h;
    if (hs > 0.0) {
      const auto [pd, kd] = case_models_at(c, hs);
      std::vector<std::string> skipped_d;
      const json methods = {{"plant", case_name_of(c.plant_discretization)},
                            {"controller", case_name_of(c.controller_discretization)}};
      loops.push_back(
          analyze_dense_loop(c, pd, kd, analyze_controller_forms(kd, &skipped_d), methods));
      for (const std::string& s : skipped_d) {
        if (std::find(skipped.begin(), skipped.end(), s) == skipped.end()) {
          skipped.push_back("discrete loop: " + s);
        }
      }
    }
  }
  json published = nullptr;
  if (c.published) {
    published = {{"source", c.published->source}, {"figures", json::array()}};
    for (const PublishedFigure& f : c.published->figures) {
      published["figures"].push_back({{"name", f.name},
                                      {"psi_total", number_or_null(f.psi_total)},
                                      {"real_radius", number_or_null(f.real_radius)}});
    }
  }
  return {{"case", c.name},
          {"source", c.source},
          {"description", c.description},
          {"plant_order", c.sparse_plant ? c.sparse_plant->order() : c.plant.order()},
          {"controller_order", k.order()},
          {"options", fragility_options_json(c.fragility)},
          {"loops", loops},
          {"skipped_forms", skipped},
          {"published", published}};
}

std::string analyze_case_markdown(const json& a) {
  std::ostringstream md;
  md << "# keel analyze " << a["case"].get<std::string>() << "\n\n";
  if (!a["description"].get<std::string>().empty()) {
    md << a["description"].get<std::string>() << "\n\n";
  }
  md << "Source: " << a["source"].get<std::string>() << "; plant order "
     << a["plant_order"].get<long long>() << ", controller order "
     << a["controller_order"].get<long long>()
     << ". Psi_total: " << a["options"]["summary"].get<std::string>()
     << "; Psi(skip): the same with entries exactly 0 or +-1 weighted 0. Radii: 2-norm of a real "
        "(r_R) or complex (r_C) perturbation of X = [Dc Cc; Bc Ac]. mu: first-order max-norm FWL "
        "margin; bits: the word length it implies (docs/fragility.md).\n";
  std::vector<std::string> notes;
  for (const json& loop : a["loops"]) {
    const double h = loop["sample_time"].get<double>();
    md << "\n## "
       << (h > 0.0 ? "Discrete loop, h = " + num(loop["sample_time"]) + " s" : "Continuous loop");
    if (loop["discretization"].is_object()) {
      md << " (plant " << loop["discretization"]["plant"].get<std::string>() << ", controller "
         << loop["discretization"]["controller"].get<std::string>() << ")";
    }
    md << "\n\nClosed loop " << stability_text(loop["stability"]) << ".\n\n";
    if (loop.contains("sparse")) {
      const json& sp = loop["sparse"];
      md << "Sparse plant (" << sp["plant_nonzeros"].get<long long>() << " stored entries). "
         << (sp["partial"].get<bool>()
                 ? "Psi_total is a PARTIAL sum over the " +
                       std::to_string(sp["eigenvalues_found"].get<long long>()) +
                       " closed-loop eigenvalues found nearest the stability boundary (" +
                       sp["spectrum_method"].get<std::string>() +
                       "); the radius grid rests on them too, the stability verdict on the dense "
                       "eigenvalues up to the certificate limit (docs/large-plants.md)."
                 : "Every closed-loop eigenvalue is included (dense eigensolver).")
         << "\n\n";
    }
    md << "| realization | Psi_total | Psi(skip) | r_R | at (rad/s) | r_C | mu | bits | Psi / "
          "bound - 1 | r_R / bound |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const json& f : loop["forms"]) {
      md << "| " << f["name"].get<std::string>() << " | " << num(f["psi_total"]) << " | "
         << num(f["psi_total_skip_trivial"]) << " | " << radius_cell(f, "real_radius", notes)
         << " | " << num(f["real_radius_frequency"]) << " | "
         << radius_cell(f, "complex_radius", notes) << " | " << num(f["fwl_mu"]) << " | "
         << (f["fwl_bits"].is_null() ? "-" : std::to_string(f["fwl_bits"].get<int>())) << " | "
         << num(f["psi_certified_gap"]) << " | " << num(f["real_radius_certified_ratio"]) << " |\n";
    }
    md << "\n" << bounds_text(loop["bounds"]) << " (docs/certificates.md).\n";
    md << (loop.contains("sparse") && loop["sparse"]["partial"].get<bool>()
               ? "\nClosed-loop eigenvalues found: "
               : "\nClosed-loop poles: ");
    bool first = true;
    for (const json& p : loop["closed_loop_poles"]) {
      const double im = p[1].get<double>();
      if (im < 0.0) continue;
      md << (first ? "" : ", ") << num(p[0]) << (im > 0.0 ? " +- j" + num(json(im)) : "");
      first = false;
    }
    md << ".\n";
  }
  if (!notes.empty()) md << "\n";
  for (std::size_t i = 0; i < notes.size(); ++i) md << "[" << i + 1 << "] " << notes[i] << "\n";
  std::vector<std::string> fwl_notes;
  for (const json& loop : a["loops"]) {
    for (const json& f : loop["forms"]) {
      const std::string n = f["fwl_note"].get<std::string>();
      if (!n.empty() && std::find(fwl_notes.begin(), fwl_notes.end(), n) == fwl_notes.end()) {
        fwl_notes.push_back(n);
      }
    }
  }
  for (const std::string& n : fwl_notes) md << "\nmu and bits \"-\": " << n << ".\n";
  if (!a["skipped_forms"].empty()) {
    md << "\nNot applicable:\n";
    for (const json& s : a["skipped_forms"]) md << "- " << s.get<std::string>() << "\n";
  }
  if (a["published"].is_object()) {
    md << "\n## Published figures\n\nFrom " << a["published"]["source"].get<std::string>()
       << ". Reported by the source, not computed by keel.\n\n| realization | Psi_total | r_R "
          "|\n|---|---|---|\n";
    for (const json& f : a["published"]["figures"]) {
      md << "| " << f["name"].get<std::string>() << " | " << num(f["psi_total"]) << " | "
         << num(f["real_radius"]) << " |\n";
    }
  }
  return md.str();
}

json realize_case(const CaseFile& c, const std::function<void(const std::string&)>& progress) {
  (void)sparse_work_check(c, "realize");  // before any work
  const StateSpace& k = require_controller(c);
  require_runnable_tasks(c);
  const std::vector<ControllerForm> forms = case_controller_forms(k);
  json runs = json::array();
  json stability;
  std::shared_ptr<const SparseSpectrum> spectrum;  // sparse: one for every search of the case
  int task_index = 0, realize_tasks = 0;
  for (const CaseTask& task : c.tasks) {
    ++task_index;
    const auto* t = std::get_if<RealizeTask>(&task);
    if (!t) continue;
    ++realize_tasks;
    for (const RealizationObjective objective : t->objectives) {
      RealizationSearchOptions o = t->options;
      o.objective = objective;
      if (c.sparse_plant && !spectrum) {
        const SparseClosedLoop loop = form_sparse_closed_loop(*c.sparse_plant, k);
        spectrum = std::make_shared<const SparseSpectrum>(
            sparse_boundary_spectrum(loop.A_cl, loop.sample_time));
      }
      const RealizationSearch search = c.sparse_plant
                                           ? RealizationSearch(*c.sparse_plant, k, o, spectrum)
                                           : RealizationSearch(c.plant, k, o);
      if (stability.is_null()) stability = stability_json(search.stability());
      for (const std::string& solver_name : t->solvers) {
        const std::unique_ptr<Solver> solver = make_solver(solver_name);
        json r = realize(c.name, search, *solver,
                         realization_solver_options(solver_name, search, t->tolerance), forms);
        r["task"] = task_index - 1;
        if (progress) {
          progress(r["objective"].get<std::string>() + " " + solver_name + ": " +
                   (r["best"].is_null() ? "no accepted run: " + why_no_accepted_run(r) : "done"));
        }
        runs.push_back(std::move(r));
      }
    }
  }
  if (realize_tasks == 0) {
    throw InvalidArgument(c.source + ": run: no realize task (add {\"task\": \"realize\"})");
  }
  return {{"case", c.name}, {"source", c.source}, {"stability", stability}, {"runs", runs}};
}

std::string realize_case_text(const json& report) {
  std::ostringstream os;
  os << "case " << report["case"].get<std::string>() << " (" << report["source"].get<std::string>()
     << "): closed loop " << stability_text(report["stability"]) << "\n";
  for (const json& r : report["runs"]) {
    os << "  " << r["objective"].get<std::string>() << " with " << r["solver"].get<std::string>()
       << ": ";
    if (r["best"].is_null()) {
      os << "no accepted run: " << why_no_accepted_run(r) << "\n";
      continue;
    }
    const json& b = r["best"];
    os << "Psi_total " << num(b["psi_total"]) << ", r_R " << num(b["real_radius"])
       << (b.value("real_radius_certified", true) ? "" : " (not certified)") << " (from "
       << b["start"].get<std::string>() << "; x" << num(b["psi_gain_over_best_standard"])
       << " in Psi, x" << num(b["real_radius_gain_over_best_standard"])
       << " in r_R over the best standard form; certified: Psi / bound - 1 = "
       << num(b["psi_certified_gap"]) << ", r_R / bound = " << num(b["real_radius_certified_ratio"])
       << ")\n";
    if (!b.value("real_radius_certified", true)) {
      os << "    r_R not certified: " << b.value("real_radius_note", std::string()) << "\n";
    }
  }
  return os.str();
}

}  // namespace keel::studies
