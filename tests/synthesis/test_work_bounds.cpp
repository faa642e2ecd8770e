// Bounded work (issue 37): the simulation-length check (synthesis/simulation.hpp), the
// nonlinear-loop simulation at tiny and too long t_end (synthesis/circle.hpp), and the discrete
// Nyquist count of PI loops with an integrator at z = 1 (synthesis/nyquist.hpp). Oracles: the
// sample count floor(T / h) + 1 by arithmetic, the solution x0 exp(-2 t) of a scalar loop, and
// the Jury test / exact certificate of the characteristic polynomial.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "base/error.hpp"
#include "synthesis/circle.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/exact_stability.hpp"
#include "synthesis/nyquist.hpp"
#include "synthesis/simulation.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using Eigen::MatrixXd;
using test::message_of;

MatrixXd m1(double v) {
  return MatrixXd::Constant(1, 1, v);
}

TEST(SimulationSamples, CountsAndBound) {
  EXPECT_EQ(simulation_samples(20.0, 0.01, "run", "remedy"), 2001);
  EXPECT_EQ(simulation_samples(1.0, 1.0, "run", "remedy"), 2);
  // The bound itself: 499999 periods are 5 10^5 samples (accepted), 5 10^5 periods one more.
  EXPECT_EQ(kMaxSimulationPoints, 500000);
  EXPECT_EQ(simulation_samples(499999.0, 1.0, "run", "remedy"), kMaxSimulationPoints);
  const std::string msg =
      message_of([] { (void)simulation_samples(5e5, 1.0, "--h: the step run", "use X"); });
  EXPECT_EQ(msg,
            "--h: the step run of 5e+05 s at h = 1 s is 500001 samples (duration / h), above "
            "the bound of 500000 points per run; use X");
  // Points per sample count against the same bound: 5 10^4 samples x 10 fit, one more not.
  EXPECT_EQ(simulation_samples(49999.0, 1.0, "run", "remedy", 10), 50000);
  EXPECT_NE(message_of([] {
              (void)simulation_samples(50000.0, 1.0, "run", "r", 10);
            }).find("50001 samples x 10 points"),
            std::string::npos);
  // Counts that no integer type holds, and inputs that are not finite and > 0.
  EXPECT_NE(message_of([] { (void)simulation_samples(1e5, 1e-320, "run", "r"); }).find("inf"),
            std::string::npos);
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW((void)simulation_samples(bad, 0.01, "run", "r"), InvalidArgument);
    EXPECT_THROW((void)simulation_samples(10.0, bad, "run", "r"), InvalidArgument);
  }
}

TEST(SimulationSamples, RemedyGivesAPeriodThatFits) {
  // The remedy's sample time is accepted for the run it was made for; 1% less is not.
  for (double duration : {10.0, 20.0, 1e4, 0.37}) {
    for (long per : {1L, 10L}) {
      const std::string r = sample_time_remedy(duration, per);
      const std::string head =
          "use a sample time (--h, or the case file's sample_time) of at least ";
      ASSERT_EQ(r.rfind(head, 0), 0u) << r;
      const double h = std::stod(r.substr(head.size()));
      EXPECT_NO_THROW((void)simulation_samples(duration, h, "run", r, per)) << r;
      EXPECT_THROW((void)simulation_samples(duration, 0.99 * h, "run", r, per), InvalidArgument)
          << r;
    }
  }
}

// Plant x' = -x + u, y = x; static controller u = -y (D = -1): x' = -2 x, x(t) = x0 e^{-2t}.
TEST(NonlinearLoop, TinyAndOrdinaryEndTimes) {
  const StateSpace plant(m1(-1.0), m1(1.0), m1(1.0), m1(0.0));
  const StateSpace gain(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(1, 0), m1(-1.0));
  const InputNonlinearity identity = [](const Eigen::VectorXd& v, double) { return v; };
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(1, 0.1);
  // Before: SIGSEGV for t_end below about 1e-13 s (odeint's absolute time epsilon).
  for (double t_end : {1e-14, 1e-100, 1e-320, 1.0, 3.0}) {
    const NonlinearLoopSimulation s = simulate_nonlinear_loop(plant, gain, identity, x0, t_end);
    ASSERT_EQ(s.t.size(), 601u) << t_end;
    EXPECT_EQ(s.t.front(), 0.0);
    EXPECT_EQ(s.t.back(), t_end);
    EXPECT_NEAR(s.final_ratio, std::exp(-2.0 * t_end), 1e-8) << t_end;
    EXPECT_NEAR(s.state_norm[300], 0.1 * std::exp(-2.0 * s.t[300]), 1e-9) << t_end;
  }
}

TEST(NonlinearLoop, DiscreteRunLengthRefusedBeforeTheWork) {
  // x[k+1] = 0.5 x[k] + u, u = -0.1 y.
  const StateSpace plant(m1(0.5), m1(1.0), m1(1.0), m1(0.0), 1e-9);
  const StateSpace gain(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(1, 0), m1(-0.1), 1e-9);
  const InputNonlinearity identity = [](const Eigen::VectorXd& v, double) { return v; };
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(1, 1.0);
  // 600 s at 1e-9 s is 6e11 steps: refused at once (before: minutes of stepping).
  const std::string msg =
      message_of([&] { (void)simulate_nonlinear_loop(plant, gain, identity, x0, 600.0); });
  EXPECT_EQ(msg.rfind("--t-end: the simulation of 600 s at h = 1e-09 s is 600000000001 samples", 0),
            0u)
      << msg;
  EXPECT_NE(msg.find("give --t-end of at most 0.000499 s"), std::string::npos) << msg;
  EXPECT_THROW(check_nonlinear_run_length(5e-4, 1e-9), InvalidArgument);  // 5 10^5 + 1 samples
  EXPECT_NO_THROW(check_nonlinear_run_length(0.000499, 1e-9));
  EXPECT_NO_THROW(check_nonlinear_run_length(1e5, 0.0));  // continuous: adaptive steps
  // Within the bound: x[k] = 0.4^k, at t = 1e-7 s (100 steps) 0.4^100.
  const NonlinearLoopSimulation s = simulate_nonlinear_loop(plant, gain, identity, x0, 1e-7, 101);
  EXPECT_NEAR(s.state_norm.back(), std::pow(0.4, 100), 1e-50);
}

// Discrete PI loops, negative feedback: plant b / (z - p), controller kp + ki / (z - 1) (in keel's
// convention u = -K y: the controller state space carries the minus sign). Characteristic
// polynomial (z - 1)(z - p) + b (kp (z - 1) + ki) = z^2 + a1 z + a0, a1 = b kp - 1 - p,
// a0 = p - b kp + b ki; Jury: stable iff |a0| < 1, 1 + a1 + a0 > 0, 1 - a1 + a0 > 0, else the
// number of roots outside the unit circle is counted from the quadratic formula.
struct Pi {
  double b, p, kp, ki, h;
};

int jury_unstable_roots(const Pi& c) {
  const double a1 = c.b * c.kp - 1.0 - c.p, a0 = c.p - c.b * c.kp + c.b * c.ki;
  if (std::abs(a0) < 1.0 && 1.0 + a1 + a0 > 0.0 && 1.0 - a1 + a0 > 0.0) return 0;
  const std::complex<double> d = std::sqrt(std::complex<double>(a1 * a1 - 4.0 * a0));
  int n = 0;
  for (const std::complex<double> z : {(-a1 + d) / 2.0, (-a1 - d) / 2.0}) n += std::abs(z) > 1.0;
  return n;
}

TEST(DiscreteNyquist, PiLoopsWithAnIntegratorAtZEqualsOne) {
  int tested = 0, unstable_loops = 0;
  for (double h : {0.1, 0.01}) {
    for (double kp : {0.5, 2.0, 30.0, 300.0}) {
      for (double ki : {0.1, 3.0, 100.0}) {
        const Pi c{h, 1.0 - h, kp, ki * h, h};  // plant h / (z - (1 - h)): a sampled 1/(s + 1)
        const StateSpace plant(m1(c.p), m1(1.0), m1(c.b), m1(0.0), h);
        const StateSpace pi(m1(1.0), m1(1.0), m1(-c.ki), m1(-c.kp), h);
        const int want = jury_unstable_roots(c);
        // Skip loops within 1e-9 of the boundary, where neither count is meaningful.
        const double a1 = c.b * c.kp - 1.0 - c.p, a0 = c.p - c.b * c.kp + c.b * c.ki;
        if (std::min({std::abs(1.0 - std::abs(a0)), std::abs(1.0 + a1 + a0),
                      std::abs(1.0 - a1 + a0)}) < 1e-9) {
          continue;
        }
        NyquistResult ny;
        ASSERT_NO_THROW(ny = generalized_nyquist(plant, pi)) << h << " " << kp << " " << ki;
        EXPECT_EQ(ny.open_loop_boundary, 1);
        EXPECT_EQ(ny.open_loop_unstable, 0);
        EXPECT_TRUE(ny.reliable);
        EXPECT_EQ(ny.closed_loop_unstable, want) << h << " " << kp << " " << ki;
        // The exact certificate of the same loop agrees.
        EXPECT_EQ(certify_closed_loop(form_closed_loop(plant, pi)).stable, want == 0);
        // The margins and the circle tests evaluate L on the unit circle: never at the pole.
        EXPECT_NO_THROW((void)siso_margins(plant, pi));
        EXPECT_NO_THROW((void)largest_certified_sector(plant, pi, SectorFamily::FromZero, true));
        EXPECT_NO_THROW(
            (void)largest_certified_sector(plant, pi, SectorFamily::AroundNominal, false));
        ++tested;
        unstable_loops += want > 0;
      }
    }
  }
  EXPECT_EQ(tested, 24);
  EXPECT_EQ(unstable_loops, 11);  // by the Jury test: the family has both kinds
}

TEST(DiscreteNyquist, DoubleIntegratorAtZEqualsOne) {
  // Plant (z + 0.5) / ((z - 1)(z - 0.5)), controller (0.3 z - 0.2) / (z - 1): characteristic
  // z^3 - 2.2 z^2 + 1.95 z - 0.6, stable by Jury (P(1) = 0.15, -P(-1) = 5.75, |a0| = 0.6,
  // |a0^2 - 1| = 0.64 > |a0 a2 - a1| = 0.63). Before: the circle test evaluated L at z = 1.
  MatrixXd A(2, 2), B(2, 1), C(1, 2);
  A << 1.5, -0.5, 1.0, 0.0;  // controllable companion of z^2 - 1.5 z + 0.5
  B << 1.0, 0.0;
  C << 1.0, 0.5;
  const StateSpace plant(A, B, C, MatrixXd::Zero(1, 1), 0.1);
  // (0.3 z - 0.2) / (z - 1) = 0.3 + 0.1 / (z - 1); u = -K y.
  const StateSpace k(m1(1.0), m1(1.0), m1(-0.1), m1(-0.3), 0.1);
  const NyquistResult ny = generalized_nyquist(plant, k);
  EXPECT_EQ(ny.open_loop_boundary, 2);
  EXPECT_TRUE(ny.reliable);
  EXPECT_EQ(ny.closed_loop_unstable, 0);
  EXPECT_TRUE(certify_closed_loop(form_closed_loop(plant, k)).stable);
  EXPECT_NO_THROW((void)largest_certified_sector(plant, k, SectorFamily::FromZero, true));
  EXPECT_NO_THROW((void)largest_certified_sector(plant, k, SectorFamily::AroundNominal, false));
}

}  // namespace
}  // namespace keel
