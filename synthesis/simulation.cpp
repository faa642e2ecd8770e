#include "synthesis/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>

#include "base/error.hpp"
#include "synthesis/discretize.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// %.3g of v: "2e-05", "1e+06", "20".
std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// Time where the linear interpolant of v between samples i and i + 1 crosses `level`.
double crossing(const std::vector<double>& t, const Eigen::RowVectorXd& v, Index i, double level) {
  const double a = v[i], b = v[i + 1];
  if (a == b) return t[static_cast<std::size_t>(i)];
  const double s = (level - a) / (b - a);
  return t[static_cast<std::size_t>(i)] +
         s * (t[static_cast<std::size_t>(i + 1)] - t[static_cast<std::size_t>(i)]);
}

}  // namespace

long simulation_samples(double duration, double h, const std::string& run,
                        const std::string& remedy, long points_per_sample) {
  if (!(duration > 0.0) || !std::isfinite(duration) || !(h > 0.0) || !std::isfinite(h)) {
    throw InvalidArgument(run + ": duration " + short_number(duration) + " s and period h = " +
                          short_number(h) + " s, expected both finite and > 0");
  }
  const long per = std::max(1L, points_per_sample);
  // In double first: duration / h can exceed every integer type (1e5 s at h = 1e-320 s).
  const double samples = std::floor(duration / h + 1e-9) + 1.0;
  if (!(samples * static_cast<double>(per) <= static_cast<double>(kMaxSimulationPoints))) {
    char exact[32];  // the count itself while it is an integer a double holds exactly
    std::snprintf(exact, sizeof exact, samples < 9e15 ? "%.0f" : "%.3g", samples);
    std::string count = std::string(exact) + " samples";
    if (per > 1) count += " x " + std::to_string(per) + " points";
    throw InvalidArgument(run + " of " + short_number(duration) + " s at h = " + short_number(h) +
                          " s is " + count + " (duration / h), above the bound of " +
                          std::to_string(kMaxSimulationPoints) + " points per run; " + remedy);
  }
  return static_cast<long>(samples);
}

std::string sample_time_remedy(double duration, long points_per_sample) {
  const double per = static_cast<double>(std::max(1L, points_per_sample));
  // The smallest h with (floor(duration / h) + 1) x per <= the bound, rounded up to 3 digits.
  const double h_min = duration / (static_cast<double>(kMaxSimulationPoints) / per - 1.0);
  const double scale = std::pow(10.0, std::floor(std::log10(h_min)) - 2.0);
  return "use a sample time (--h, or the case file's sample_time) of at least " +
         short_number(std::ceil(h_min / scale * (1.0 - 1e-12)) * scale) + " s";
}

Eigen::RowVectorXd linear_chirp(double f0_hz, double f1_hz, double duration, double h,
                                double amplitude) {
  if (!(f0_hz > 0.0) || !(f1_hz >= f0_hz) || !std::isfinite(f1_hz)) {
    throw InvalidArgument("linear_chirp: need 0 < f0 <= f1 (finite), got f0 = " +
                          std::to_string(f0_hz) + ", f1 = " + std::to_string(f1_hz));
  }
  if (!(duration > 0.0) || !std::isfinite(duration) || !(h > 0.0) || !std::isfinite(h)) {
    throw InvalidArgument("linear_chirp: duration and h must be finite and > 0");
  }
  if (!(f1_hz < 0.5 / h)) {
    throw InvalidArgument("linear_chirp: f1 = " + std::to_string(f1_hz) +
                          " Hz is not below the Nyquist frequency " + std::to_string(0.5 / h));
  }
  const Index n = static_cast<Index>(std::floor(duration / h + 1e-9)) + 1;
  Eigen::RowVectorXd s(n);
  const double rate = (f1_hz - f0_hz) / duration;
  for (Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * h;
    s[k] = amplitude * std::sin(2.0 * std::numbers::pi * (f0_hz * t + 0.5 * rate * t * t));
  }
  return s;
}

Eigen::MatrixXd random_excitation(Index channels, Index samples, unsigned seed, double amplitude) {
  if (channels < 1 || samples < 1) {
    throw InvalidArgument("random_excitation: channels and samples must be >= 1");
  }
  std::mt19937 rng(seed);
  MatrixXd s(channels, samples);
  // Uniform in [-1, 1) from the raw 32-bit draws (std::uniform_real_distribution is not
  // specified bit for bit across standard libraries).
  for (Index k = 0; k < samples; ++k)
    for (Index c = 0; c < channels; ++c) {
      s(c, k) = amplitude * (static_cast<double>(rng()) / 2147483648.0 - 1.0);
    }
  return s;
}

DiscreteControllerStep exact_step(const StateSpace& sys) {
  if (!sys.is_discrete()) throw InvalidArgument("exact_step: the model must be discrete");
  auto x = std::make_shared<VectorXd>(VectorXd::Zero(sys.order()));
  return [sys, x](const VectorXd& u) -> VectorXd {
    if (u.size() != sys.inputs()) {
      throw InvalidArgument("exact_step: input has " + std::to_string(u.size()) +
                            " entries, expected " + std::to_string(sys.inputs()));
    }
    const VectorXd y = sys.C() * *x + sys.D() * u;
    *x = sys.A() * *x + sys.B() * u;
    return y;
  };
}

Eigen::MatrixXd simulate_discrete(const StateSpace& sys, const MatrixXd& inputs) {
  if (!sys.is_discrete()) throw InvalidArgument("simulate_discrete: the model must be discrete");
  if (inputs.rows() != sys.inputs()) {
    throw InvalidArgument("simulate_discrete: inputs have " + std::to_string(inputs.rows()) +
                          " rows, expected " + std::to_string(sys.inputs()));
  }
  return simulate_steps(exact_step(sys), inputs);
}

Eigen::MatrixXd simulate_steps(const DiscreteControllerStep& step, const MatrixXd& inputs) {
  MatrixXd out;
  for (Index k = 0; k < inputs.cols(); ++k) {
    const VectorXd y = step(inputs.col(k));
    if (k == 0) out.resize(y.size(), inputs.cols());
    out.col(k) = y;
  }
  return out;
}

double mean_absolute_error(const MatrixXd& a, const MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols() || a.size() == 0) {
    throw InvalidArgument("mean_absolute_error: shapes differ or are empty");
  }
  return (a - b).cwiseAbs().mean();
}

SampledLoopResponse simulate_sampled_loop(const StateSpace& plant,
                                          const DiscreteControllerStep& controller,
                                          const MatrixXd& reference, const SampledLoopOptions& o) {
  if (plant.D().norm() != 0.0) throw InvalidArgument("simulate_sampled_loop: plant D must be 0");
  if (!(o.h > 0.0) || !std::isfinite(o.h)) {
    throw InvalidArgument("SampledLoopOptions.h must be finite and > 0");
  }
  if (o.substeps < 1) throw InvalidArgument("SampledLoopOptions.substeps must be >= 1");
  if (!(o.input_delay >= 0.0) || !std::isfinite(o.input_delay)) {
    throw InvalidArgument("SampledLoopOptions.input_delay must be finite and >= 0");
  }
  const bool discrete = plant.is_discrete();
  if (discrete) {
    // The plant is defined at its samples only: one point per period, whole samples of delay.
    if (plant.sample_time() != o.h) {
      throw InvalidArgument("simulate_sampled_loop: the discrete plant's sample time is not h");
    }
    if (o.substeps != 1) {
      throw InvalidArgument("SampledLoopOptions.substeps must be 1 for a discrete plant");
    }
    const double d = o.input_delay / o.h;
    if (std::abs(d - std::round(d)) > 1e-9) {
      throw InvalidArgument(
          "SampledLoopOptions.input_delay must be a whole number of samples for a discrete plant");
    }
  }
  if (reference.rows() != plant.outputs()) {
    throw InvalidArgument("simulate_sampled_loop: reference has " +
                          std::to_string(reference.rows()) + " rows, expected " +
                          std::to_string(plant.outputs()) + " (plant outputs)");
  }
  const Index n = plant.order(), m = plant.inputs(), p = plant.outputs();
  if (o.x0.size() != 0 && o.x0.size() != n) {
    throw InvalidArgument("SampledLoopOptions.x0 has the wrong size");
  }
  const double hs = o.h / o.substeps;
  const StateSpace fine = discrete ? plant : discretize(plant, hs, Discretization::ZeroOrderHold);
  // Controller output j reaches the plant at j h + tau = (j substeps + q) hs + s, 0 <= s < hs.
  const double tau_sub = o.input_delay / hs;
  Index q = static_cast<Index>(std::floor(tau_sub));
  double s = o.input_delay - static_cast<double>(q) * hs;
  if (s >= hs * (1.0 - 1e-12)) {  // rounding: the switch is at the next grid point
    ++q;
    s = 0.0;
  }
  if (s <= hs * 1e-12) s = 0.0;
  const bool split = s > 0.0;
  const StateSpace before = split ? discretize(plant, s) : fine;
  const StateSpace after = split ? discretize(plant, hs - s) : fine;

  VectorXd x = o.x0.size() ? o.x0 : VectorXd::Zero(n);
  const Index N = reference.cols();
  SampledLoopResponse r;
  r.y.resize(p, N * o.substeps);
  r.u.resize(m, N * o.substeps);
  r.y_samples.resize(p, N);
  r.t.reserve(static_cast<std::size_t>(N * o.substeps));
  std::vector<VectorXd> outputs;  // controller outputs u[0..k]
  outputs.reserve(static_cast<std::size_t>(N));
  VectorXd u_plant = VectorXd::Zero(m);
  for (Index k = 0; k < N; ++k) {
    const VectorXd y = plant.C() * x;
    r.y_samples.col(k) = y;
    VectorXd input;
    if (o.reference_input) {
      input.resize(2 * p);
      input << y, reference.col(k);
    } else {
      input = y - reference.col(k);
    }
    const VectorXd u = controller(input);
    if (u.size() != m) {
      throw InvalidArgument("simulate_sampled_loop: controller returned " +
                            std::to_string(u.size()) + " outputs, expected " + std::to_string(m));
    }
    outputs.push_back(u);
    for (int j = 0; j < o.substeps; ++j) {
      const Index i = k * o.substeps + j;
      // Does controller output (i - q) / substeps arrive within this substep?
      const Index rel = i - q;
      const bool arrives = rel >= 0 && rel % o.substeps == 0;
      const Index arriving = arrives ? rel / o.substeps : -1;
      if (arrives && !split) u_plant = outputs[static_cast<std::size_t>(arriving)];
      r.t.push_back(o.h * (static_cast<double>(k) + static_cast<double>(j) / o.substeps));
      r.y.col(i) = plant.C() * x;
      r.u.col(i) = u_plant;
      if (arrives && split) {
        x = before.A() * x + before.B() * u_plant;
        u_plant = outputs[static_cast<std::size_t>(arriving)];
        x = after.A() * x + after.B() * u_plant;
      } else {
        x = fine.A() * x + fine.B() * u_plant;
      }
    }
  }
  return r;
}

StepMetrics step_metrics(const std::vector<double>& t, const Eigen::RowVectorXd& y,
                         double final_value, double band) {
  if (static_cast<Index>(t.size()) != y.size() || y.size() < 2) {
    throw InvalidArgument("step_metrics: t and y must have the same length >= 2");
  }
  if (!(final_value != 0.0) || !std::isfinite(final_value)) {
    throw InvalidArgument("step_metrics: final_value must be finite and nonzero");
  }
  const Eigen::RowVectorXd z = y / final_value;  // normalized: tends to 1
  const Index N = z.size();
  auto first_crossing = [&](double level) {
    if (z[0] >= level) return t[0];
    for (Index i = 0; i + 1 < N; ++i)
      if (z[i] < level && z[i + 1] >= level) return crossing(t, z, i, level);
    return kNaN;
  };
  StepMetrics m;
  m.rise_time = first_crossing(0.9) - first_crossing(0.1);
  const Eigen::RowVectorXd dev = (z.array() - 1.0).abs().matrix();
  Index last = -1;
  for (Index i = 0; i < N; ++i)
    if (dev[i] > band) last = i;
  if (last < 0) {
    m.settling_time = t[0];
  } else if (last == N - 1) {
    m.settling_time = kNaN;
  } else {
    m.settling_time = crossing(t, dev, last, band);
  }
  m.overshoot_percent = std::max(0.0, 100.0 * (z.maxCoeff() - 1.0));
  return m;
}

}  // namespace keel
