// Time delay: delay-augmented models against closed forms and the sampled-loop simulator,
// delay margins against the eigenvalues and the continuous-time limit, and the observer-based
// predictor against the separation structure and the delayed undelayed response.
#include "synthesis/time_delay.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "models/uh60.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/nyquist.hpp"
#include "synthesis/simulation.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

// The closed loop of a discrete plant and controller driven by r (p x N), e = y - r, from rest:
// the plant outputs at the samples (exact recursion of the discrete models).
MatrixXd discrete_loop_response(const StateSpace& P, const StateSpace& K, const MatrixXd& r) {
  VectorXd x = VectorXd::Zero(P.order()), xc = VectorXd::Zero(K.order());
  MatrixXd y(P.outputs(), r.cols());
  for (Index k = 0; k < r.cols(); ++k) {
    y.col(k) = P.C() * x;
    const VectorXd e = y.col(k) - r.col(k);
    const VectorXd u = K.C() * xc + K.D() * e;
    xc = K.A() * xc + K.B() * e;
    x = P.A() * x + P.B() * u;
  }
  return y;
}

TEST(TimeDelay, DelayInputIsZToTheMinusD) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    const StateSpace P = discretize(test::random_system(rng, 3, 2, 2), 0.1);
    for (int d = 0; d <= 4; ++d) {
      const StateSpace Pd = delay_input(P, d);
      EXPECT_EQ(Pd.order(), 3 + 2 * d);
      for (double w : {0.3, 1.7, 9.0}) {
        const cd z = std::polar(1.0, w * 0.1);
        const Eigen::MatrixXcd expected = std::pow(z, -d) * P.frequency_response(w);
        EXPECT_LT((Pd.frequency_response(w) - expected).norm(), 1e-12 * (1 + expected.norm()));
      }
    }
  }
  const StateSpace P = discretize(test::random_system(rng, 2, 1, 1), 0.1);
  EXPECT_THROW(delay_input(P, -1), InvalidArgument);
  EXPECT_THROW(delay_input(test::random_system(rng, 2, 1, 1), 1), InvalidArgument);
}

// x' = -a x + b u(t - tau), u = 1 from t = 0: x(t) = b/a (1 - e^{-a (t - tau)}) for t >= tau.
TEST(TimeDelay, FractionalDelayMatchesClosedForm) {
  const double a = 1.3, b = 0.7, h = 0.1;
  const StateSpace P(MatrixXd::Constant(1, 1, -a), MatrixXd::Constant(1, 1, b),
                     MatrixXd::Identity(1, 1), MatrixXd::Zero(1, 1));
  for (double tau : {0.0, 0.03, 0.1, 0.1 + 1e-9, 0.25, 0.37, 1.0}) {
    const StateSpace Pd = discretize_with_input_delay(P, h, tau);
    const MatrixXd y = simulate_discrete(Pd, MatrixXd::Ones(1, 40));
    for (Index k = 0; k < 40; ++k) {
      const double t = k * h;
      const double expected = t >= tau ? b / a * (1.0 - std::exp(-a * (t - tau))) : 0.0;
      EXPECT_NEAR(y(0, k), expected, 1e-12) << "tau " << tau << " k " << k;
    }
  }
  EXPECT_THROW(discretize_with_input_delay(P, h, -0.1), InvalidArgument);
  EXPECT_THROW(discretize_with_input_delay(P, 0.0, 0.1), InvalidArgument);
}

TEST(TimeDelay, IntegerDelayOfTheContinuousPlantIsTheDelayLine) {
  std::mt19937 rng(3);
  const StateSpace P = test::random_system(rng, 3, 2, 1);
  for (int d = 0; d <= 3; ++d) {
    const StateSpace a = discretize_with_input_delay(P, 0.05, d * 0.05);
    const StateSpace b = delay_input(discretize(P, 0.05), d);
    ASSERT_EQ(a.order(), b.order());
    EXPECT_LT((a.A() - b.A()).norm(), 1e-12);
    EXPECT_LT((a.B() - b.B()).norm(), 1e-15);
  }
}

// The simulator's delayed hold (split substeps) against the delay-augmented discrete loop.
TEST(TimeDelay, SampledLoopSimulatorWithDelayMatchesAugmentedLoop) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 4; ++trial) {
    const test::PlantController pc = test::random_stable_pair(rng, 3, 1, 1, 2, 0.0);
    const double h = 0.05;
    const StateSpace K = discretize(pc.controller, h, Discretization::Tustin);
    for (double tau : {0.0, 0.012, 0.05, 0.083, 0.17}) {
      const MatrixXd r = MatrixXd::Constant(1, 60, 0.5);
      SampledLoopOptions o;
      o.h = h;
      o.substeps = 4;
      o.input_delay = tau;
      const SampledLoopResponse sim = simulate_sampled_loop(pc.plant, exact_step(K), r, o);
      const MatrixXd ref =
          discrete_loop_response(discretize_with_input_delay(pc.plant, h, tau), K, r);
      EXPECT_LT((sim.y_samples - ref).cwiseAbs().maxCoeff(), 1e-12 * (1 + ref.norm()))
          << "tau " << tau;
    }
  }
}

TEST(TimeDelay, SampledMarginBracketsTheLossOfStability) {
  const StateSpace P = models::uh60_plant();
  for (double h : {0.01, 0.05}) {
    const StateSpace K = discretize(test::uh60_companion_controller(), h, Discretization::Tustin);
    const SampledDelayMargin m = sampled_delay_margin(P, K);
    ASSERT_TRUE(m.stable_without_delay);
    ASSERT_TRUE(m.within_scan);
    const StateSpace below = discretize_with_input_delay(P, h, m.delay * (1 - 1e-6));
    const StateSpace above = discretize_with_input_delay(P, h, m.delay * (1 + 1e-6));
    EXPECT_LT(closed_loop_spectral_radius(below, K), 1.0);
    EXPECT_GT(closed_loop_spectral_radius(above, K), 1.0);
    EXPECT_NEAR(std::abs(m.critical_eigenvalue), 1.0, 1e-9);
    // Integer delays below the margin are stable; the integer margin counts them.
    EXPECT_GE(m.integer_margin, static_cast<int>(std::ceil(m.delay_samples)) - 1);
    EXPECT_GT(closed_loop_spectral_radius(delay_input(discretize(P, h), m.integer_margin + 1), K),
              1.0);
    // Delays add: with b samples already in the loop the extra margin is the rest.
    DelayMarginOptions ob;
    const int b = static_cast<int>(std::floor(m.delay_samples));
    ASSERT_GE(b, 1);
    ob.base_delay_samples = b;
    const SampledDelayMargin mb = sampled_delay_margin(P, K, ob);
    EXPECT_NEAR(mb.delay, m.delay - b * h, 1e-10);
    EXPECT_EQ(mb.integer_margin, m.integer_margin - b);
  }
}

// As h -> 0 the sampled loop behaves like the continuous loop with the hold's extra delay h/2:
// tau_sampled(h) + h/2 -> the exact continuous delay margin phi/w_c.
TEST(TimeDelay, SampledMarginTendsToTheContinuousMargin) {
  const StateSpace P = models::uh60_plant(), Kc = test::uh60_companion_controller();
  const PhaseDelayMargin c = phase_delay_margin(P, Kc);
  ASSERT_TRUE(c.closed_loop_stable);
  ASSERT_TRUE(std::isfinite(c.delay));
  // At the margin, 1 + L(j w) e^{-j w tau} = 0 (a root of the delayed loop on the axis).
  const cd l = loop_transfer(P, Kc, cd(0.0, c.frequency))(0, 0);
  EXPECT_LT(std::abs(1.0 + l * std::exp(cd(0.0, -c.frequency * c.delay))), 1e-9);
  double previous_error = 1e300;
  for (double h : {0.02, 0.005, 0.00125}) {
    const StateSpace K = discretize(Kc, h, Discretization::Tustin);
    DelayMarginOptions o;
    o.max_delay_samples = 2.0 * c.delay / h;
    o.grid_per_sample = 2;
    const SampledDelayMargin m = sampled_delay_margin(P, K, o);
    ASSERT_TRUE(m.within_scan);
    const double error = std::abs(m.delay + h / 2 - c.delay);
    std::printf("h %g sampled %.9g continuous %.9g error %.3g\n", h, m.delay, c.delay, error);
    EXPECT_LT(error, previous_error / 8.0) << "h " << h;  // O(h^2): 16x per halving twice
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-4 * c.delay);
}

// Random SISO loops with a gain crossover: a stable plant under static negative feedback of
// 1.5-4 times the DC loop gain; kept when the continuous loop is stable.
std::vector<test::PlantController> random_crossover_loops(int count) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> gain(1.5, 4.0);
  std::vector<test::PlantController> out;
  while (static_cast<int>(out.size()) < count) {
    const StateSpace P = test::random_system(rng, 3, 1, 1);
    const double dc = std::abs(P.evaluate(0.0)(0, 0));
    if (dc < 1e-3) continue;
    const StateSpace K = StateSpace::gain(MatrixXd::Constant(1, 1, -gain(rng) / dc));
    const PhaseDelayMargin m = phase_delay_margin(P, K);
    if (!m.closed_loop_stable || !std::isfinite(m.delay) || m.delay < 0.05) continue;
    out.push_back({P, K});
  }
  return out;
}

TEST(TimeDelay, RandomLoopsSampledMarginTendsToTheContinuousMargin) {
  for (const test::PlantController& pc : random_crossover_loops(10)) {
    const PhaseDelayMargin c = phase_delay_margin(pc.plant, pc.controller);
    const double h = c.delay / 50.0;
    const StateSpace K = StateSpace::gain(pc.controller.D(), h);
    DelayMarginOptions o;
    o.max_delay_samples = 100;
    o.grid_per_sample = 1;
    const SampledDelayMargin m = sampled_delay_margin(pc.plant, K, o);
    ASSERT_TRUE(m.within_scan);
    EXPECT_LT(std::abs(m.delay + h / 2 - c.delay), 1e-3 * c.delay)
        << "sampled " << m.delay << " continuous " << c.delay;
    // The critical eigenvalue rotates at the crossover frequency.
    EXPECT_NEAR(m.critical_frequency, c.frequency, 0.02 * c.frequency);
  }
}

// Discrete loop with integer delays: d z^{-1} factors. The phase-margin estimate d* = phi/(w h)
// puts the first integer delay that destabilizes at ceil(d*) for a loop with one crossover.
TEST(TimeDelay, DiscretePhaseMarginPredictsTheIntegerMargin) {
  const StateSpace P = models::uh60_plant();
  for (double h : {0.005, 0.01, 0.02}) {
    const StateSpace Pd = discretize(P, h),
                     K = discretize(test::uh60_companion_controller(), h, Discretization::Tustin);
    const PhaseDelayMargin pm = phase_delay_margin(Pd, K);
    ASSERT_EQ(pm.crossover_frequencies.size(), 1u);
    const double d_star = pm.delay / h;
    const SampledDelayMargin m = sampled_delay_margin(P, K);
    EXPECT_EQ(m.integer_margin, static_cast<int>(std::ceil(d_star)) - 1) << "d* " << d_star;
  }
}

TEST(TimeDelay, KalmanPredictorGainSolvesTheFilterRiccatiEquation) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 5; ++trial) {
    const StateSpace P = discretize(test::random_system(rng, 4, 2, 2, trial % 2 == 0), 0.1);
    const MatrixXd W = P.B() * P.B().transpose() + 1e-3 * MatrixXd::Identity(4, 4);
    const MatrixXd V = 0.1 * MatrixXd::Identity(2, 2);
    const MatrixXd L = kalman_predictor_gain(P, W, V);
    const VectorXcd ev = (P.A() - L * P.C()).eigenvalues();
    EXPECT_LT(ev.cwiseAbs().maxCoeff(), 1.0);
    // The filter Riccati recursion Y+ = A Y A^T + W - G S G^T, S = C Y C^T + V,
    // G = A Y C^T S^-1 (in Joseph form), iterated to convergence independently of the QZ-based
    // DARE solver.
    const MatrixXd A = P.A(), C = P.C();
    MatrixXd Y = W;
    for (int it = 0; it < 5000; ++it) {
      const MatrixXd S = C * Y * C.transpose() + V;
      const MatrixXd G = A * Y * C.transpose() * S.inverse();
      const MatrixXd F = A - G * C;  // Joseph form of the same update, safe when A is unstable
      Y = F * Y * F.transpose() + W + G * V * G.transpose();
      Y = 0.5 * (Y + Y.transpose()).eval();
    }
    const MatrixXd G = A * Y * C.transpose() * (C * Y * C.transpose() + V).inverse();
    EXPECT_LT((G - L).norm(), 1e-8 * (1 + L.norm())) << "trial " << trial;
  }
}

// Eigenvalues of the compensated delayed loop: the undelayed loop's, the observer's (A - L C) and
// 2 d m at 0 (a nilpotent block: computed ones spread to about eps^(1/(2 d m))).
TEST(TimeDelay, PredictorLoopHasTheSeparatedSpectrum) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 6; ++trial) {
    const Index m = 1 + trial % 2, p = 1 + (trial / 2) % 2;
    const test::PlantController pc = test::random_stable_pair(rng, 3, m, p, 2, 0.1);
    const MatrixXd L =
        kalman_predictor_gain(pc.plant, MatrixXd::Identity(3, 3), MatrixXd::Identity(p, p));
    std::vector<cd> expected;
    for (cd z : form_closed_loop(pc.plant, pc.controller).A_cl().eigenvalues())
      expected.push_back(z);
    for (cd z : (pc.plant.A() - L * pc.plant.C()).eigenvalues()) expected.push_back(z);
    for (int d = 0; d <= 3; ++d) {
      const DelayPredictor pr = delay_predictor(pc.plant, pc.controller, d, L);
      EXPECT_EQ(pr.compensator.order(), 3 + d * m + 2);
      const VectorXcd ev =
          form_closed_loop(delay_input(pc.plant, d), pr.feedback_part()).A_cl().eigenvalues();
      ASSERT_EQ(ev.size(), static_cast<Index>(expected.size()) + 2 * d * m);
      std::vector<bool> used(static_cast<std::size_t>(ev.size()), false);
      for (cd z : expected) {
        Index best = -1;
        for (Index k = 0; k < ev.size(); ++k)
          if (!used[k] && (best < 0 || std::abs(ev[k] - z) < std::abs(ev[best] - z))) best = k;
        EXPECT_LT(std::abs(ev[best] - z), 1e-7) << "trial " << trial << " d " << d;
        used[best] = true;
      }
      for (Index k = 0; k < ev.size(); ++k) {
        if (!used[k]) {
          EXPECT_LT(std::abs(ev[k]), 1e-2) << "trial " << trial << " d " << d;
        }
      }
    }
  }
}

// From rest the observer error is 0, so the compensated loop with a d-sample delay reproduces the
// undelayed loop's output exactly, d samples later (continuous plant, ZOH, simulator's delay).
TEST(TimeDelay, PredictorReproducesTheUndelayedResponseDelayed) {
  const StateSpace P = models::uh60_plant();
  const double h = 0.01;
  const StateSpace Pd = discretize(P, h),
                   K = discretize(test::uh60_companion_controller(), h, Discretization::Tustin);
  const MatrixXd L =
      kalman_predictor_gain(Pd, Pd.B() * Pd.B().transpose(), MatrixXd::Identity(1, 1));
  const MatrixXd r = MatrixXd::Constant(1, 800, 0.1);
  SampledLoopOptions o;
  o.h = h;
  o.substeps = 1;
  const SampledLoopResponse ideal = simulate_sampled_loop(P, exact_step(K), r, o);
  for (int d : {1, 3, 8}) {
    const DelayPredictor pr = delay_predictor(Pd, K, d, L);
    o.input_delay = d * h;
    o.reference_input = true;
    const SampledLoopResponse comp = simulate_sampled_loop(P, exact_step(pr.compensator), r, o);
    o.reference_input = false;
    const SampledLoopResponse plain = simulate_sampled_loop(P, exact_step(K), r, o);
    const Index N = r.cols() - d;
    const double diff =
        (comp.y_samples.rightCols(N) - ideal.y_samples.leftCols(N)).cwiseAbs().maxCoeff();
    EXPECT_LT(diff, 1e-9 * ideal.y_samples.cwiseAbs().maxCoeff()) << "d " << d;
    EXPECT_EQ(comp.y_samples.leftCols(d).cwiseAbs().maxCoeff(), 0.0);
    // Without compensation the same delay changes the response.
    EXPECT_GT((plain.y_samples.rightCols(N) - ideal.y_samples.leftCols(N)).cwiseAbs().maxCoeff(),
              1e-3 * ideal.y_samples.cwiseAbs().maxCoeff())
        << "d " << d;
  }
}

TEST(TimeDelay, RejectsBadInput) {
  std::mt19937 rng(1);
  const StateSpace Pd = discretize(test::random_system(rng, 2, 1, 1), 0.1);
  const StateSpace K = StateSpace::gain(MatrixXd::Constant(1, 1, -0.5), 0.1);
  const MatrixXd L = MatrixXd::Zero(2, 1);
  EXPECT_THROW(delay_predictor(Pd, K, -1, L), InvalidArgument);
  EXPECT_THROW(delay_predictor(Pd, K, 1, MatrixXd::Zero(3, 1)), InvalidArgument);
  EXPECT_THROW(delay_predictor(Pd, StateSpace::gain(MatrixXd::Zero(1, 1), 0.2), 1, L),
               InvalidArgument);
  EXPECT_THROW(sampled_delay_margin(test::random_system(rng, 2, 1, 1),
                                    StateSpace::gain(MatrixXd::Zero(1, 1))),
               InvalidArgument);
  SampledLoopOptions o;
  o.input_delay = -1.0;
  EXPECT_THROW(simulate_sampled_loop(test::random_system(rng, 2, 1, 1), exact_step(K),
                                     MatrixXd::Zero(1, 3), o),
               InvalidArgument);
}

}  // namespace
}  // namespace keel
