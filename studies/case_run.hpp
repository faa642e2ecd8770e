// `keel analyze FILE` and `keel realize FILE`: the analysis and realization tasks of a case file
// (problems/case_file.hpp, docs/case-format.md) on the loop it defines.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "problems/case_file.hpp"
#include "studies/report.hpp"

namespace keel::studies {

/// Standard realizations of any controller, in a fixed order: "given" (as in the file), "modal"
/// (real Jordan), "normalized modal", "Schur" and "balanced" (stable controllers only). A form
/// whose construction fails (e.g. a defective or unstable controller for the balanced form) is
/// left out; its name and the reason are appended to `skipped` when given. A static controller
/// (order 0) has only "given".
std::vector<ControllerForm> case_controller_forms(const StateSpace& controller,
                                                  std::vector<std::string>* skipped = nullptr);

/// Fragility table of the case's loop (the "analyze" task). JSON with stable keys:
///   {"case", "source", "description", "sample_time", "plant_order", "controller_order",
///    "closed_loop_poles", "closed_loop_stable", "stability": {"verdict", "reason"},
///    "forms": [{"name", "psi_total", "real_radius", "real_radius_frequency",
///               "real_radius_certified", "real_radius_note", "complex_radius",
///               "complex_radius_certified", "complex_radius_note", ...}],
///    "skipped_forms": [...]}
/// psi_total with the case's fragility options; radii of the whole X; null where undefined.
/// "stability" is the proved verdict (assess_stability, or the sparse spectrum's verdict):
/// "stable", "unstable" or "not established"; closed_loop_stable is true only for "stable".
/// Where it is "not established" the radii are null and their notes say why; a radius that the
/// level-set certificate did not cover has certified = false and the reason in its note.
/// InvalidArgument when the case has no controller.
nlohmann::json analyze_case(const CaseFile& c);

/// Markdown rendering of analyze_case.
std::string analyze_case_markdown(const nlohmann::json& analysis);

/// Every realize task of the case: for each objective x solver, realize() (studies/realize.hpp)
/// from all starts of the search, with the case's forms as the standard forms. JSON:
///   {"case", "source", "stability": {"verdict", "reason"}, "runs": [<realize() JSON> +
///    {"task": k}]}: the search runs on a loop whose stability is proved or, for a sparse loop
///    above the dense certificate limit, not established (RealizationSearch::stability).
/// `progress` (may be empty) gets one line per objective x solver.
/// InvalidArgument when the case has no realize task.
nlohmann::json realize_case(const CaseFile& c,
                            const std::function<void(const std::string&)>& progress = {});

/// Plain-text summary of realize_case: per run the best Psi_total / r_R and the gain over the
/// best standard form.
std::string realize_case_text(const nlohmann::json& report);

}  // namespace keel::studies
