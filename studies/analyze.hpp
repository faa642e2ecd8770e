// `keel analyze`: the fragility table of a built-in case (every controller realization,
// continuous and discrete loop), with the seed's reported figures beside ours.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "models/uh60.hpp"

namespace keel::studies {

/// Fragility of each realization of the UH-60 pitch-hold controller. Loops: continuous, and
/// discrete at sample time h seconds (plant by ZOH, controller realization by Tustin, which
/// keeps realizations similar). Per loop and form: Psi_total with the default options (unit
/// eigenvalue weights, additive perturbation, all entries weighted), Psi_total skipping entries
/// that are exactly 0 or +-1, the real and complex stability radii (2-norm of the perturbation
/// of X), the first-order FWL margin mu and its word length (fractional bits). JSON keys:
///   {"case", "sample_time", "options", "seed_reference": [...],
///    "loops": [{"loop": "continuous"|"discrete", "bounds": {...}, "forms": [{"name",
///     "psi_total", "psi_total_skip_trivial", "real_radius", "real_radius_frequency",
///     "real_radius_certified", "real_radius_note" (why not, when not certified),
///     "complex_radius", "fwl_mu", "fwl_bits", "psi_certified_gap",
///     "real_radius_certified_ratio"}]}]}
/// "bounds" (studies/bounds.hpp): the Psi_total lower bound and r_R upper bound over every
/// realization of the loop; the gaps are Psi / bound - 1 and r_R / bound.
/// Undefined values (defective eigenvalues) are null.
nlohmann::json uh60_fragility_table(models::Uh60Variant variant, double sample_time);

/// Plain-text rendering (also used as the Markdown report body inside a code block).
std::string fragility_table_text(const nlohmann::json& table);

}  // namespace keel::studies
