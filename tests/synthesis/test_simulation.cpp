// Time-domain harness: responses against closed forms (convolution sums, sinusoidal steady
// state, first/second-order step figures), the sampled-data loop against the discrete closed-loop
// recurrence, and the excitation signals against their definitions.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "base/error.hpp"
#include "models/uh60.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/simulation.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

TEST(Simulation, FirstOrderResponseIsTheConvolutionSum) {
  const double a = 0.8, b = 0.5, c = 2.0, d = 0.3;
  const StateSpace sys(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                       MatrixXd::Constant(1, 1, c), MatrixXd::Constant(1, 1, d), 0.1);
  const MatrixXd u = random_excitation(1, 50, 3);
  const MatrixXd y = simulate_discrete(sys, u);
  for (Index k = 0; k < 50; ++k) {
    double expected = d * u(0, k);
    for (Index j = 0; j < k; ++j) expected += c * std::pow(a, k - 1 - j) * b * u(0, j);
    EXPECT_NEAR(y(0, k), expected, 1e-12) << k;
  }
}

TEST(Simulation, SinusoidalSteadyStateFollowsTheFrequencyResponse) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 5; ++trial) {
    const StateSpace c = test::random_system(rng, 3, 1, 1, true, true);
    const double h = 0.05;
    const StateSpace sys = discretize(c, h);
    const double w = 0.5 + trial;  // rad/s
    const Index N = 4000;
    MatrixXd u(1, N);
    for (Index k = 0; k < N; ++k) u(0, k) = std::sin(w * h * static_cast<double>(k));
    const MatrixXd y = simulate_discrete(sys, u);
    const std::complex<double> g = sys.frequency_response(w)(0, 0);
    for (Index k = N - 20; k < N; ++k) {
      const double expected = std::abs(g) * std::sin(w * h * static_cast<double>(k) + std::arg(g));
      EXPECT_NEAR(y(0, k), expected, 1e-8) << trial;
    }
  }
}

TEST(Simulation, ChirpAndRandomExcitationFollowTheirDefinitions) {
  const double T = 10.0, h = 0.01;
  const Eigen::RowVectorXd s = linear_chirp(0.1, 10.0, T, h);
  ASSERT_EQ(s.size(), 1001);
  EXPECT_EQ(s[0], 0.0);
  EXPECT_LE(s.cwiseAbs().maxCoeff(), 1.0);
  // Zero crossings of sin(2 pi phi(t)) are 2 per unit of phase: phi(T) = (f0 + f1) T / 2.
  int crossings = 0;
  for (Index k = 1; k < s.size(); ++k) crossings += (s[k - 1] < 0.0) != (s[k] < 0.0);
  EXPECT_NEAR(crossings, (0.1 + 10.0) * T, 2.0);
  EXPECT_THROW(linear_chirp(0.1, 60.0, T, h), InvalidArgument);  // above Nyquist (50 Hz)
  EXPECT_THROW(linear_chirp(0.0, 10.0, T, h), InvalidArgument);

  const MatrixXd r = random_excitation(2, 20000, 11, 0.5);
  EXPECT_EQ(r, random_excitation(2, 20000, 11, 0.5));
  EXPECT_NE(r, random_excitation(2, 20000, 12, 0.5));
  EXPECT_LE(r.cwiseAbs().maxCoeff(), 0.5);
  // Uniform on [-a, a]: mean 0, variance a^2 / 3 (5 standard errors).
  const double n = static_cast<double>(r.size());
  EXPECT_NEAR(r.mean(), 0.0, 5.0 * std::sqrt(0.25 / 3.0 / n));
  EXPECT_NEAR(r.array().square().mean(), 0.25 / 3.0, 5.0 * 0.25 * std::sqrt(4.0 / 45.0 / n));
}

TEST(Simulation, SampledLoopEqualsTheDiscreteClosedLoopRecurrence) {
  const StateSpace plant = models::uh60_plant();
  const double h = 0.01;
  const StateSpace ctrl = discretize(controllable_companion(models::uh60_pitch_controller()), h,
                                     Discretization::Tustin);
  const StateSpace pd = discretize(plant, h);
  // z = [x; x_c], e = y - r: u = Cc x_c + Dc e.
  const Index n = pd.order(), nc = ctrl.order();
  MatrixXd Acl(n + nc, n + nc), Br(n + nc, 1);
  Acl << pd.A() + pd.B() * ctrl.D() * pd.C(), pd.B() * ctrl.C(), ctrl.B() * pd.C(), ctrl.A();
  Br << -pd.B() * ctrl.D(), -ctrl.B();
  const Index N = 600;
  const MatrixXd r = MatrixXd::Constant(1, N, 0.1);
  SampledLoopOptions o;
  o.h = h;
  o.substeps = 5;
  const SampledLoopResponse resp = simulate_sampled_loop(plant, exact_step(ctrl), r, o);
  VectorXd z = VectorXd::Zero(n + nc);
  for (Index k = 0; k < N; ++k) {
    EXPECT_NEAR(resp.y_samples(0, k), (pd.C() * z.head(n))(0), 1e-12) << k;
    EXPECT_NEAR(resp.y(0, k * o.substeps), resp.y_samples(0, k), 1e-15);
    z = Acl * z + Br * r.col(k);
  }
  // Between samples: the plant under the held input, x(t) = e^{A s} x_k + int_0^s e^{A v} dv B u.
  const Index k = 37, j = 3;
  const double s = j * h / o.substeps;
  const StateSpace step_s = discretize(plant, s);  // exact ZOH over s: expm([A B; 0 0] s)
  VectorXd xk = VectorXd::Zero(n + nc);
  for (Index i = 0; i < k; ++i) xk = Acl * xk + Br * r.col(i);
  const VectorXd u = resp.u.col(k * o.substeps);
  const double y_mid = (plant.C() * (step_s.A() * xk.head(n) + step_s.B() * u))(0);
  EXPECT_NEAR(resp.y(0, k * o.substeps + j), y_mid, 1e-12);
  EXPECT_NEAR(resp.t[static_cast<std::size_t>(k * o.substeps + j)], k * h + s, 1e-15);
}

TEST(Simulation, StepMetricsOfFirstAndSecondOrderResponses) {
  std::vector<double> t;
  Eigen::RowVectorXd y1(20001), y2(20001);
  const double tau = 0.5, zeta = 0.3, wn = 4.0, wd = wn * std::sqrt(1 - zeta * zeta);
  for (Index k = 0; k < 20001; ++k) {
    const double tk = 1e-3 * static_cast<double>(k);
    t.push_back(tk);
    y1[k] = 2.0 * (1.0 - std::exp(-tk / tau));
    y2[k] = 1.0 - std::exp(-zeta * wn * tk) *
                      (std::cos(wd * tk) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * tk));
  }
  const StepMetrics m1 = step_metrics(t, y1, 2.0);
  EXPECT_NEAR(m1.rise_time, tau * std::log(9.0), 1e-6);
  EXPECT_NEAR(m1.settling_time, tau * std::log(50.0), 1e-6);
  EXPECT_EQ(m1.overshoot_percent, 0.0);
  const StepMetrics m2 = step_metrics(t, y2, 1.0);
  EXPECT_NEAR(m2.overshoot_percent,
              100.0 * std::exp(-zeta * std::numbers::pi / std::sqrt(1 - zeta * zeta)), 1e-3);
  // Settling: the last exit of the 2% band lies on the envelope's 2% time or earlier.
  EXPECT_LE(m2.settling_time, -std::log(0.02 * std::sqrt(1 - zeta * zeta)) / (zeta * wn) + 1e-3);
  EXPECT_GT(m2.settling_time, 0.8 * -std::log(0.02) / (zeta * wn) - 1.0);
  // Never settling: NaN.
  Eigen::RowVectorXd osc(2001);
  for (Index k = 0; k < 2001; ++k) osc[k] = 1.0 + 0.5 * std::sin(0.01 * static_cast<double>(k));
  std::vector<double> t2(t.begin(), t.begin() + 2001);
  EXPECT_TRUE(std::isnan(step_metrics(t2, osc, 1.0).settling_time));
}

// A discrete plant is stepped at its samples: the ZOH discretization of the UH-60 plant gives the
// continuous plant's samples (the ZOH is exact there), with 3 samples of input delay, for the
// plain controller and for a two-degree-of-freedom one given [y; r].
TEST(Simulation, DiscretePlantIsTheSampledContinuousOneAtItsSamples) {
  const StateSpace plant = models::uh60_plant();
  const double h = 0.01;
  const StateSpace ctrl = discretize(controllable_companion(models::uh60_pitch_controller()), h,
                                     Discretization::Tustin);
  const MatrixXd r = MatrixXd::Constant(1, 400, 0.1);
  SampledLoopOptions o;
  o.h = h;
  o.substeps = 1;
  o.input_delay = 3 * h;
  for (const bool reference_input : {false, true}) {
    o.reference_input = reference_input;
    // A fresh controller state per run; given [y; r], the controller acts on y - r (the same loop
    // through the two-degree-of-freedom input path).
    auto fresh = [&]() -> DiscreteControllerStep {
      DiscreteControllerStep k = exact_step(ctrl);
      if (!reference_input) return k;
      return [k](const VectorXd& v) mutable { return k(VectorXd(v.head(1) - v.tail(1))); };
    };
    const SampledLoopResponse c = simulate_sampled_loop(plant, fresh(), r, o);
    const SampledLoopResponse d = simulate_sampled_loop(discretize(plant, h), fresh(), r, o);
    ASSERT_EQ(d.y_samples.cols(), c.y_samples.cols());
    EXPECT_LT((d.y_samples - c.y_samples).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((d.y - d.y_samples).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(d.t.size(), 400u);
  }
  SampledLoopOptions bad = o;
  bad.substeps = 2;
  EXPECT_THROW(simulate_sampled_loop(discretize(plant, h), exact_step(ctrl), r, bad),
               InvalidArgument);
  bad = o;
  bad.input_delay = 0.5 * h;
  EXPECT_THROW(simulate_sampled_loop(discretize(plant, h), exact_step(ctrl), r, bad),
               InvalidArgument);
  EXPECT_THROW(simulate_sampled_loop(discretize(plant, 2 * h), exact_step(ctrl), r, o),
               InvalidArgument);
}

TEST(Simulation, RefusesBadInput) {
  const StateSpace c = models::uh60_plant();
  EXPECT_THROW(simulate_discrete(c, MatrixXd::Zero(1, 3)), InvalidArgument);
  const StateSpace d = discretize(c, 0.01);
  EXPECT_THROW(simulate_discrete(d, MatrixXd::Zero(2, 3)), InvalidArgument);
  SampledLoopOptions o;
  o.substeps = 0;
  const StateSpace k = discretize(controllable_companion(models::uh60_pitch_controller()), 0.01,
                                  Discretization::Tustin);
  EXPECT_THROW(simulate_sampled_loop(c, exact_step(k), MatrixXd::Zero(1, 3), o), InvalidArgument);
  EXPECT_THROW(mean_absolute_error(MatrixXd::Zero(1, 2), MatrixXd::Zero(2, 1)), InvalidArgument);
  EXPECT_THROW(step_metrics({0.0, 1.0}, Eigen::RowVector2d(0.0, 1.0), 0.0), InvalidArgument);
}

}  // namespace
}  // namespace keel
