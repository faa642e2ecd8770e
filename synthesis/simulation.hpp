// Time-domain harness for implemented controllers (seed sections 4.1-4.2): excitation
// signals, the exact double-precision response of a discrete state-space model, the response of
// any implementation given as a step function (a quantized fixed- or floating-point controller),
// errors between them, and the sampled-data loop of a continuous plant under a discrete
// controller with zero-order hold, exact between samples.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "synthesis/eigen.hpp"

#include "synthesis/state_space.hpp"

namespace keel {

/// The largest number of points keel simulates in one run (an excitation signal, a step run, a
/// nonlinear-loop run): samples times the points per sample. A run stores or steps at most this
/// many points, so the time and memory of every study are bounded from its inputs before it
/// starts (docs/hardening.md, "Bounded work"; the longest accepted keel simulate of the UH-60
/// loop peaked at 0.29 GB).
inline constexpr long kMaxSimulationPoints = 500000;

/// The number of samples floor(duration / h + 1e-9) + 1 of a run of `duration` seconds at the
/// period h seconds, checked before any work: InvalidArgument, one line, unless duration and h are
/// finite and > 0 and samples x points_per_sample <= kMaxSimulationPoints. The message starts
/// with `run` (which run, and the input field that sets it), gives the count and the bound, and
/// ends with `remedy` (which option to change), e.g. "--h: the 20 s step run at h = 1e-05 s is
/// 2000001 samples (duration / h), above the bound of 500000 points per run; give ...".
long simulation_samples(double duration, double h, const std::string& run,
                        const std::string& remedy, long points_per_sample = 1);

/// The remedy of simulation_samples for a run whose length is fixed and whose period comes from
/// the sample time: "use a sample time (--h, or the case file's sample_time) of at least X s",
/// X the smallest period at which `duration` s of runs fit the bound.
std::string sample_time_remedy(double duration, long points_per_sample = 1);

/// One step of a discrete controller implementation: controller input y[k] (size p) -> output
/// u[k] (size m); the implementation keeps its own state and advances it.
using DiscreteControllerStep = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;

/// Linear chirp a sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T))) sampled at t = k h, k = 0..N-1 with
/// N = floor(T / h) + 1: the instantaneous frequency sweeps f0 -> f1 Hz over T seconds.
/// InvalidArgument unless 0 < f0 <= f1, T > 0, h > 0, and f1 below the Nyquist frequency 1/(2h).
Eigen::RowVectorXd linear_chirp(double f0_hz, double f1_hz, double duration, double h,
                                double amplitude = 1.0);

/// Seeded uniform random excitation in [-amplitude, amplitude], `channels` x `samples`
/// (std::mt19937 with `seed`; the same seed gives the same signal on every platform).
Eigen::MatrixXd random_excitation(Eigen::Index channels, Eigen::Index samples, unsigned seed,
                                  double amplitude = 1.0);

/// Response of a discrete model from x[0] = 0 in double precision: inputs are columns (p x N),
/// returns the outputs (m x N), y[k] = C x[k] + D u[k], x[k+1] = A x[k] + B u[k]. InvalidArgument
/// for a continuous model or a wrong number of input rows.
Eigen::MatrixXd simulate_discrete(const StateSpace& sys, const Eigen::MatrixXd& inputs);

/// The same with an implementation: column k of the result is step(inputs.col(k)).
Eigen::MatrixXd simulate_steps(const DiscreteControllerStep& step, const Eigen::MatrixXd& inputs);

/// An exact double-precision step function of a discrete model (the reference implementation).
DiscreteControllerStep exact_step(const StateSpace& discrete_controller);

/// Mean over all entries of |a - b| (same shapes; InvalidArgument otherwise).
double mean_absolute_error(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

/// Sampled-data loop: continuous plant (x' = A x + B u, y = C x, D = 0), sampler and
/// zero-order hold with period h, controller input e[k] = y(k h) - r[k] (so a negative-feedback
/// controller in keel's convention tracks r), u[k] held over [k h + tau, (k + 1) h + tau) where
/// tau >= 0 is an input delay (u = 0 before the first output arrives). A discrete plant (x[k+1] =
/// A x[k] + B u[k - d], sample time h) is the same loop at its samples: substeps = 1 and tau = d h.
struct SampledLoopOptions {
  double h = 0.01;           ///< sample period, s
  int substeps = 10;         ///< output points per period (the plant is exact between samples)
  Eigen::VectorXd x0;        ///< plant initial state (empty = 0)
  double input_delay = 0.0;  ///< tau, s (any value >= 0; the plant stays exact across switches)
  /// The controller gets [y(k h); r[k]] (2p inputs: a two-degree-of-freedom controller such as
  /// delay_predictor's compensator) instead of y(k h) - r[k].
  bool reference_input = false;
};
struct SampledLoopResponse {
  std::vector<double> t;      ///< s, substeps points per period, from 0
  Eigen::MatrixXd y;          ///< plant outputs at t (p x t.size())
  Eigen::MatrixXd u;          ///< plant inputs at t (m x t.size()): the held, delayed outputs
  Eigen::MatrixXd y_samples;  ///< y at the sampling instants k h (p x N)
};
/// Runs the loop for the N samples of `reference` (p x N). Between samples the plant is advanced
/// with the ZOH discretization at h / substeps (split where a delayed input switches), which is
/// exact for the held input. InvalidArgument for plant D != 0, mismatched sizes, h <= 0,
/// substeps < 1, a negative / non-finite input delay, or a discrete plant with another sample
/// time, substeps != 1 or a delay that is not a whole number of samples.
SampledLoopResponse simulate_sampled_loop(const StateSpace& plant,
                                          const DiscreteControllerStep& controller,
                                          const Eigen::MatrixXd& reference,
                                          const SampledLoopOptions& options = {});

/// Step-response figures of a scalar signal y(t) tending to `final_value` (nonzero):
/// rise time 10% -> 90% of the final value (first crossings), settling time (last time
/// |y - final| > band * |final|), overshoot 100 (max y / final - 1) % (0 if none). Times are
/// linearly interpolated between samples; NaN when a level is never reached.
struct StepMetrics {
  double rise_time = 0.0;      ///< s
  double settling_time = 0.0;  ///< s
  double overshoot_percent = 0.0;
};
StepMetrics step_metrics(const std::vector<double>& t, const Eigen::RowVectorXd& y,
                         double final_value, double band = 0.02);

}  // namespace keel
