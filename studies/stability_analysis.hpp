// Stability-analysis report (seed section 5; docs/stability-analysis.md): generalized Nyquist
// counts, margins and the circle-criterion sector of a loop, with simulations inside and outside
// the certified sector, for the UH-60 pitch-hold loop (default) or the quadrotor MIMO LQG loop.
#pragma once

#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace keel::studies {

struct StabilityAnalysisOptions {
  /// "uh60" (radian-consistent plant), "uh60-deg" (tabulated) or "quadrotor" (hover LQG, 3x3).
  std::string case_name = "uh60";
  /// The sampled loop too (ZOH plant, Tustin controller) at this period, s; 0 = continuous only.
  double sample_time = 0.01;
  /// Length of the simulations, s.
  double t_end = 600.0;
};

/// Analysis of the continuous loop (and the sampled one). JSON with stable keys:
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
/// and 0.98 x gain_decrease (outside; SISO loops with finite margins only). Initial state: UH-60
/// theta = 0.1 rad; quadrotor the seed's 0.5 rad / 0.5 rad/s; controller state 0.
/// InvalidArgument for an unknown case, a negative sample time or t_end out of (0, 1e5].
nlohmann::json stability_analysis(const StabilityAnalysisOptions& options = {});

/// Markdown rendering of stability_analysis's JSON.
std::string stability_analysis_markdown(const nlohmann::json& analysis);

/// Files of the report (name -> contents): report.md, analysis.json, nyquist.csv (w, eigenloci
/// of L(jw) for w > 0 as re/im pairs, det(I + L)), circle.csv (boundary of the disk D(k1, k2) of
/// the certified sector), simulation.csv (t and the state norm of every run), and the PNGs
/// nyquist.png (eigenloci with the critical point -1), det.png (det(I + L) with radius
/// compressed r -> r/(1 + r), origin = critical point), circle.png (Nyquist plot of L and the
/// disk), simulation.png. All of the continuous loop.
std::map<std::string, std::string> stability_analysis_report(
    const StabilityAnalysisOptions& options = {});

}  // namespace keel::studies
