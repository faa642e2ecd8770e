// `keel delay`: a computational delay of d samples in a sampled-data loop (the seed's "time delay
// compensation"; the UH-60 pitch-hold loop or a case file's): delay margins, the effect of d on
// the closed-loop poles, Psi_total and r_R of every realization, and the observer-based
// predictor that compensates it, with before/after step responses.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solvers/registry.hpp"
#include "studies/implementation_responses.hpp"
#include "synthesis/state_space.hpp"

namespace keel {
struct CaseFile;  // problems/case_file.hpp
}  // namespace keel

namespace keel::studies {

/// A loop for the delay study: the plant (D = 0), continuous (sampled by ZOH at h; fractional
/// delays) or discrete at h (integer delays only), the delay sitting between the controller
/// output and the plant input; the continuous controller when there is one (the exact continuous
/// margin of a SISO loop); and discrete realizations at h of the controller: forms.front() is the
/// one the study delays and compensates, forms.back() the min-Psi optimum of the undelayed loop.
struct DelayLoop {
  std::string name;
  StateSpace plant;
  std::optional<StateSpace> continuous_controller;
  std::vector<NamedRealization> forms;
};

/// The UH-60 loop at h seconds: the discrete TF, modal, normalized modal and balanced forms
/// (Tustin) and the min-Psi optimum (`solver`), TF first.
DelayLoop uh60_delay_loop(double h, const std::string& solver = default_solver());

/// A case file's loop at h seconds (case_models_at): its plant as the file gives it (continuous;
/// or discrete at h, then without a continuous controller), the case_controller_forms of the
/// controller at h ("given" first) and the min-Psi optimum of the undelayed loop. InvalidArgument
/// for a case without a controller, a discrete case at another h or a plant above the dense
/// limit.
DelayLoop case_delay_loop(const CaseFile& c, double h,
                          const std::string& solver = default_solver());

struct DelayReportOptions {
  double sample_time = 0.01;  ///< h, s (plant by ZOH; the loop's realizations are at h)
  /// Delays (samples) of the effect table; empty = 0, 1, ..., integer margin + 1.
  std::vector<int> delays;
  /// Delays (samples) to compensate; empty = {max(1, margin / 2), margin + 1}: one that the
  /// plain loop survives with degraded damping, and the first that destabilizes it.
  std::vector<int> compensate;
  double step = 0.1;            ///< reference step on every plant output (UH-60: pitch, rad)
  double step_duration = 20.0;  ///< s
  /// Kalman predictor weights: process noise W = process_noise B B^T at the plant input,
  /// measurement noise V = 1 (rad^2).
  double process_noise = 1.0;
  std::string solver = default_solver();  ///< the min-Psi searches (d = 0, each delayed loop)
};

/// The analysis as JSON with stable keys:
///   {"case", "sample_time", "controller" (the delayed realization's name), "channels",
///    "continuous": {"delay", "frequency", "phase_deg"}   (exact, e^{-s tau}; null with a
///                  "note" for a MIMO loop or without a continuous controller),
///    "sampled": {"delay", "delay_samples", "integer_margin", "critical_eigenvalue": [re, im],
///                "critical_frequency", "phase_estimate_samples"},
///    "delays": [{"d", "spectral_radius", "min_damping", "stable",
///                "step": {"rise_time", "settling_time", "overshoot_percent", "mae_vs_ideal",
///                         "diverged"},
///                "realizations": [{"name", "psi_total", "real_radius"}]}],
///    "compensation": {"observer_poles", "process_noise",
///                     "cases": [{"d",
///                                "uncompensated": {"spectral_radius", "min_damping", "step"},
///                                "compensated": {"order", "spectral_radius", "min_damping",
///                                  "extra_delay_margin", "extra_delay_margin_samples",
///                                  "zero_cluster_radius", "real_radius",
///                                  "real_radius_optimal_realization",
///                                  "psi_total" (null: defective eigenvalue 0), "step",
///                                  "mae_vs_ideal_delayed"}}]},
///    "scan": {"delay_samples": [...], "spectral_radius": [...]}}
/// Realizations: the loop's forms (for the UH-60 the discrete TF, modal, normalized modal and
/// balanced forms and the min-Psi optimum of the undelayed loop), and the min-Psi optimum
/// re-searched on each delayed loop (stable d only). min_damping: smallest -Re(s)/|s|, s =
/// log(z)/h, over the poles with |z| >= 0.5; zero_cluster_radius: the largest of the 2d smallest
/// |z| (the computed defective zeros). "compensated" is the predictor around forms.front();
/// real_radius_optimal_realization the same predictor around the d = 0 optimum. Steps: the
/// reference on every output, figures of the first output; the Kalman measurement noise V = I.
/// phase_estimate_samples is null for MIMO loops. InvalidArgument for h <= 0 or not the
/// realizations' sample time, negative delays, step_duration <= 0, an unknown solver or a plant
/// with D != 0 or discrete at another h. A discrete plant: "continuous" and the fractional
/// "sampled" fields are null (with a note), the integer margin is scanned up to 1000 samples,
/// extra_delay_margin_samples is an integer count.
nlohmann::json delay_report(const DelayLoop& loop, const DelayReportOptions& options);

/// The checks of delay_report's options alone, before any loop is built or searched: h, the
/// delays, step_duration in (0, 1e4] s and within the simulation bound (step_duration / h
/// samples, synthesis/simulation.hpp), the process noise and the solver name. InvalidArgument,
/// one line naming the option, otherwise.
void check_delay_options(const DelayReportOptions& options);

/// `options` with step_duration lengthened to step_run_length of the loop (ten time constants of
/// its slowest closed-loop pole; at least the given duration), as `keel delay FILE` runs a case.
DelayReportOptions with_step_run_for(const DelayLoop& loop, DelayReportOptions options);

/// delay_report of uh60_delay_loop(options.sample_time, options.solver).
nlohmann::json delay_report(const DelayReportOptions& options = {});

/// Markdown rendering of delay_report's JSON.
std::string delay_report_markdown(const nlohmann::json& report);

/// Report files: report.md, report.json, step.csv (t and the pitch of the ideal loop and of the
/// uncompensated and compensated loops per compensated d), radius.csv (the scan), effect.csv
/// (d, spectral radius, Psi_total and r_R per realization), plots.gp and step.png, radius.png,
/// fragility.png (gnuplot).
std::map<std::string, std::string> delay_report_files(const DelayLoop& loop,
                                                      const DelayReportOptions& options);

/// delay_report_files of uh60_delay_loop(options.sample_time, options.solver).
std::map<std::string, std::string> delay_report_files(const DelayReportOptions& options = {});

}  // namespace keel::studies
