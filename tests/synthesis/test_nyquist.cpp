// Generalized Nyquist criterion and margins (synthesis/nyquist.hpp). Oracles: closed-loop
// eigenvalues from form_closed_loop, and margins of loops with closed-form frequency responses.
#include "synthesis/nyquist.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "models/quadrotor_lqg.hpp"
#include "models/uh60.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"

namespace keel {
namespace {

const double kPi = std::acos(-1.0);

struct Counts {
  int unstable = 0;
  double closest = 1e300;  // distance of the nearest eigenvalue to the boundary
};
Counts closed_loop_counts(const StateSpace& plant, const StateSpace& controller) {
  const ClosedLoop cl = form_closed_loop(plant, controller);
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(cl.A_cl()).eigenvalues();
  Counts c;
  for (Eigen::Index k = 0; k < ev.size(); ++k) {
    const double d = cl.sample_time > 0 ? std::abs(ev[k]) - 1.0 : ev[k].real();
    if (d > 0) ++c.unstable;
    c.closest = std::min(c.closest, std::abs(d));
  }
  return c;
}

int open_loop_unstable(const StateSpace& s) {
  int n = 0;
  const Eigen::VectorXcd p = s.poles();
  for (Eigen::Index k = 0; k < p.size(); ++k) {
    const double d = s.is_discrete() ? std::abs(p[k]) - 1.0 : p[k].real();
    if (d > 1e-9) ++n;
  }
  return n;
}

void expect_count_matches(const StateSpace& plant, const StateSpace& controller,
                          const std::string& what) {
  const NyquistResult r = generalized_nyquist(plant, controller);
  const Counts c = closed_loop_counts(plant, controller);
  EXPECT_TRUE(r.reliable) << what << " winding " << r.winding;
  EXPECT_EQ(r.open_loop_unstable, open_loop_unstable(plant) + open_loop_unstable(controller))
      << what;
  EXPECT_EQ(r.closed_loop_unstable, c.unstable) << what << " winding " << r.winding;
  EXPECT_NEAR(r.winding, r.clockwise_encirclements, 1e-3) << what;
}

TEST(Nyquist, Uh60LoopBothVariantsContinuousAndDiscrete) {
  for (auto v : {models::Uh60Variant::RadianConsistent, models::Uh60Variant::Tabulated}) {
    const StateSpace P = models::uh60_plant(v), K = test::uh60_companion_controller();
    const NyquistResult r = generalized_nyquist(P, K);
    EXPECT_EQ(r.open_loop_unstable, 2);        // the plant's complex pair
    EXPECT_EQ(r.open_loop_boundary, 1);        // the controller's integrator
    EXPECT_EQ(r.clockwise_encirclements, -2);  // two counterclockwise encirclements
    EXPECT_EQ(r.closed_loop_unstable, 0);
    expect_count_matches(P, K, "uh60 continuous");
    for (double h : {0.01, 0.05}) {
      const StateSpace Pd = discretize(P, h), Kd = discretize(K, h, Discretization::Tustin);
      const NyquistResult rd = generalized_nyquist(Pd, Kd);
      EXPECT_EQ(rd.open_loop_unstable, 2);
      EXPECT_EQ(rd.open_loop_boundary, 1);
      expect_count_matches(Pd, Kd, "uh60 discrete");
    }
    // Destabilized by a large loop gain (10x, beyond the gain margin) and by a small one
    // (the unstable plant needs feedback): the count follows the eigenvalues.
    for (double k : {10.0, 0.001}) {
      const StateSpace Kk(K.A(), K.B(), k * K.C(), k * K.D());
      const NyquistResult rk = generalized_nyquist(P, Kk);
      EXPECT_GT(rk.closed_loop_unstable, 0) << k;
      expect_count_matches(P, Kk, "uh60 scaled");
    }
  }
}

TEST(Nyquist, QuadrotorLqgMimoLoop) {
  const models::AttitudeLqg lqg = models::hover_attitude_lqg();
  const NyquistResult r = generalized_nyquist(lqg.plant, lqg.controller);
  EXPECT_EQ(r.open_loop_boundary, 6);  // three double integrators
  EXPECT_EQ(r.closed_loop_unstable, 0);
  expect_count_matches(lqg.plant, lqg.controller, "quadrotor lqg");
  const StateSpace Pd = discretize(lqg.plant, 0.01);
  const StateSpace Kd = discretize(lqg.controller, 0.01, Discretization::Tustin);
  expect_count_matches(Pd, Kd, "quadrotor lqg discrete");
  // A destabilizing gain (4x the controller): the count follows the eigenvalues.
  const StateSpace& K = lqg.controller;
  for (double k : {4.0, 20.0}) {
    const StateSpace Kk(K.A(), K.B(), k * K.C(), k * K.D());
    expect_count_matches(lqg.plant, Kk, "quadrotor lqg scaled");
  }
}

TEST(Nyquist, RandomLoopsMatchClosedLoopEigenvalues) {
  std::mt19937 rng(20261214);
  int cases = 0, unstable_open = 0, unstable_closed = 0, mimo = 0, discrete = 0;
  for (int attempt = 0; attempt < 400 && cases < 40; ++attempt) {
    const Eigen::Index np = 1 + attempt % 5, nc = attempt % 4, m = 1 + (attempt / 3) % 3,
                       p = 1 + (attempt / 2) % 2;
    StateSpace plant = test::random_system(rng, np, m, p, attempt % 3 != 0, false);
    // random_system needs n >= 1; nc = 0 is a static gain.
    StateSpace c0 = nc > 0 ? test::random_system(rng, nc, p, m, attempt % 4 != 0, true)
                           : StateSpace::gain(test::random_matrix(rng, m, p));
    const double gain = std::pow(10.0, std::uniform_real_distribution<double>(-1.0, 0.7)(rng));
    StateSpace ctrl(c0.A(), c0.B(), gain * c0.C(), gain * c0.D());
    const bool disc = attempt % 4 == 1;
    if (disc) {
      plant = discretize(plant, 0.1);
      ctrl = discretize(ctrl, 0.1, Discretization::Tustin);
    }
    const Counts c = closed_loop_counts(plant, ctrl);
    if (c.closest < 1e-2) continue;  // a closed-loop pole near the boundary: count ill-posed
    const int ol = open_loop_unstable(plant) + open_loop_unstable(ctrl);
    ++cases;
    unstable_open += ol > 0;
    unstable_closed += c.unstable > 0;
    mimo += m > 1 || p > 1;
    discrete += disc;
    expect_count_matches(plant, ctrl, "random case " + std::to_string(attempt));
  }
  EXPECT_GE(cases, 30);
  EXPECT_GE(unstable_open, 5);
  EXPECT_GE(unstable_closed, 5);
  EXPECT_GE(mimo, 5);
  EXPECT_GE(discrete, 5);
}

TEST(Nyquist, RightHalfPlaneZeroOfReturnDifference) {
  // P = 1/(s - 1), K = +2 (positive feedback in keel's sign: L = -2/(s - 1)): closed loop s - 3.
  const StateSpace P(Eigen::MatrixXd::Constant(1, 1, 1.0), Eigen::MatrixXd::Ones(1, 1),
                     Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1));
  const StateSpace K = StateSpace::gain(Eigen::MatrixXd::Constant(1, 1, 2.0));
  const NyquistResult r = generalized_nyquist(P, K);
  EXPECT_EQ(r.open_loop_unstable, 1);
  EXPECT_EQ(r.clockwise_encirclements, 0);
  EXPECT_EQ(r.closed_loop_unstable, 1);
  // K = -2: L = 2/(s - 1), closed loop s + 1: one counterclockwise encirclement.
  const NyquistResult r2 = generalized_nyquist(P, StateSpace::gain(-K.D()));
  EXPECT_EQ(r2.clockwise_encirclements, -1);
  EXPECT_EQ(r2.closed_loop_unstable, 0);
}

// k/(s + 1)^3 as plant with K = -1 (L = k/(s + 1)^3).
StateSpace third_order(double k) {
  Eigen::MatrixXd A(3, 3);
  A << -1, 1, 0, 0, -1, 1, 0, 0, -1;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(3, 1), C = Eigen::MatrixXd::Zero(1, 3);
  B(2, 0) = 1.0;
  C(0, 0) = k;
  return StateSpace(A, B, C, Eigen::MatrixXd::Zero(1, 1));
}
StateSpace minus_one() {
  return StateSpace::gain(-Eigen::MatrixXd::Ones(1, 1));
}

TEST(Margins, ThirdOrderLagClosedForms) {
  // L = 1/(s+1)^3: phase -180 deg at w = sqrt 3 where |L| = 1/8: gain margin 8, no crossover.
  const LoopMargins m = siso_margins(third_order(1.0), minus_one());
  EXPECT_TRUE(m.closed_loop_stable);
  EXPECT_NEAR(m.gain_increase, 8.0, 1e-9);
  EXPECT_NEAR(m.gain_increase_frequency, std::sqrt(3.0), 1e-8);
  EXPECT_EQ(m.gain_decrease, 0.0);
  EXPECT_TRUE(std::isinf(m.phase));
  // L = 2/(s+1)^3: gain margin 4, crossover (1 + w^2)^(3/2) = 2, PM = pi - 3 atan(w_c).
  const LoopMargins m2 = siso_margins(third_order(2.0), minus_one());
  const double wc = std::sqrt(std::pow(2.0, 2.0 / 3.0) - 1.0);
  EXPECT_NEAR(m2.gain_increase, 4.0, 1e-9);
  EXPECT_NEAR(m2.phase_frequency, wc, 1e-8);
  EXPECT_NEAR(m2.phase, kPi - 3.0 * std::atan(wc), 1e-9);
  // Loop-at-a-time on a SISO loop is the SISO margin.
  const std::vector<LoopMargins> la = loop_at_a_time_margins(third_order(2.0), minus_one());
  ASSERT_EQ(la.size(), 1u);
  EXPECT_NEAR(la[0].gain_increase, 4.0, 1e-9);
  EXPECT_NEAR(la[0].phase, m2.phase, 1e-9);
  // Discrete (ZOH at h = 0.1): the gain margin moves but must match a closed-loop check.
  const StateSpace Pd = discretize(third_order(1.0), 0.1);
  const LoopMargins md = siso_margins(Pd, StateSpace::gain(-Eigen::MatrixXd::Ones(1, 1), 0.1));
  ASSERT_TRUE(std::isfinite(md.gain_increase));
  for (double f : {1.0 - 1e-6, 1.0 + 1e-6}) {
    const Counts c = closed_loop_counts(
        Pd, StateSpace::gain(-f * md.gain_increase * Eigen::MatrixXd::Ones(1, 1), 0.1));
    EXPECT_EQ(c.unstable > 0, f > 1.0) << f;
  }
}

TEST(Margins, UnstablePlantClosedForms) {
  // P = 1/(s - 1), K = -4: L = 4/(s - 1); closed loop s - 1 + 4k is stable for k > 1/4.
  const StateSpace P(Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                     Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1));
  const StateSpace K = StateSpace::gain(Eigen::MatrixXd::Constant(1, 1, -4.0));
  const LoopMargins m = siso_margins(P, K);
  EXPECT_NEAR(m.gain_decrease, 0.25, 1e-12);
  EXPECT_NEAR(m.gain_decrease_frequency, 0.0, 1e-12);
  EXPECT_TRUE(std::isinf(m.gain_increase));
  EXPECT_NEAR(m.phase_frequency, std::sqrt(15.0), 1e-8);
  EXPECT_NEAR(m.phase, std::atan(std::sqrt(15.0)), 1e-9);
  // S = (s - 1)/(s + 3): ||S - 1/2||_inf = 5/6 at w = 0, ||S||_inf = 1 (w -> inf).
  const DiskMargins d = disk_margins(P, K);
  EXPECT_NEAR(d.alpha, 1.2, 1e-8);
  EXPECT_NEAR(d.gain_low, 0.8 / 3.2, 1e-8);
  EXPECT_NEAR(d.gain_high, 3.2 / 0.8, 1e-8);
  EXPECT_NEAR(d.phase, 2.0 * std::atan(0.6), 1e-8);
  EXPECT_NEAR(d.return_difference, 1.0, 1e-6);
}

TEST(Margins, Uh60GainMarginsBracketStability) {
  const StateSpace P = models::uh60_plant(), K = test::uh60_companion_controller();
  const LoopMargins m = siso_margins(P, K);
  ASSERT_TRUE(m.closed_loop_stable);
  ASSERT_TRUE(std::isfinite(m.gain_increase));
  ASSERT_GT(m.gain_decrease, 0.0);  // the plant is unstable: too little gain destabilizes
  for (double k : {m.gain_increase, m.gain_decrease}) {
    for (double f : {1.0 - 1e-6, 1.0 + 1e-6}) {
      const StateSpace Kk(K.A(), K.B(), f * k * K.C(), f * k * K.D());
      const bool inside = f * k > m.gain_decrease && f * k < m.gain_increase;
      EXPECT_EQ(closed_loop_counts(P, Kk).unstable == 0, inside) << k << " " << f;
    }
  }
  const DiskMargins d = disk_margins(P, K);
  EXPECT_GT(d.alpha, 0.0);
  // SISO: sigma_min(I + L) = |1 + L| = |det(I + L)|, whose minimum the Nyquist sweep samples.
  const NyquistResult r = generalized_nyquist(P, K);
  EXPECT_LE(d.return_difference, r.min_abs_det * (1.0 + 1e-9));
  EXPECT_GE(d.return_difference, 0.99 * r.min_abs_det);
  EXPECT_GE(d.gain_low, m.gain_decrease);  // the disk gain range is inside the true one
  EXPECT_LE(d.gain_high, m.gain_increase);
}

TEST(Margins, DiagonalMimoLoopAtATime) {
  // plant diag(2/(s+1)^3, 1/(s-1)), K = diag(-1, -4): channels decouple.
  const StateSpace a = third_order(2.0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4, 4), B = Eigen::MatrixXd::Zero(4, 2),
                  C = Eigen::MatrixXd::Zero(2, 4);
  A.topLeftCorner(3, 3) = a.A();
  A(3, 3) = 1.0;
  B.block(0, 0, 3, 1) = a.B();
  B(3, 1) = 1.0;
  C.block(0, 0, 1, 3) = a.C();
  C(1, 3) = 1.0;
  const StateSpace P(A, B, C, Eigen::MatrixXd::Zero(2, 2));
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(2, 2);
  D(0, 0) = -1.0;
  D(1, 1) = -4.0;
  const std::vector<LoopMargins> m = loop_at_a_time_margins(P, StateSpace::gain(D));
  ASSERT_EQ(m.size(), 2u);
  EXPECT_NEAR(m[0].gain_increase, 4.0, 1e-8);
  EXPECT_NEAR(m[1].gain_decrease, 0.25, 1e-10);
  EXPECT_TRUE(std::isinf(m[1].gain_increase));
  const NyquistResult r = generalized_nyquist(P, StateSpace::gain(D));
  EXPECT_EQ(r.open_loop_unstable, 1);
  EXPECT_EQ(r.closed_loop_unstable, 0);
}

TEST(Nyquist, RejectsBadInput) {
  const StateSpace P = models::uh60_plant();
  EXPECT_THROW(generalized_nyquist(P, StateSpace::gain(Eigen::MatrixXd::Ones(2, 1))),
               InvalidArgument);
}

}  // namespace
}  // namespace keel
