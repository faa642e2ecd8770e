// The multi-objective realization search (docs/fwl.md, "Pareto front"): the trade-off over the
// similarity T of a discrete controller between the closed-loop eigenvalue sensitivity
// Psi_total, the closed-loop L2 sensitivity M_L2 and the roundoff noise gain G, by a sweep of the
// scalarization w_psi log Psi + w_l2 log M_L2 + w_noise log G over a grid of weights
// (RealizationObjective::Weighted, any gradient backend); and every point then checked by
// running it: the smallest stable fixed-point word length, the MAE at one word length W against
// the exact loop (chirp and random input open loop, reference step closed loop), the exact
// stability certificate of the W-bit loop, and the same checks of the point's delta-operator
// implementation. The report says which measure predicts the measured errors best (Spearman rank
// correlations over the points).
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "models/uh60.hpp"
#include "problems/realization_search.hpp"
#include "studies/form_responses.hpp"
#include "studies/implementation_responses.hpp"

namespace keel {
struct CaseFile;  // problems/case_file.hpp
}  // namespace keel

namespace keel::studies {

struct FwlParetoOptions {
  /// The weights (w_psi, w_l2, w_noise) are the points of the simplex grid with step
  /// 1 / grid_steps: (g + 1)(g + 2) / 2 searches (15 for g = 4), the three single measures among
  /// them. 1..20.
  int grid_steps = 4;
  std::string solver = "nlopt:lbfgs";  ///< a gradient backend of the registry
  double tolerance = 1e-10;            ///< solver tolerance
  /// W of the fixed-point checks (bits, sign included; coefficient_formats per group), 2..32.
  int word_length = 16;
  /// Excitations of the MAE checks (word_lengths and mantissa_bits are set by the study).
  ImplementationResponseOptions responses;
  /// Step of the delta-operator implementation (s); 0 = the power of two nearest the sample time,
  /// so that the multiplications by it are shifts.
  double delta = 0.0;
  /// Derivative-free solver of the delta structure's own search (RealizationObjective::DeltaPsi,
  /// min Psi_total of the delta form over T), whose optimum joins the references as
  /// "min delta-form Psi"; "" = not run.
  std::string delta_solver = "nlopt:sbplx";
  /// Psi_total, M_L2 and noise options of every search (objective and weights are set per point;
  /// random_starts etc. as given).
  RealizationSearchOptions search;
  /// Called with a one-line message before each search and check (progress of a long run).
  std::function<void(const std::string&)> progress;
};

/// Fixed-point checks of one implementation of a point at W = word_length: those of
/// check_form_implementation (smallest stable W from 2..32, MAEs at W, the exact certificate,
/// saturations), with the structure's Psi_total.
struct FwlImplementationChecks : FormImplementationCheck {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  /// Psi_total of the structure's coefficients (form_psi_total of the implicit form).
  double psi = nan;
  std::string error;  ///< non-empty when the checks could not be run (then the rest is unset)
};

/// One realization: a point of the sweep (swept) or a reference realization (a standard form).
struct FwlParetoPoint {
  std::string label;
  bool swept = true;
  double w_psi = 0.0, w_l2 = 0.0, w_noise = 0.0;  ///< the weights (swept points)
  bool accepted = false;                 ///< the search converged and its realization was validated
  std::string message;                   ///< why not, when not accepted
  std::string start;                     ///< the start of the best accepted run
  std::optional<StateSpace> controller;  ///< the realization (discrete; empty when not found)
  double psi = FwlImplementationChecks::nan, l2 = FwlImplementationChecks::nan,
         noise = FwlImplementationChecks::nan;
  /// Not dominated in (psi, l2, noise) by any other accepted point (swept or reference).
  bool on_front = false;
  FwlImplementationChecks shift;  ///< the shift-operator state space as it is
  FwlImplementationChecks delta;  ///< its delta-operator form with FwlParetoResult::delta
};

/// Spearman rank correlation of a measure with an outcome over `points` realizations.
struct FwlRankCorrelation {
  std::string measure;  ///< "psi_total", "l2_sensitivity", "noise_gain"
  std::string outcome;  ///< "min_stable_word_length", "mae_chirp", "mae_random", "mae_step"
  double rho = FwlImplementationChecks::nan;  ///< NaN when fewer than 3 points or a constant set
  int points = 0;
  std::string over;  ///< "front" (the non-dominated points) or "all" (every accepted point)
};

struct FwlParetoResult {
  std::string case_name;
  double sample_time = 0.0;  ///< s
  double delta = 0.0;        ///< s
  int word_length = 16;
  std::string solver;
  std::vector<FwlParetoPoint> points;  ///< the swept points, then the references
  /// Of the shift-form checks, one per measure x outcome over the front, then over all accepted
  /// points.
  std::vector<FwlRankCorrelation> correlations;
  /// Per outcome, the measure with the largest rho over the front (over all points when no
  /// front correlation is defined; ties: the first), and the measure with the largest mean rho
  /// over the outcomes ("" when no correlation is defined).
  std::map<std::string, std::string> best_predictor;
  std::string best_overall;
};

/// The study on `plant_d` (discrete, the controller's sample time) closed by `controller` (the
/// realization the searches start from, as RealizationSearch's identity start), with
/// `references` (other realizations of the same controller) checked alongside. Every check runs
/// on the discrete loop, so that both structures are simulated against the same plant.
/// InvalidArgument for a continuous controller or plant_d, mismatched sample times, bad options
/// (naming the field), a solver that is not registered or has no gradient support.
FwlParetoResult fwl_pareto(const std::string& case_name, const StateSpace& plant_d,
                           const StateSpace& controller,
                           const std::vector<NamedRealization>& references,
                           const FwlParetoOptions& options = {});

/// The UH-60 loop at h seconds (plant by ZOH, the TF-form controller by Tustin as `keel realize`,
/// the standard forms as references).
FwlParetoResult uh60_fwl_pareto(models::Uh60Variant variant, double h,
                                FwlParetoOptions options = {});

/// A case file's loop at h seconds (case_models_at: its discrete plant and controller; the
/// controller as given is the start, its other case_named_realizations the references).
FwlParetoResult case_fwl_pareto(const CaseFile& c, double h, FwlParetoOptions options = {});

/// JSON of the result (stable keys as the struct fields; NaN as null).
nlohmann::json fwl_pareto_json(const FwlParetoResult& result);
/// Markdown: the points table (measures, front flag, checks of both structures), the rank
/// correlations and the best predictors.
std::string fwl_pareto_markdown(const FwlParetoResult& result);
/// Report files: pareto.md, pareto.json, pareto.csv (one row per point), front.gp and its
/// front.png (M_L2 and G against Psi_total with the front marked; the smallest stable word
/// length and the step MAE at W of both structures against Psi_total).
std::map<std::string, std::string> fwl_pareto_files(const FwlParetoResult& result);

}  // namespace keel::studies
