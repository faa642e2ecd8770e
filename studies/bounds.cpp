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

namespace {

// Relative rounding allowance of a figure against its bound: Psi_total and r_R are computed to
// about 1e-12 relative on well-conditioned loops, and the bounds to rounding; a violation
// within this is the two computations meeting at the optimum, beyond it one of them is wrong.
constexpr double kGapRounding = 1e-9;

std::string gap_text(double v) {
  std::ostringstream os;
  os << std::setprecision(3) << v;
  return os.str();
}

}  // namespace

json certified_gaps_json(const json& bounds, const json& psi, const json& real_radius) {
  json out = {{"psi_certified_gap", nullptr},
              {"psi_certified_gap_note", ""},
              {"real_radius_certified_ratio", nullptr},
              {"real_radius_certified_ratio_note", ""}};
  const json& pb = bounds.at("psi_lower_bound");
  const json& rb = bounds.at("real_radius_upper_bound");
  if (pb.is_number() && psi.is_number() && pb.get<double>() > 0.0) {
    // Psi >= bound for every realization: the gap is never negative.
    const double gap = psi.get<double>() / pb.get<double>() - 1.0;
    if (gap >= 0.0) {
      out["psi_certified_gap"] = number_or_null(gap);
    } else if (gap >= -kGapRounding) {
      out["psi_certified_gap"] = 0.0;
      out["psi_certified_gap_note"] =
          "Psi_total equals its lower bound within rounding (computed gap " + gap_text(gap) + ")";
    } else {
      out["psi_certified_gap_note"] = "undefined: Psi_total lies below its lower bound by " +
                                      gap_text(-gap) +
                                      " relative, more than rounding explains (one of the two "
                                      "computations is not accurate on this loop)";
    }
  }
  if (rb.is_number() && real_radius.is_number() && rb.get<double>() > 0.0) {
    // r_R <= bound for every realization: the ratio is never above 1.
    const double ratio = real_radius.get<double>() / rb.get<double>();
    if (ratio <= 1.0) {
      out["real_radius_certified_ratio"] = number_or_null(ratio);
    } else if (ratio <= 1.0 + kGapRounding) {
      out["real_radius_certified_ratio"] = 1.0;
      out["real_radius_certified_ratio_note"] =
          "r_R equals its upper bound within rounding (computed ratio 1 + " +
          gap_text(ratio - 1.0) + ")";
    } else {
      out["real_radius_certified_ratio_note"] = "undefined: r_R lies above its upper bound by " +
                                                gap_text(ratio - 1.0) +
                                                " relative, more than rounding explains";
    }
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
