#include "studies/finite_precision.hpp"

#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "problems/case_file.hpp"
#include "solvers/multistart.hpp"
#include "solvers/registry.hpp"
#include "studies/implementation_responses.hpp"
#include "studies/json_util.hpp"
#include "studies/realize.hpp"
#include "studies/report.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"
#include "synthesis/fragility.hpp"

namespace keel::studies {

namespace {

using nlohmann::json;

constexpr int kMaxWord = 32;

json search_json(const WordLengthSearch& s) {
  json st = json::object();
  for (int W = s.min; W <= s.max; ++W) st[std::to_string(W)] = s.at(W);
  return st;
}

json form_row(const std::string& name, const StateSpace& plant, const StateSpace& k) {
  const ClosedLoop cl = form_closed_loop(plant, k);
  const WordLengthSearch fx = fixed_point_word_length(plant, k, 2, kMaxWord);
  const WordLengthSearch ft = fixed_point_word_length(plant, k, 2, kMaxWord, Rounding::Truncate);
  ScalingOptions so;
  so.rule = StateScaling::LInfinity;
  const WordLengthSearch fs = fixed_point_word_length(plant, scale_states(k, so), 2, kMaxWord);
  const WordLengthSearch cf = common_fractional_bits(plant, k, 0, 48);
  const WordLengthSearch fl = mantissa_length(plant, k, 1, 52);
  FragilityOptions add, mul;
  mul.perturbation = Perturbation::Multiplicative;
  const FwlStability fa = fwl_stability_measure(cl, add);
  const FwlStability fm = fwl_stability_measure(cl, mul);
  json stable = json::object();
  json poles = json::object();
  for (const int W : {8, 12, 16, 24}) {
    stable[std::to_string(W)] = fx.at(W);
    const QuantizedRealization qw = quantize_realization(k, coefficient_formats(k, W));
    poles[std::to_string(W)] = poles_json(quantized_loop(plant, qw.values).eigenvalues);
  }
  const QuantizedRealization q16 = quantize_realization(k, coefficient_formats(k, 16));
  return {{"name", name},
          {"psi_total", number_or_null(psi_total(cl))},
          {"spectral_radius", quantized_loop(plant, k).spectral_radius},
          {"closed_loop_poles", poles_json(quantized_loop(plant, k).eigenvalues)},
          {"fixed_point",
           {{"min_stable_word_length", fx.min_stable},
            {"first_stable_word_length", fx.first_stable},
            {"stable", stable},
            {"closed_loop_poles", poles},
            {"stable_by_word_length", search_json(fx)},
            {"spectral_radius_16", quantized_loop(plant, q16.values).spectral_radius}}},
          {"fixed_point_truncation", {{"min_stable_word_length", ft.min_stable}}},
          {"fixed_point_linf_scaled", {{"min_stable_word_length", fs.min_stable}}},
          {"common_fractional_bits", {{"min_stable", cf.min_stable}}},
          {"float", {{"min_stable_mantissa_bits", fl.min_stable}}},
          {"fwl_estimate",
           {{"additive_mu", fa.mu},
            {"fractional_bits", fa.bits},
            {"multiplicative_mu", fm.mu},
            {"mantissa_bits", fm.bits}}}};
}

std::string fp_num(const json& v) {
  if (v.is_null()) return "-";
  if (v.is_number_integer()) {
    const long n = v.get<long>();
    return n < 0 ? std::string("none") : std::to_string(n);
  }
  if (v.is_boolean()) return v.get<bool>() ? "stable" : "UNSTABLE";
  std::ostringstream os;
  os << std::setprecision(4) << v.get<double>();
  return os.str();
}

}  // namespace

json finite_precision_report(const std::string& case_name, const StateSpace& plant,
                             const std::vector<NamedRealization>& forms,
                             const RealizationSearch& search, const std::string& solver_name,
                             const std::string& loop_note) {
  if (!plant.is_discrete()) {
    throw InvalidArgument("finite_precision_report: the plant must be discrete");
  }
  const double h = plant.sample_time();
  for (const NamedRealization& f : forms) {
    if (!f.controller.is_discrete() || f.controller.sample_time() != h) {
      throw InvalidArgument("finite_precision_report: realization '" + f.name +
                            "' must be discrete with the plant's sample time " + fp_num(h) + " s");
    }
  }
  const std::unique_ptr<Solver> solver = make_solver(solver_name);
  json out;
  out["case"] = case_name;
  out["sample_time"] = h;
  out["solver"] = solver_name;
  out["word_length_range"] = {2, kMaxWord};
  out["mantissa_range"] = {1, 52};
  out["notes"] = {
      {"loop", loop_note},
      {"fixed_point",
       "W bits per coefficient group A_c, B_c, C_c, D_c, fractional bits per group as large as "
       "the group's largest magnitude allows (coefficient_format), rounding to nearest; "
       "min_stable_word_length: smallest W from which every W up to 32 gives a stable loop"},
      {"fixed_point_linf_scaled", "the same after l-infinity state scaling of the realization"},
      {"common_fractional_bits",
       "one fractional-bit count F for every entry of X (no saturation): the model of the "
       "additive FWL estimate"},
      {"float", "every coefficient rounded to p mantissa bits (round to nearest even)"},
      {"fwl_estimate",
       "fwl_stability_measure: additive -> fractional bits f with 2^-(f+1) < mu; "
       "multiplicative -> mantissa bits b with 2^-b < mu"}};
  json rows = json::array();
  for (const NamedRealization& f : forms) rows.push_back(form_row(f.name, plant, f.controller));

  // The min-Psi optimum from the schur-qr start.
  json opt;
  try {
    std::vector<StartingPoint> starts;
    for (const StartingPoint& s : search.starting_points())
      if (s.name == "schur-qr") starts.push_back(s);
    if (starts.empty()) throw NumericalError("no schur-qr start for the realization search");
    const ResultValidator validate = realization_validator(search);
    const MultiStartResult ms = multi_start(
        *solver, search, starts, realization_solver_options(solver_name, search, 1e-10), validate);
    const MultiStartRun* best = ms.best_run();
    opt["status"] = to_string(ms.runs.front().result.status);
    if (best == nullptr) {
      opt["message"] = ms.runs.front().result.message + " " + ms.runs.front().rejection;
    } else {
      const RealizationValidation v = validate_realization(search, best->result.x);
      const StateSpace k = search.realization(search.transform(best->result.x));
      opt["psi_total"] = number_or_null(v.psi);
      opt["validation"] = {{"condition", v.condition},
                           {"eigenvalue_error", v.eigenvalue_error},
                           {"frequency_response_error", v.frequency_response_error}};
      opt["A"] = matrix_json(k.A());
      opt["B"] = matrix_json(k.B());
      opt["C"] = matrix_json(k.C());
      opt["D"] = matrix_json(k.D());
      std::string name = "optimal (min Psi, ";
      name.append(solver_name).append(" from schur-qr)");
      rows.push_back(form_row(name, plant, k));
    }
  } catch (const NumericalError& e) {
    opt["status"] = "failed";
    opt["message"] = e.what();
  }
  out["forms"] = rows;
  out["optimum"] = opt;
  return out;
}

json uh60_finite_precision(models::Uh60Variant variant, double h, const std::string& solver_name) {
  require_sample_time(h);
  solver_info(solver_name);  // an unknown name fails before any work
  RealizationSearchOptions ro;
  ro.objective = RealizationObjective::Psi;
  return finite_precision_report(
      models::uh60_variant_name(variant), discretize(models::uh60_plant(variant), h),
      uh60_discrete_standard_forms(h), uh60_realization_search(variant, h, ro), solver_name,
      "plant by ZOH, controller forms by Tustin, sample time h");
}

json case_finite_precision(const CaseFile& c, double h, const std::string& solver_name) {
  if (!c.controller) throw InvalidArgument(c.source + ": the case defines no controller");
  require_sample_time(h);
  solver_info(solver_name);  // an unknown name fails before any work
  const auto [plant, controller] = case_models_at(c, h);
  const std::vector<NamedRealization> forms = case_named_realizations(controller);
  RealizationSearchOptions ro;
  ro.objective = RealizationObjective::Psi;
  ro.fragility = c.fragility;
  const std::string note =
      c.sample_time > 0.0
          ? "the case's discrete loop (sample time h); the forms are realizations of its controller"
          : "the case's continuous models discretized at h with its methods (plant: " +
                case_name_of(c.plant_discretization) +
                ", controller: " + case_name_of(c.controller_discretization) +
                "); the forms are realizations of the discrete controller";
  return finite_precision_report(
      c.name, plant, forms,
      sampled_loop_search(plant, controller, ro, study_sample_time_field(c, "--h")), solver_name,
      note);
}

std::string finite_precision_markdown(const json& r) {
  std::ostringstream md;
  md << "# keel: finite-precision implementation of the `" << r["case"].get<std::string>()
     << "` controller (h = " << r["sample_time"].get<double>() << " s)\n\n";
  md << "Smallest word lengths that keep the discrete loop stable ("
     << r["notes"]["loop"].get<std::string>()
     << "). \"W_min\": smallest W from which every W up to " << r["word_length_range"][1]
     << " is stable; \"none\" if even that is unstable.\n\n";
  md << "| form | Psi_total | W_min fixed (round) | W_min fixed (trunc) | W_min fixed, l-inf "
        "scaled | common F_min | FWL est. f | float p_min | FWL est. p | W=8 | W=12 | W=16 | "
        "W=24 |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& f : r["forms"]) {
    md << "| " << f["name"].get<std::string>() << " | " << fp_num(f["psi_total"]) << " | "
       << fp_num(f["fixed_point"]["min_stable_word_length"]) << " | "
       << fp_num(f["fixed_point_truncation"]["min_stable_word_length"]) << " | "
       << fp_num(f["fixed_point_linf_scaled"]["min_stable_word_length"]) << " | "
       << fp_num(f["common_fractional_bits"]["min_stable"]) << " | "
       << fp_num(f["fwl_estimate"]["fractional_bits"]) << " | "
       << fp_num(f["float"]["min_stable_mantissa_bits"]) << " | "
       << fp_num(f["fwl_estimate"]["mantissa_bits"]);
    for (const char* W : {"8", "12", "16", "24"})
      md << " | " << fp_num(f["fixed_point"]["stable"][W]);
    md << " |\n";
  }
  md << "\nColumns: fixed point with W bits per coefficient group and the fractional bits of "
        "each group fitted to its largest entry; the same with truncation; the same after "
        "l-infinity state scaling; one common fractional-bit count F for all of X (the model of "
        "the additive FWL estimate, whose implied F is the next column); floating point with p "
        "mantissa bits (next to the multiplicative FWL estimate); stability at fixed W.\n";
  const json& o = r["optimum"];
  md << "\nOptimum: status " << o.value("status", std::string("-"));
  if (o.contains("psi_total")) {
    md << ", Psi_total " << fp_num(o["psi_total"]) << ", cond(T) "
       << fp_num(o["validation"]["condition"]) << ", frequency-response change "
       << fp_num(o["validation"]["frequency_response_error"]);
  }
  if (o.contains("message")) md << " (" << o["message"].get<std::string>() << ")";
  md << ".\n";
  return md.str();
}

}  // namespace keel::studies
