// `keel realize`: the realization search on a built-in case with a chosen solver and several
// starts; and one benchmark record of a solver from one start (used by benchmarks/bench_suite.hpp).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "models/uh60.hpp"
#include "problems/realization_search.hpp"
#include "solvers/solver.hpp"
#include "studies/report.hpp"

namespace keel {
struct CaseFile;
}

namespace keel::studies {

/// Throws InvalidArgument "<field>: at sample time H s the sampled loop is not stable: its
/// eigenvalue ... (this study searches realizations of a stable loop)" unless the loop of plant
/// and controller is stable clear of its rounding bound (boundary_clearance, the test of
/// RealizationSearch); `field` is the input that set the sample time ("--h").
void require_stable_loop(const StateSpace& plant, const StateSpace& controller,
                         const std::string& field);

/// RealizationSearch(plant, controller, options) for a study of the loop at the sample time the
/// input `field` set ("--h", "<case file>: sample_time"): a loop that is not stable, or not
/// certifiably so (boundary_clearance, the search's own test), is refused with InvalidArgument
/// "<field>: at sample time H s the sampled loop is not stable: its eigenvalue ... (this study
/// searches realizations of a stable loop)" before the search is built.
RealizationSearch sampled_loop_search(const StateSpace& plant, const StateSpace& controller,
                                      const RealizationSearchOptions& options,
                                      const std::string& field);

/// The UH-60 pitch-hold loop as a realization search: plant `variant`, the TF-form (controllable
/// companion) controller as the given realization; continuous when sample_time == 0, else
/// plant by ZOH and controller by Tustin at sample_time seconds. A loop that is not stable at
/// sample_time is refused naming --h (sampled_loop_search).
RealizationSearch uh60_realization_search(models::Uh60Variant variant, double sample_time,
                                          const RealizationSearchOptions& options);

/// Why the registered solver `solver` cannot run `search` (from what the registry says it needs:
/// solvers/registry.hpp), e.g. "needs gradients, which the delta-psi objective does not have";
/// empty when it can. A gradient solver fits the max-r_R search when it supports inequality
/// constraints (it runs the epigraph exchange).
std::string solver_unfit_reason(const std::string& solver, const RealizationSearch& search);

/// Throws InvalidArgument "<option>: <solver> cannot run the <objective> search: <why>; solvers
/// that can: <every registered solver that fits>" when solver_unfit_reason is not empty: before
/// any work, instead of a search whose every start is refused.
void require_fitting_solver(const std::string& solver, const RealizationSearch& search,
                            const std::string& option);

/// For `keel realize FILE` (after --objective / --solver, when given, replaced the file's lists):
/// throws InvalidArgument before the work when a realize task of the dense case `c` asks for an
/// objective that needs a discrete loop of a continuous case ("--objective: objective delta-psi
/// needs a discrete loop, and FILE is continuous ...", or "FILE: run[k].objectives: ..." for the
/// file's own), or when none of a task's solvers can run one of its objectives for want of a
/// gradient ("--solver: none of nlopt:lbfgs (run[1].solvers) can run the delta-psi search: ...;
/// give --solver with one that can: ...", naming --objective, or FILE: run[k].solvers, when that
/// is where the pair came from). A sparse case is left to its search.
void require_fitting_case_solvers(const CaseFile& c, bool objective_given, bool solver_given);

/// Solver options used by realize and bench: `tolerance` and the backend options the solver
/// recommends for the search (solvers/registry.hpp; NLopt: the search's initial_step).
SolverOptions realization_solver_options(const std::string& solver, const RealizationSearch& search,
                                         double tolerance);

/// Runs `solver` from every start of `search` (multi_start with validate_realization) and
/// reports, as JSON with stable keys:
///   {"case", "objective", "solver", "sample_time" (s, 0 = continuous),
///    "given": {"psi_total", "real_radius"},
///    "standard_forms": [{"name", "psi_total", "real_radius"}],
///    "runs": [{"start", "psi_start", "status", "raw_status", "message", "objective_start",
///    "objective",
///              "psi_total", "real_radius", "iterations", "objective_evaluations",
///              "gradient_evaluations", "wall_time_s", "accepted"}],
///    "bounds": {...} (studies/bounds.hpp: Psi_total lower and r_R upper bound over every
///    realization), "best": null | {"start", "psi_total", "real_radius", "T", "A", "B", "C", "D",
///                    "validation": {"condition", "eigenvalue_error",
///                                   "frequency_response_error"},
///                    "psi_gain_over_best_standard", "real_radius_gain_over_best_standard",
///                    "psi_certified_gap", "real_radius_certified_ratio"}}
/// Standard forms: those of uh60_controller_forms() (same options as the search). Gains are
/// (best standard Psi) / (found Psi) and (found r_R) / (best standard r_R); the certified gaps
/// are (found Psi) / bound - 1 and (found r_R) / bound (null where there is no bound).
nlohmann::json realize(const std::string& case_name, const RealizationSearch& search,
                       const Solver& solver, const SolverOptions& options);
/// realize() with the standard forms given: realizations of the search's controller; continuous
/// ones are discretized by Tustin at the search's sample time when its loop is discrete,
/// discrete ones are used as they are.
nlohmann::json realize(const std::string& case_name, const RealizationSearch& search,
                       const Solver& solver, const SolverOptions& options,
                       const std::vector<ControllerForm>& forms);

/// realize() as a typed result: the report and, when a run was accepted, the best realization
/// as data (no JSON round trip for callers that go on with it).
struct RealizeResult {
  nlohmann::json report;           ///< what realize() returns
  std::string best_start;          ///< report["best"]["start"]; empty when no run was accepted
  Eigen::MatrixXd best_T;          ///< the similarity transform of the best run (0 x 0 if none)
  std::optional<StateSpace> best;  ///< (T^-1 A T, T^-1 B, C T, D) at the search's sample time
  double best_psi = 0.0;           ///< Psi_total of the best realization (NaN if undefined)
  double best_real_radius = 0.0;   ///< r_R of the best realization (NaN if undefined)
};
RealizeResult realize_search(const std::string& case_name, const RealizationSearch& search,
                             const Solver& solver, const SolverOptions& options,
                             const std::vector<ControllerForm>& forms);

/// The best accepted realization of realize() on `search` with `solver` (every start, tolerance
/// 1e-10), as a model at the search's sample time. NumericalError naming `label` when no run is
/// accepted.
StateSpace best_realization(const RealizationSearch& search, const std::string& solver,
                            const std::string& label);

/// One benchmark record of `solver` from one `start` of `search` (multi-start with the
/// solver-independent validation; the epigraph exchange for gradient solvers on max r_R), in the
/// record format of benchmarks/bench_report.hpp without "case" and "problem": {"solver", "start",
/// "status", "message", "accepted", "objective_start", "objective", "psi_total", "real_radius",
/// "iterations", "objective_evaluations", "gradient_evaluations", "wall_time_s",
/// "evaluation_time_s", "history"}; the history is empty for the epigraph exchange, whose
/// objective (an auxiliary bound) is not -log r_R at infeasible iterates. A solver that cannot
/// take the problem gives status "refused" with the reason.
nlohmann::json realization_record(const RealizationSearch& search, const Solver& solver,
                                  const StartingPoint& start, const SolverOptions& options);

/// Why a report with "runs" ({"start", "status", "message", ...}) has no accepted run, in one
/// line: "every start refused: <message>" when all runs ended alike, else the count of each
/// status and the first message, e.g. "2 refused, 1 failed (identity: <message>)".
std::string why_no_accepted_run(const nlohmann::json& report);

/// Terminal rendering of realize().
std::string realize_text(const nlohmann::json& report);

}  // namespace keel::studies
