// `keel realize` and `keel bench`: the realization search on a built-in case with a chosen
// solver and several starts, and the comparison of every solver x objective x start.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/report.hpp"
#include "models/uh60.hpp"
#include "problems/realization_search.hpp"
#include "solvers/solver.hpp"

namespace keel::cli {

/// The UH-60 pitch-hold loop as a realization search: plant `variant`, the TF-form (controllable
/// companion) controller as the given realization; continuous when sample_time == 0, else
/// plant by ZOH and controller by Tustin at sample_time seconds.
RealizationSearch uh60_realization_search(models::Uh60Variant variant, double sample_time,
                                          const RealizationSearchOptions& options);

/// Solver options used by realize and bench: `tolerance`, and for NLopt backends an initial
/// step of 0.1 (the variables are relative to the Schur/QR transform).
SolverOptions realization_solver_options(const std::string& solver, double tolerance);

/// Runs `solver` from every start of `search` (multi_start with validate_realization) and
/// reports, as JSON with stable keys:
///   {"case", "objective", "solver", "given": {"psi_total", "real_radius"},
///    "standard_forms": [{"name", "psi_total", "real_radius"}],
///    "runs": [{"start", "psi_start", "status", "raw_status", "message", "objective_start",
///    "objective",
///              "psi_total", "real_radius", "iterations", "objective_evaluations",
///              "gradient_evaluations", "wall_time_s", "accepted"}],
///    "best": null | {"start", "psi_total", "real_radius", "T", "A", "B", "C", "D",
///                    "validation": {"condition", "eigenvalue_error",
///                                   "frequency_response_error"},
///                    "psi_gain_over_best_standard", "real_radius_gain_over_best_standard"}}
/// Standard forms: those of uh60_controller_forms() (same options as the search). Gains are
/// (best standard Psi) / (found Psi) and (found r_R) / (best standard r_R).
nlohmann::json realize(const std::string& case_name, const RealizationSearch& search,
                       const Solver& solver, const SolverOptions& options);
/// realize() with the standard forms given: realizations of the search's controller; continuous
/// ones are discretized by Tustin at the search's sample time when its loop is discrete,
/// discrete ones are used as they are.
nlohmann::json realize(const std::string& case_name, const RealizationSearch& search,
                       const Solver& solver, const SolverOptions& options,
                       const std::vector<ControllerForm>& forms);

/// Terminal rendering of realize().
std::string realize_text(const nlohmann::json& report);

/// `keel bench uh60`: for every objective (psi, rs, mix) x solver x start: status, objective
/// before and after, Psi and r_R after, iterations, evaluations and the median wall time over
/// `repetitions` solves (fewer when one solve takes more than 1 s: "repetitions" says how many).
/// Refused pairs are listed once with the reason. `progress` (may be empty) gets one line per
/// entry. JSON: {"case", "repetitions", "entries": [{"objective", "solver", "start", "status",
/// "message", "objective_start", "objective", "psi_total", "real_radius", "iterations",
/// "objective_evaluations", "gradient_evaluations", "median_time_s", "repetitions",
/// "accepted"}], "standard_forms": [...]}.
nlohmann::json bench_uh60(models::Uh60Variant variant, int repetitions,
                          const std::vector<std::string>& solvers,
                          const std::function<void(const std::string&)>& progress);

/// Markdown and CSV renderings of bench_uh60.
std::string bench_markdown(const nlohmann::json& bench);
std::string bench_csv(const nlohmann::json& bench);

}  // namespace keel::cli
