// The finite-word-length report of a discrete loop (docs/finite-precision.md): per controller
// form, the smallest word length of a fixed-point and of a floating-point implementation that
// keeps the loop stable, next to the first-order FWL estimate; for the UH-60 cases and for any
// case file.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "models/uh60.hpp"
#include "problems/realization_search.hpp"
#include "solvers/registry.hpp"
#include "studies/implementation_responses.hpp"

namespace keel {
struct CaseFile;  // problems/case_file.hpp
}  // namespace keel

namespace keel::studies {

/// The report of one discrete loop: `plant` (discrete, sample time h) closed by each of `forms`
/// (discrete realizations at h of one controller), then by the min-Psi optimum of `search` (the
/// same loop; objective Psi, `solver` from the schur-qr start, validated). `loop_note` says how
/// the loop was formed (notes.loop). JSON with stable keys:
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
///    "optimum": {"status", "psi_total", "validation": {...}, "A", "B", "C", "D"} }
/// Poles are [re, im] pairs (z plane) of the loop with the exact / quantized coefficients.
/// min_stable_* are -1 when the longest word tried is unstable. Throws InvalidArgument for a
/// continuous plant, a form not at the plant's sample time or a bad solver name; the optimum row
/// is omitted (and "optimum" says why) when the search fails.
nlohmann::json finite_precision_report(const std::string& case_name, const StateSpace& plant,
                                       const std::vector<NamedRealization>& forms,
                                       const RealizationSearch& search, const std::string& solver,
                                       const std::string& loop_note);

/// The UH-60 loop at sample time h seconds (plant by ZOH; the forms TF (controllable companion),
/// modal (unscaled), normalized modal and balanced of the continuous controller, each by Tustin).
nlohmann::json uh60_finite_precision(models::Uh60Variant variant, double h = 0.01,
                                     const std::string& solver = default_solver());

/// A case file's loop: its discrete models, or for a continuous case its models discretized at h
/// seconds with the case's methods (case_models_at); the forms are case_controller_forms of the
/// discrete controller, Psi_total with the case's fragility options. InvalidArgument when the case
/// has no controller, h is not positive, or the case is discrete with another sample time.
nlohmann::json case_finite_precision(const CaseFile& c, double h,
                                     const std::string& solver = default_solver());

/// Markdown rendering of finite_precision_report (the table and the notes).
std::string finite_precision_markdown(const nlohmann::json& report);

}  // namespace keel::studies
