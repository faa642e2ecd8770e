#include "studies/analyze.hpp"

#include "studies/bounds.hpp"
#include "studies/json_util.hpp"
#include "studies/report.hpp"

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <vector>

#include "base/error.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel::studies {

namespace {

using nlohmann::json;

std::string cell(const json& v, int width, int prec = 4) {
  std::ostringstream os;
  os << std::setw(width);
  if (v.is_null()) {
    os << "undef";
  } else if (v.is_number_integer()) {
    os << v.get<long long>();
  } else {
    os << std::setprecision(prec) << std::scientific << v.get<double>();
  }
  return os.str();
}

// A ratio in [0, 1] as a fixed-point number ("undef" for null).
std::string ratio_cell(const json& v, int width) {
  std::ostringstream os;
  os << std::setw(width);
  if (v.is_null()) {
    os << "undef";
  } else {
    os << std::fixed << std::setprecision(4) << v.get<double>();
  }
  return os.str();
}

}  // namespace

json uh60_fragility_table(models::Uh60Variant variant, double h) {
  require_sample_time(h);
  const StateSpace plant = models::uh60_plant(variant);
  const std::vector<ControllerForm> forms = uh60_controller_forms();
  FragilityOptions defaults, skip;
  skip.parameter_weighting = ParameterWeighting::SkipTrivial;

  json out;
  out["case"] = models::uh60_variant_name(variant);
  out["sample_time"] = h;
  out["options"] = {
      {"psi_total", "unit eigenvalue weights, additive perturbation, all entries of X weighted"},
      {"psi_total_skip_trivial", "as psi_total, entries exactly 0 or +-1 weighted 0"},
      {"radii", "2-norm of a real (r_R) or complex (r_C) perturbation of X = [Dc Cc; Bc Ac]"},
      {"fwl", "first-order max-norm margin mu; bits = fractional bits of rounding fixed point"},
      {"discrete_loop", "plant by ZOH, controller realization by Tustin, sample time h"}};
  out["seed_reference"] = json::array(
      {{{"name", "transfer-function form"}, {"psi_total", 1.6011e10}, {"real_radius", 1.000e-3}},
       {{"name", "normalized modal form"}, {"psi_total", 2.3021e3}, {"real_radius", 42.23e-3}},
       {{"name", "optimal (min Psi over T)"}, {"psi_total", 214.3169}, {"real_radius", 59.18e-3}}});
  json loops = json::array();
  for (const bool discrete : {false, true}) {
    const StateSpace p = discrete ? discretize(plant, h) : plant;
    json rows = json::array();
    // Bounds over all realizations: the same for every form (they are realizations of one
    // controller; Tustin keeps them similar), so computed from the first.
    json bounds;
    for (const ControllerForm& f : forms) {
      const StateSpace k = discrete ? discretize(f.system, h, Discretization::Tustin) : f.system;
      const ClosedLoop cl = form_closed_loop(p, k);
      if (bounds.is_null()) bounds = realization_bounds_json(cl, defaults);
      const RealStabilityRadius rr = real_stability_radius(cl);
      const FwlStability fwl = fwl_stability_measure(cl);
      json row = {{"name", f.name},
                  {"psi_total", number_or_null(psi_total(cl, defaults))},
                  {"psi_total_skip_trivial", number_or_null(psi_total(cl, skip))},
                  {"real_radius", number_or_null(rr.radius)},
                  {"real_radius_frequency", rr.frequency},
                  {"real_radius_certified", rr.certified},
                  {"real_radius_note", rr.not_certified_reason},
                  {"complex_radius", number_or_null(complex_stability_radius(cl).radius)},
                  {"fwl_mu", number_or_null(fwl.mu)},
                  {"fwl_bits", fwl.bits}};
      row.update(certified_gaps_json(bounds, row["psi_total"], row["real_radius"]));
      rows.push_back(std::move(row));
    }
    loops.push_back(
        {{"loop", discrete ? "discrete" : "continuous"}, {"bounds", bounds}, {"forms", rows}});
  }
  out["loops"] = loops;
  return out;
}

std::string fragility_table_text(const json& t) {
  std::ostringstream os;
  os << "case " << t["case"].get<std::string>()
     << "; Psi_total: " << t["options"]["psi_total"].get<std::string>() << "\n";
  for (const auto& loop : t["loops"]) {
    const bool discrete = loop["loop"] == "discrete";
    os << "\n" << (discrete ? "discrete loop, h = " : "continuous loop");
    if (discrete) os << t["sample_time"].get<double>() << " s (plant ZOH, controller Tustin)";
    os << "\n"
       << std::left << std::setw(54) << "form" << std::right << std::setw(12) << "Psi_total"
       << std::setw(12) << "Psi(skip)" << std::setw(11) << "r_R" << std::setw(13) << "r_C"
       << std::setw(12) << "mu" << std::setw(6) << "bits" << std::setw(12) << "Psi/bnd-1"
       << std::setw(10) << "r_R/bnd"
       << "\n";
    for (const auto& r : loop["forms"]) {
      os << std::left << std::setw(54) << r["name"].get<std::string>() << std::right
         << cell(r["psi_total"], 12, 3) << cell(r["psi_total_skip_trivial"], 12, 3)
         << cell(r["real_radius"], 11, 3) << (r["real_radius_certified"].get<bool>() ? " " : "*")
         << cell(r["complex_radius"], 12, 3) << cell(r["fwl_mu"], 12, 3) << cell(r["fwl_bits"], 6)
         << cell(r["psi_certified_gap"], 12, 3) << ratio_cell(r["real_radius_certified_ratio"], 10)
         << "\n";
    }
    os << bounds_text(loop["bounds"]) << "\n";
    for (const auto& r : loop["forms"]) {
      if (!r["real_radius_certified"].get<bool>()) {
        os << "* " << r["name"].get<std::string>()
           << ": r_R not certified: " << r["real_radius_note"].get<std::string>() << "\n";
      }
    }
  }
  os << "\nseed (section 4; weights, units and sampling not stated):\n";
  for (const auto& s : t["seed_reference"]) {
    os << "  " << std::left << std::setw(52) << s["name"].get<std::string>() << std::right
       << cell(s["psi_total"], 12, 4) << cell(s["real_radius"], 12, 4) << "\n";
  }
  return os.str();
}

}  // namespace keel::studies
