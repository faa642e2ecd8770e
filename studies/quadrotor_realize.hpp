// The quadrotor realization table: the hover LQG attitude controller (models/quadrotor_lqg.hpp,
// 3 inputs, 3 outputs, order 6) in its standard realizations and at the optima of the
// realization search, with Psi_total and r_R of the continuous loop and of the sampled loop
// (docs/quadrotor-lqg.md).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "problems/realization_search.hpp"
#include "solvers/registry.hpp"
#include "studies/report.hpp"

namespace keel::studies {

/// The hover LQG attitude loop as a realization search: plant = rotational subsystem at hover
/// (inputs u2..u4, outputs phi, theta, psi), the controller as designed (observer form
/// (A - B K - L C, L, -K, 0)) as the given realization; continuous when sample_time == 0, else
/// plant by ZOH and controller by Tustin at sample_time seconds. InvalidArgument for a negative
/// or non-finite sample time.
RealizationSearch quadrotor_realization_search(double sample_time,
                                               const RealizationSearchOptions& options = {});

/// The LQG controller (continuous) in every standard form keel builds for a MIMO controller, in
/// a fixed order: observer form (given); block controllable companion (T = [B_c, A_c B_c]) and
/// block observable companion (T^-1 = [C_c; C_c A_c]), the MIMO counterparts of the TF forms,
/// present when those Krylov matrices are invertible (controllability / observability indices
/// all 2); modal (unscaled); normalized modal; modal with unit output gains; balanced; ordered
/// real Schur; the Schur/QR sensitivity-balanced start of the continuous loop.
std::vector<ControllerForm> quadrotor_controller_forms();

struct QuadrotorRealizeOptions {
  /// Sample time of the discrete columns (ZOH plant, Tustin controller), s; 0 = continuous only.
  double sample_time = 0.01;
  /// Solvers per objective (names of solvers/registry.hpp). Gradient solvers on the r_R
  /// objective run the epigraph exchange (studies/realize.hpp).
  std::vector<std::string> psi_solvers =
      registered_solvers({"nlopt:lbfgs", "nlopt:slsqp", "ceres:lbfgs", "ipopt"});
  std::vector<std::string> radius_solvers =
      registered_solvers({"nlopt:slsqp", "ipopt", "nlopt:bobyqa"});
  std::vector<std::string> mixed_solvers = registered_solvers({"nlopt:bobyqa"});
  /// Searches on the sampled loop as well (its own optima rows); needs sample_time > 0.
  bool discrete_search = true;
  int random_starts = 0;     ///< RealizationSearchOptions::random_starts
  double tolerance = 1e-10;  ///< realization_solver_options tolerance
};

/// Runs the searches and measures every row. JSON with stable keys:
///   {"case", "sample_time", "controller": {"A","B","C","D","K","L","W","V",
///     "regulator_poles","estimator_poles"},
///    "rows": [{"name", "kind" ("standard" | "optimum"), "psi_total", "real_radius",
///              "psi_total_discrete", "real_radius_discrete", "tf_max_rel_error",
///              "condition", "source"}],
///    "searches": [{"loop" ("continuous" | "discrete"), "objective", "solver", "runs": [...]
///                  (as cli::realize), "best": null | {"start", "psi_total", "real_radius"}}],
///    "certificates": {"continuous", "discrete"?: realization_bounds_json (studies/bounds.hpp)},
///    "skipped_forms": [...], "skipped_starts": [...]}
/// Psi and r_R of every row are recomputed from its own realization and closed loop (no T);
/// discrete values are those of the Tustin discretization of the row's continuous realization
/// (Tustin commutes with similarity, so the discrete search's optimum is the Tustin image of the
/// continuous realization with the same T). tf_max_rel_error: max over 41 log-spaced frequencies
/// in [0.01, 1000] rad/s of ||K_row(jw) - K_given(jw)||_2 / ||K_given(jw)||_2; condition:
/// cond_2 of T relative to the given realization. Optimum rows: the best validated run over
/// the solvers of each objective and loop (each solver's best over the starts, as realize());
/// objective values within 1e-6 of each other count as a tie, won by the lower Psi_total.
/// Certificates: bounds that hold for every realization (docs/references.md section 3b, default
/// measures): min_T Psi_total >= sum_k (|a_p,k| |b_p,k|
/// + |a_c,k^T b_c,k|)^2 and r_R <= 1 / max |real eigenvalue of G_cc(s0)| at s = 0, z = +-1.
nlohmann::json quadrotor_realization_table(const QuadrotorRealizeOptions& options = {});

/// Markdown rendering: the controller, the realization table, the solver runs.
std::string quadrotor_realization_markdown(const nlohmann::json& table);

/// Files of the report (name -> contents): report.md (the Markdown), table.json.
std::map<std::string, std::string> quadrotor_realization_report(
    const QuadrotorRealizeOptions& options = {});

}  // namespace keel::studies
