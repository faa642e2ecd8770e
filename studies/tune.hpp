// `keel quadrotor tune`: LQR weight tuning (problems/lqr_tuning.hpp) of the quadrotor attitude
// loop at hover, solved by every registered backend, with the tuned Q, R, K and the improvement.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solvers/multistart.hpp"
#include "solvers/solver.hpp"

#include "problems/lqr_tuning.hpp"

namespace keel::studies {

/// The tuning problem for the quadrotor rotational subsystem at hover: nominal weights
/// default_attitude_q/r, x0 = the seed initial condition's rotational part (0.5 rad, 0.5 rad/s).
LqrWeightTuning quadrotor_lqr_tuning(const LqrTuningOptions& options);

/// Solves `problem` with each solver in `solvers` (registry names) from every start; solvers
/// that cannot take the problem are listed as refused with the reason. A run is accepted when it
/// converged and the independent recomputation of its design (psi_total, real_stability_radius
/// with default options, the Lyapunov cost) meets both constraints to 1e-6 and reproduces the
/// reported objective to 1e-6 relative. JSON (stable keys):
///   {"case", "objective", "sigma_min", "cost_margin", "log_range",
///    "nominal": design, "runs": [{"solver", "start", "status", "message", "objective_start",
///    "objective", "abscissa", "cost_ratio", "max_violation", "iterations",
///    "objective_evaluations", "gradient_evaluations", "wall_time_s", "accepted",
///    "improvement"}],
///    "best": null | {"solver", "start", "improvement", "design": design}}
/// with design = {"q", "r", "K" (rows), "eigenvalues" ([re, im]), "psi_total", "real_radius",
/// "spectral_abscissa", "cost", "cost_ratio"}. improvement = Psi_0 / Psi (objective psi) or
/// r_R / r_R0 (objective rs) of the run's point. `progress` (may be empty) gets a line per run.
nlohmann::json lqr_tuning_report(const std::string& case_name, const LqrWeightTuning& problem,
                                 const std::vector<std::string>& solvers,
                                 const std::function<void(const std::string&)>& progress);

/// Solver options of the tuning runs: tolerance 1e-8, 2000 iterations, 20 s, and the backend
/// options the solver recommends for the problem (solvers/registry.hpp; NLopt: initial step 0.5
/// in log weight, LqrWeightTuning::initial_step).
SolverOptions lqr_tuning_solver_options(const std::string& solver, const LqrWeightTuning& problem);

/// The independent check of a returned point used by lqr_tuning_report: the recomputed design
/// meets both constraints to 1e-6 and reproduces the objective to 1e-6 relative; "" when it
/// does, else the reason.
ResultValidator lqr_tuning_validator(const LqrWeightTuning& problem);

/// Markdown rendering (solver table, nominal vs tuned design).
std::string lqr_tuning_markdown(const nlohmann::json& report);
/// CSV of the runs.
std::string lqr_tuning_csv(const nlohmann::json& report);

}  // namespace keel::studies
