// Report glue for the bounds over all realizations (synthesis/realization_bounds.hpp): the bounds
// of a loop as JSON and the certified gaps of a realization's figures, used by keel analyze,
// keel realize and keel bench.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization_bounds.hpp"

namespace keel::studies {

/// The bounds of `loop` (any realization of its controller) as JSON with stable keys:
///   {"psi_lower_bound": number | null, "psi_lower_bound_note": "" | why there is none,
///    "real_radius_upper_bound": number | null, "real_radius_upper_bound_note": "" | why,
///    "real_radius_bound_point": s0 | z0 | null}
/// Psi with `options` (the bound exists only for additive, all-entries, eigenvalue sensitivity);
/// r_R for unstructured real perturbations of the whole X.
nlohmann::json realization_bounds_json(const ClosedLoop& loop, const FragilityOptions& options);
/// The same from bounds computed elsewhere (e.g. RealizationSearch::psi_bound of a sparse search).
nlohmann::json realization_bounds_json(const PsiLowerBound& psi, const RadiusUpperBound& radius);

/// {"psi_certified_gap": Psi / bound - 1 | null, "real_radius_certified_ratio": r_R / bound |
/// null} for the figures `psi` and `real_radius` (numbers or null) against `bounds` (as above).
/// A gap in [-1e-12, 0) (Psi at the bound, to rounding: -4.4e-16) is reported as 0.
nlohmann::json certified_gaps_json(const nlohmann::json& bounds, const nlohmann::json& psi,
                                   const nlohmann::json& real_radius);

/// One line: "bounds over all realizations: Psi_total >= 63.8, r_R <= 0.0221 (at s = 0)", with
/// the reason in place of a bound that does not exist.
std::string bounds_text(const nlohmann::json& bounds);

}  // namespace keel::studies
