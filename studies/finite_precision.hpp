// The UH-60 finite-word-length report (docs/finite-precision.md): per controller form, the
// smallest word length of a fixed-point and of a floating-point implementation that keeps the
// discrete loop stable, next to the first-order FWL estimate.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "models/uh60.hpp"
#include "solvers/registry.hpp"

namespace keel::studies {

/// For the UH-60 discrete loop (plant by ZOH, controller forms by Tustin, sample time h seconds)
/// and the forms TF (controllable companion), modal (unscaled), normalized modal, balanced and
/// the min-Psi optimum (realization search, objective Psi, `solver` from the schur-qr start,
/// validated), as JSON with stable keys:
///   {"case", "sample_time", "solver", "word_length_range": [2, 32], "mantissa_range": [1, 52],
///    "notes": {...},
///    "forms": [{"name", "psi_total", "spectral_radius", "closed_loop_poles",
///               "fixed_point": {"min_stable_word_length", "first_stable_word_length",
///                               "stable": {"8","12","16","24"},
///                               "closed_loop_poles": {"8","12","16","24"},
///                               "stable_by_word_length": {"2".."32"}, "spectral_radius_16"},
///               "fixed_point_truncation": {"min_stable_word_length"},
///               "fixed_point_linf_scaled": {"min_stable_word_length"},
///               "common_fractional_bits": {"min_stable"},
///               "float": {"min_stable_mantissa_bits"},
///               "fwl_estimate": {"additive_mu", "fractional_bits", "multiplicative_mu",
///                                "mantissa_bits"}}],
///    "optimum": {"status", "psi_total", "validation": {...}} }
/// Poles are [re, im] pairs (z plane) of the loop with the exact / quantized coefficients.
/// min_stable_* are -1 when the longest word tried is unstable. Throws InvalidArgument for a bad
/// h or solver name; the optimum row is omitted (and "optimum" says why) when the search fails.
nlohmann::json uh60_finite_precision(models::Uh60Variant variant, double h = 0.01,
                                     const std::string& solver = default_solver());

/// Markdown rendering of uh60_finite_precision (the table and the notes).
std::string uh60_finite_precision_markdown(const nlohmann::json& report);

}  // namespace keel::studies
