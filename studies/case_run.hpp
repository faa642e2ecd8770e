// `keel analyze FILE` and `keel realize FILE`: the analysis and realization tasks of a case file
// (problems/case_file.hpp, docs/case-format.md) on the loop it defines.
#pragma once

#include <functional>
#include <optional>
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

/// The forms of the analyze table: case_controller_forms, with "adjoint (given transposed)"
/// (A^T, C^T, B^T, D: the same transfer function for a single-input single-output controller;
/// the observable companion form when the given one is the controllable companion of a transfer
/// function) after "given", and "modal, unit output gains" (each state's column of C_c scaled to
/// unit 2-norm) after "normalized modal". Forms that do not apply are named in `skipped`.
std::vector<ControllerForm> analyze_controller_forms(const StateSpace& controller,
                                                     std::vector<std::string>* skipped = nullptr);

/// The cap on sparse plants is problems/case_file.hpp's max_sparse_states() (the parser refuses a
/// larger plant as soon as it reads plant.states).

/// The work check of `command` ("analyze" or "realize") on a case with a sparse_state_space plant,
/// before any work: InvalidArgument, one line with the size, the cap, the measured costs and how
/// to raise the cap, for a plant above max_sparse_states(). Returns "" for a dense plant or one
/// of at most 10^5 states, else a line for the user with the measured costs of keel analyze at
/// 10^5 and 10^6 states (no estimate is printed: the cost is not linear enough in the order to
/// extrapolate within a factor 2).
std::string sparse_work_check(const CaseFile& c, const std::string& command);

/// Options of analyze_case.
struct AnalyzeOptions {
  /// For a case whose models are continuous and that gives no sample_time: also analyze the loop
  /// sampled at this many seconds (plant and controller discretized with the case's methods,
  /// case_models_at); 0 = the continuous loop only. A case with a sample_time is analyzed at it
  /// (the continuous models too when the file gave them continuous) and then this must be 0 or
  /// equal it; a sparse_state_space plant is analyzed as given only (this must be 0).
  double sample_time = 0.0;
};

/// The options of `keel analyze` for a case and the user's sample time `h` (absent: not given;
/// `option` is the caller's name for it): a sparse plant as given (a given h is refused), else
/// study_sample_time with the default 0.01 s, which must be > 0. InvalidArgument naming `option`.
AnalyzeOptions analyze_options(const CaseFile& c, std::optional<double> h,
                               const std::string& option);

/// Fragility table of the case (the "analyze" task), per loop and per analyze_controller_forms
/// realization (case_controller_forms for a sparse plant: each form costs a sampling of the large
/// loop). Loops: the case's models as given (continuous or discrete), and the sampled
/// loop of AnalyzeOptions::sample_time or of the file's sample_time when the models are
/// continuous. JSON with stable keys:
///   {"case", "source", "description", "plant_order", "controller_order",
///    "options": {"perturbation", "sensitivity_of", "parameter_weighting",
///                "eigenvalue_weighting", "summary"},
///    "loops": [{"loop": "continuous"|"discrete", "sample_time", "discretization" (null for the
///               models as given, else {"plant", "controller"} methods), "closed_loop_poles",
///               "closed_loop_stable", "stability": {"verdict", "reason"}, "sparse" (sparse
///               plants only), "bounds",
///               "forms": [{"name", "psi_total", "psi_total_skip_trivial", "real_radius",
///                          "real_radius_frequency", "real_radius_certified", "real_radius_note",
///                          "complex_radius", "complex_radius_certified", "complex_radius_note",
///                          "fwl_mu", "fwl_bits", "fwl_note", "psi_certified_gap",
///                          "real_radius_certified_ratio"}]}],
///    "skipped_forms": [...], "published": null | {"source", "figures": [{"name", "psi_total",
///    "real_radius"}]}}
/// psi_total with the case's fragility options, psi_total_skip_trivial the same with
/// parameter_weighting skip_trivial; radii of the whole X; fwl_mu / fwl_bits the first-order
/// max-norm margin and its word length (fwl_stability_measure, case's options; null with
/// fwl_note saying why when there is none). Null where undefined. "stability" is the proved
/// verdict (assess_stability, or the sparse spectrum's verdict): "stable", "unstable" or "not
/// established"; closed_loop_stable is true only for "stable". Where it is "not established"
/// the radii are null and their notes say why; a radius that the level-set certificate did not
/// cover has certified = false and the reason in its note. "published" repeats the case file's
/// figures. InvalidArgument when the case has no controller, the sample time does not apply or
/// the sparse plant is above the cap (sparse_work_check).
nlohmann::json analyze_case(const CaseFile& c, const AnalyzeOptions& options = {});

/// Markdown rendering of analyze_case (also what `keel analyze` prints).
std::string analyze_case_markdown(const nlohmann::json& analysis);

/// Every realize task of the case: for each objective x solver, realize() (studies/realize.hpp)
/// from all starts of the search, with the case's forms as the standard forms. JSON:
///   {"case", "source", "stability": {"verdict", "reason"}, "runs": [<realize() JSON> +
///    {"task": k}]}: the search runs on a loop whose stability is proved or, for a sparse loop
///    above the dense certificate limit, not established (RealizationSearch::stability).
/// `progress` (may be empty) gets one line per objective x solver.
/// InvalidArgument when the case has no realize task or its sparse plant is above the cap
/// (sparse_work_check).
nlohmann::json realize_case(const CaseFile& c,
                            const std::function<void(const std::string&)>& progress = {});

/// Plain-text summary of realize_case: per run the best Psi_total / r_R and the gain over the
/// best standard form.
std::string realize_case_text(const nlohmann::json& report);

}  // namespace keel::studies
