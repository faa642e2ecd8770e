#include "studies/bounds.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "studies/json_util.hpp"
#include "synthesis/realization_bounds.hpp"

namespace keel::studies {

using nlohmann::json;

json realization_bounds_json(const ClosedLoop& loop, const FragilityOptions& options) {
  return realization_bounds_json(psi_lower_bound(loop, options), real_radius_upper_bound(loop));
}

json realization_bounds_json(const PsiLowerBound& pb, const RadiusUpperBound& rb) {
  return {{"psi_lower_bound", pb.valid ? number_or_null(pb.value) : json(nullptr)},
          {"psi_lower_bound_note", pb.reason},
          {"real_radius_upper_bound", rb.valid ? number_or_null(rb.value) : json(nullptr)},
          {"real_radius_upper_bound_note", rb.reason},
          {"real_radius_bound_point", rb.valid ? json(rb.boundary_point) : json(nullptr)}};
}

json certified_gaps_json(const json& bounds, const json& psi, const json& real_radius) {
  json out = {{"psi_certified_gap", nullptr}, {"real_radius_certified_ratio", nullptr}};
  const json& pb = bounds.at("psi_lower_bound");
  const json& rb = bounds.at("real_radius_upper_bound");
  if (pb.is_number() && psi.is_number() && pb.get<double>() > 0.0) {
    // Psi_total >= the bound; a computed gap below 0 by no more than rounding (-4.4e-16 when
    // Psi_total attains the bound) is 0. A larger negative gap is kept: it would show an error.
    double gap = psi.get<double>() / pb.get<double>() - 1.0;
    if (gap < 0.0 && gap >= -1e-12) gap = 0.0;
    out["psi_certified_gap"] = number_or_null(gap);
  }
  if (rb.is_number() && real_radius.is_number() && rb.get<double>() > 0.0) {
    out["real_radius_certified_ratio"] =
        number_or_null(real_radius.get<double>() / rb.get<double>());
  }
  return out;
}

std::string bounds_text(const json& b) {
  std::ostringstream os;
  os << std::setprecision(4) << "bounds over all realizations: ";
  if (b["psi_lower_bound"].is_number()) {
    os << "Psi_total >= " << b["psi_lower_bound"].get<double>();
  } else {
    os << "no Psi_total bound (" << b["psi_lower_bound_note"].get<std::string>() << ")";
  }
  os << ", ";
  if (b["real_radius_upper_bound"].is_number()) {
    // The boundary point is s0 = 0 (continuous) or z0 = +-1 (discrete), never 0 for a discrete
    // loop.
    const double s0 = b["real_radius_bound_point"].get<double>();
    os << "r_R <= " << b["real_radius_upper_bound"].get<double>() << " (perturbation at "
       << (s0 == 0.0  ? std::string("s = 0")
           : s0 > 0.0 ? std::string("z = 1")
                      : "z = -1")
       << ")";
  } else {
    os << "no r_R bound (" << b["real_radius_upper_bound_note"].get<std::string>() << ")";
  }
  return os.str();
}

}  // namespace keel::studies
