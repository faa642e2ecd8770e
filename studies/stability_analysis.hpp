// Stability-analysis report (seed section 5; docs/stability-analysis.md): generalized Nyquist
// counts, margins and the circle-criterion sector of a loop, with simulations inside and outside
// the certified sector, for any loop: the UH-60 pitch-hold loop, the quadrotor MIMO LQG loop or
// the loop of a case file.
#pragma once

#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "synthesis/discretize.hpp"
#include "synthesis/state_space.hpp"

namespace keel {
struct CaseFile;  // problems/case_file.hpp
}  // namespace keel

namespace keel::studies {

/// A loop to analyze: plant and controller in keel's convention (u = K y added to the plant
/// input), both continuous or both discrete with one sample time; the simulations' initial state
/// [x_p; x_c]; and how a continuous loop is sampled.
struct StabilityLoop {
  std::string name;
  StateSpace plant, controller;
  Eigen::VectorXd x0;
  Discretization plant_discretization = Discretization::ZeroOrderHold;
  Discretization controller_discretization = Discretization::Tustin;
};

/// "uh60" (radian-consistent plant), "uh60-deg" (tabulated): the continuous pitch loop, x0 theta =
/// 0.1 rad; "quadrotor": the hover LQG loop (3x3), x0 the seed's 0.5 rad / 0.5 rad/s.
/// InvalidArgument for another name.
StabilityLoop builtin_stability_loop(const std::string& name);

/// A case file's loop as it gives the models: continuous (before any discretization, sampled with
/// the case's methods) or discrete; x0: every plant state 0.1, the controller's 0. InvalidArgument
/// without a controller or for a sparse plant above the dense limit.
StabilityLoop case_stability_loop(const CaseFile& c);

struct StabilityAnalysisOptions {
  /// A continuous loop is also analyzed sampled at this period, s (0 = continuous only); must be
  /// 0 for a discrete loop.
  double sample_time = 0.01;
  /// Length of the simulations, s.
  double t_end = 600.0;
};

/// Analysis of the loop (and, for a continuous one, of the sampled loop). JSON with stable keys:
///   {"case", "convention", "loops": [{"loop" ("continuous" | "discrete"), "sample_time",
///     "open_loop_unstable", "open_loop_boundary", "clockwise_encirclements", "winding",
///     "closed_loop_unstable_nyquist", "closed_loop_unstable_eigenvalues", "reliable",
///     "contour_samples", "min_abs_det", "closed_loop_poles",
///     "margins": [{"channel", "gain_increase", "gain_increase_frequency", "gain_decrease",
///                  "gain_decrease_frequency", "phase_deg", "phase_frequency"}],
///     "disk": {"alpha", "frequency", "gain_low", "gain_high", "phase_deg",
///              "return_difference", "return_difference_frequency"},
///     "sector_around_nominal": null | {"e", "lower", "upper", "min_margin", "min_frequency"},
///     "sector_from_zero": null | {"k"},
///     "simulations": [{"name", "inside", "diverged", "final_ratio", "t_end"}]}]}
/// gain_* null = infinite / none. Simulations: phi(v) = v (1 + 0.95 e cos(v / 0.01)) and a
/// switching gain 1 +- 0.95 e (inside the certified sector); constant gains 1.02 x gain_increase
/// and 0.98 x gain_decrease (outside; SISO loops with finite margins only), from loop.x0.
/// InvalidArgument for a negative sample time, one given for a discrete loop, t_end out of
/// (0, 1e5] or an x0 of the wrong size.
nlohmann::json stability_analysis(const StabilityLoop& loop,
                                  const StabilityAnalysisOptions& options = {});

/// Markdown rendering of stability_analysis's JSON.
std::string stability_analysis_markdown(const nlohmann::json& analysis);

/// Files of the report (name -> contents): report.md, analysis.json, nyquist.csv (w, eigenloci
/// of L(jw) for w > 0 as re/im pairs, det(I + L)), circle.csv (boundary of the disk D(k1, k2) of
/// the certified sector), simulation.csv (t and the state norm of every run), and the PNGs
/// nyquist.png (eigenloci with the critical point -1), det.png (det(I + L) with radius
/// compressed r -> r/(1 + r), origin = critical point), circle.png (Nyquist plot of L and the
/// disk), simulation.png. All of the loop itself (the continuous one when it is sampled too).
std::map<std::string, std::string> stability_analysis_report(
    const StabilityLoop& loop, const StabilityAnalysisOptions& options = {});

}  // namespace keel::studies
