// Open- and closed-loop responses of implemented (quantized) controller realizations (seed
// sections 4.1-4.2): each discrete realization in fixed point (word length W, per-group
// coefficient formats, l-infinity signal scaling, rounding, saturation) and in floating point
// with p mantissa bits, against the exact double-precision response of the same realization;
// for the UH-60 loop or any case file's.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solvers/registry.hpp"
#include "synthesis/state_space.hpp"

namespace keel {
struct CaseFile;  // problems/case_file.hpp
}  // namespace keel

namespace keel::studies {

/// A named discrete controller realization.
struct NamedRealization {
  std::string name;
  StateSpace controller;
};

/// The UH-60 pitch-hold controller's standard forms as discrete realizations (Tustin at h s of
/// the uh60_controller_forms() entries, by name): TF (controllable companion), modal (unscaled),
/// normalized modal, balanced; named by the full form names.
std::vector<NamedRealization> uh60_discrete_standard_forms(double h);

/// The UH-60 pitch-hold controller as the discrete realizations of the issue-6 tables (Tustin at
/// h s of each continuous form): TF (controllable companion), modal (unscaled), normalized
/// modal, balanced, and the min-Psi optimum of the discrete loop (best_realization() with
/// `solver` over all starts; NumericalError if no run is accepted).
std::vector<NamedRealization> uh60_implementation_forms(
    double h, const std::string& solver = default_solver());

struct ImplementationResponseOptions {
  std::vector<int> word_lengths{10, 12, 16};  ///< fixed-point W (bits, sign included)
  std::vector<int> mantissa_bits{8, 12, 16};  ///< floating-point p (stored fraction bits)
  double chirp_f0 = 0.1,
         chirp_f1 =
             10.0;  ///< Hz, linear chirp; the studies cap f1 at 0.8 x Nyquist and f0 at f1 / 2
  double chirp_duration = 10.0;  ///< s
  long random_samples = 1000;    ///< uniform random excitation
  unsigned seed = 1;
  /// Amplitude of the open-loop excitations (every controller input; rad of pitch error for the
  /// UH-60).
  double amplitude = 0.1;
  double step = 0.1;            ///< closed-loop reference step on every plant output (UH-60: rad)
  double step_duration = 20.0;  ///< s (the ideal loop settles to 2% in 9.6 s)
  int substeps = 10;  ///< plant output points per sample period (continuous plants; a discrete one
                      ///< has its samples)
};

/// Checks, before any work, that the runs of `o` at the sample time h seconds fit the simulation
/// bound (synthesis/simulation.hpp, kMaxSimulationPoints): the chirp (chirp_duration / h
/// samples), the random excitation (random_samples) and the step run (step_duration / h samples,
/// times o.substeps points for a continuous plant). InvalidArgument, one line naming the run,
/// its length, the bound and the option to change, otherwise.
void check_response_runs(const ImplementationResponseOptions& o, double h, bool continuous_plant);

/// For every realization x implementation (fixed W, float p): the open-loop mean absolute error
/// of the controller output against the exact double-precision realization for the chirp (the
/// same on every controller input) and the random input (independent per input); whether the
/// quantized closed loop is stable (eigenvalues); the closed-loop response to a reference step on
/// every plant output with its MAE against the ideal loop, and the rise time, 2% settling time and
/// overshoot of the first output; and saturation events (fixed point) during the step run.
/// `plant` is continuous (the sampled-data loop is simulated exactly between samples) or discrete
/// at the realizations' sample time (stepped at the samples), strictly proper; every realization
/// is discrete with one sample time and the plant's sizes. JSON: {"sample_time", "plant"
/// ("continuous" | "discrete"), "channels" (plant outputs), "steady_state" (the first output's,
/// which the step metrics measure against), "options", "rows": [{"form",
/// "implementation", "bits", "mae_chirp", "mae_random", "stable", "mae_step", "rise_time",
/// "settling_time", "overshoot_percent", "saturations"}], "ideal": {"rise_time",
/// "settling_time", "overshoot_percent"}}; non-finite values are null.
nlohmann::json implementation_responses(const StateSpace& plant,
                                        const std::vector<NamedRealization>& forms,
                                        const ImplementationResponseOptions& options = {});

/// case_controller_forms (studies/case_run.hpp) of a controller as named realizations: given,
/// modal, normalized modal, Schur and balanced, those that exist.
std::vector<NamedRealization> case_named_realizations(const StateSpace& controller);

/// A case file's loop at sample time h seconds: the plant as the case gives it (continuous, or
/// discrete at h) and the case_controller_forms of the controller at h (case_models_at), each
/// form named as there; the default options with the chirp's end frequency lowered to 80% of the
/// Nyquist frequency where 10 Hz is above it, and the step run step_run_length (from 20 s).
/// InvalidArgument for a case without a controller or with a plant above the dense limit.
struct CaseResponsesLoop {
  StateSpace plant;
  std::vector<NamedRealization> forms;
  ImplementationResponseOptions options;
};
CaseResponsesLoop case_responses_loop(const CaseFile& c, double h);

/// The first output's steady state for the constant reference `step` on every output of the
/// discrete loop (plant_d, the controller k; u = k(y - r)), from a linear solve: the value the
/// step metrics measure against. The reference itself when the loop tracks it (integral action,
/// to 1e-12), and `step` when the loop has no unique steady state.
double first_output_steady_state(const StateSpace& plant_d, const StateSpace& k, double step);

/// A step run long enough for the slowest closed-loop pole of the discrete loop (plant_d, k) to
/// decay ten time constants (spectral radius rho: -10 h / ln rho seconds), at least `at_least`
/// and at most 10^4 s and at most the simulation bound (kMaxSimulationPoints /
/// points_per_sample - 1 samples of h, unless `at_least` is longer: check_response_runs refuses
/// that); `at_least` for a loop that is not stable.
double step_run_length(const StateSpace& plant_d, const StateSpace& k, double at_least,
                       long points_per_sample = 1);

/// Markdown tables (open loop, closed loop) of implementation_responses.
std::string implementation_responses_markdown(const nlohmann::json& report);

/// Report files: responses.md (tables and plots), responses.json, responses.csv, chirp.csv and
/// step.csv (the responses of every form at the smallest fixed-point word length next to the
/// exact one; first controller input and output, first plant output), plots.gp, chirp.png,
/// chirp_error.png, step.png (gnuplot).
std::map<std::string, std::string> implementation_responses_report(
    const StateSpace& plant, const std::vector<NamedRealization>& forms,
    const ImplementationResponseOptions& options = {});

}  // namespace keel::studies
