// Circle criterion (synthesis/circle.hpp). Oracles: sectors computable by hand from closed-form
// Nyquist plots, agreement of the MIMO (KYP/Hamiltonian) and SISO (geometric) tests, the
// Nyquist gain margins (a constant gain in the sector must be stabilizing), and simulations of the
// UH-60 loop with nonlinearities inside and gains outside the certified sector.
#include "synthesis/circle.hpp"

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
#include "synthesis/nyquist.hpp"

namespace keel {
namespace {

// (s + 1)^-order with C scaled by k (plant), used with K = -1 so that L = k/(s + 1)^order.
StateSpace lag(int order, double k) {
  Eigen::MatrixXd A = -Eigen::MatrixXd::Identity(order, order);
  for (int i = 0; i + 1 < order; ++i) A(i, i + 1) = 1.0;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(order, 1), C = Eigen::MatrixXd::Zero(1, order);
  B(order - 1, 0) = 1.0;
  C(0, 0) = k;
  return StateSpace(A, B, C, Eigen::MatrixXd::Zero(1, 1));
}
StateSpace gain(double k, double h = 0.0) {
  return StateSpace::gain(Eigen::MatrixXd::Constant(1, 1, k), h);
}

TEST(Circle, FromZeroSectorOfLagsClosedForm) {
  // Re 1/(jw + 1)^2 = (1 - w^2)/(1 + w^2)^2 >= -1/8 (w^2 = 3): sector [0, 8).
  // Re 1/(jw + 1)^3 = (1 - 3 w^2)/(1 + w^2)^3 >= -1/4 (w = 1): sector [0, 4).
  for (auto [order, k] : {std::pair{2, 8.0}, std::pair{3, 4.0}}) {
    for (bool mimo : {true, false}) {
      const LargestSector s =
          largest_certified_sector(lag(order, 1.0), gain(-1.0), SectorFamily::FromZero, mimo);
      ASSERT_TRUE(s.exists);
      EXPECT_NEAR(s.parameter, k, 1e-4 * k) << order << " mimo " << mimo;
      EXPECT_EQ(s.sector.lower, 0.0);
    }
  }
  EXPECT_TRUE(circle_test(lag(3, 1.0), gain(-1.0), {0.0, 3.9}).certified);
  EXPECT_FALSE(circle_test(lag(3, 1.0), gain(-1.0), {0.0, 4.1}).certified);
  const CircleTestResult at = circle_test_siso(lag(3, 1.0), gain(-1.0), {0.0, 3.0});
  EXPECT_NEAR(at.min_margin, -0.25 + 1.0 / 3.0, 1e-9);
  EXPECT_NEAR(at.min_frequency, 1.0, 1e-4);
}

TEST(Circle, UnstablePlantAroundNominalClosedForm) {
  // L = 4/(s - 1): the Nyquist plot is the circle on the diameter [-4, 0], encircled once
  // counterclockwise; the disk on [-1/k1, -1/k2] lies inside iff k1 > 1/4: e < 3/4. Z =
  // (s - 1 + 4 k2)/(s - 1 + 4 k1) is SPR iff 4 k1 > 1 as well.
  const StateSpace P(Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                     Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1));
  for (bool mimo : {true, false}) {
    const LargestSector s =
        largest_certified_sector(P, gain(-4.0), SectorFamily::AroundNominal, mimo);
    ASSERT_TRUE(s.exists);
    EXPECT_NEAR(s.parameter, 0.75, 1e-5) << mimo;
    EXPECT_FALSE(largest_certified_sector(P, gain(-4.0), SectorFamily::FromZero, mimo).exists);
  }
  EXPECT_FALSE(circle_test(P, gain(-4.0), {0.2, 2.0}).lower_gain_stable);
}

TEST(Circle, Uh60MimoAndSisoTestsAgreeAndRespectGainMargins) {
  const StateSpace P = models::uh60_plant(), K = test::uh60_companion_controller();
  const LargestSector mimo = largest_certified_sector(P, K, SectorFamily::AroundNominal, true);
  const LargestSector siso = largest_certified_sector(P, K, SectorFamily::AroundNominal, false);
  ASSERT_TRUE(mimo.exists);
  ASSERT_TRUE(siso.exists);
  EXPECT_NEAR(mimo.parameter, siso.parameter, 1e-3 * siso.parameter);
  const LoopMargins m = siso_margins(P, K);
  // Constant gains are in the sector, so the sector lies inside the gain-margin interval.
  EXPECT_GE(mimo.sector.lower, m.gain_decrease);
  EXPECT_LE(mimo.sector.upper, m.gain_increase);
  // Unstable plant: no [0, k] sector.
  EXPECT_FALSE(largest_certified_sector(P, K, SectorFamily::FromZero, true).exists);
  // The discrete loop (ZOH plant, Tustin controller, h = 0.01 s): MIMO test works there too and
  // agrees with the SISO one.
  const StateSpace Pd = discretize(P, 0.01), Kd = discretize(K, 0.01, Discretization::Tustin);
  const LargestSector dm = largest_certified_sector(Pd, Kd, SectorFamily::AroundNominal, true);
  const LargestSector ds = largest_certified_sector(Pd, Kd, SectorFamily::AroundNominal, false);
  ASSERT_TRUE(dm.exists);
  EXPECT_NEAR(dm.parameter, ds.parameter, 1e-3 * ds.parameter);
}

TEST(Circle, Uh60SimulationInsideStableOutsideUnstable) {
  const StateSpace P = models::uh60_plant(), K = test::uh60_companion_controller();
  const LargestSector s = largest_certified_sector(P, K, SectorFamily::AroundNominal, true);
  ASSERT_TRUE(s.exists);
  const double e = 0.95 * s.parameter;
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6);
  x0(2) = 0.1;  // theta = 0.1 rad
  // Inside: a memoryless nonlinearity and a time-varying gain, both with phi(v)/v in
  // [1 - e, 1 + e].
  const InputNonlinearity wobble = [e](const Eigen::VectorXd& v, double) {
    return Eigen::VectorXd(v.array() * (1.0 + e * (v.array() / 0.01).cos()));
  };
  const InputNonlinearity switching = [e](const Eigen::VectorXd& v, double t) {
    return Eigen::VectorXd(v * (1.0 + e * (std::sin(3.0 * t) > 0 ? 1.0 : -1.0)));
  };
  for (const auto& phi : {wobble, switching}) {
    const NonlinearLoopSimulation sim = simulate_nonlinear_loop(P, K, phi, x0, 600.0);
    EXPECT_FALSE(sim.diverged);
    EXPECT_LT(sim.final_ratio, 1e-3);
  }
  // Outside: constant gains just beyond the gain margins (Nyquist) diverge.
  const LoopMargins m = siso_margins(P, K);
  for (double k : {1.02 * m.gain_increase, 0.98 * m.gain_decrease}) {
    const InputNonlinearity lin = [k](const Eigen::VectorXd& v, double) {
      return Eigen::VectorXd(k * v);
    };
    const NonlinearLoopSimulation sim = simulate_nonlinear_loop(P, K, lin, x0, 600.0);
    EXPECT_TRUE(sim.diverged || sim.final_ratio > 10.0) << k;
  }
  // The discrete loop at h = 0.01 s: inside the discrete certified sector, stable.
  const StateSpace Pd = discretize(P, 0.01), Kd = discretize(K, 0.01, Discretization::Tustin);
  const LargestSector sd = largest_certified_sector(Pd, Kd, SectorFamily::AroundNominal, true);
  const double ed = 0.95 * sd.parameter;
  const InputNonlinearity wobble_d = [ed](const Eigen::VectorXd& v, double) {
    return Eigen::VectorXd(v.array() * (1.0 + ed * (v.array() / 0.01).cos()));
  };
  const NonlinearLoopSimulation simd = simulate_nonlinear_loop(Pd, Kd, wobble_d, x0, 600.0);
  EXPECT_FALSE(simd.diverged);
  EXPECT_LT(simd.final_ratio, 1e-3);
}

TEST(Circle, QuadrotorMimoSectorImpliesStableConstantGains) {
  const models::AttitudeLqg lqg = models::hover_attitude_lqg();
  const LargestSector s =
      largest_certified_sector(lqg.plant, lqg.controller, SectorFamily::AroundNominal, true);
  ASSERT_TRUE(s.exists);
  // Every diagonal constant gain with entries in the sector is a sector member.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ud(s.sector.lower, s.sector.upper);
  for (int i = 0; i < 20; ++i) {
    Eigen::Vector3d d;  // drawn in sequence, last entry first (argument order is unspecified)
    for (int k = 2; k >= 0; --k) d(k) = ud(rng);
    const StateSpace& K = lqg.controller;
    const StateSpace Kd(K.A(), K.B(), d.asDiagonal() * K.C(), d.asDiagonal() * K.D());
    EXPECT_TRUE(test::stable_with_margin(form_closed_loop(lqg.plant, Kd), 0.0)) << d.transpose();
  }
  // Beyond the sector the test must fail.
  EXPECT_FALSE(
      circle_test(lqg.plant, lqg.controller, {1.0 - 1.01 * s.parameter, 1.0 + 1.01 * s.parameter})
          .certified);
}

TEST(Circle, RandomSisoLoopsMimoAgreesWithSiso) {
  std::mt19937 rng(99);
  int compared = 0;
  for (int attempt = 0; attempt < 60 && compared < 8; ++attempt) {
    const test::PlantController pc =
        test::random_stable_pair(rng, 1 + attempt % 4, 1, 1, 1 + attempt % 3, 0.0);
    const LargestSector a =
        largest_certified_sector(pc.plant, pc.controller, SectorFamily::AroundNominal, true);
    const LargestSector b =
        largest_certified_sector(pc.plant, pc.controller, SectorFamily::AroundNominal, false);
    ASSERT_EQ(a.exists, b.exists) << attempt;
    if (!a.exists) continue;
    ++compared;
    EXPECT_NEAR(a.parameter, b.parameter, 1e-3 * std::max(b.parameter, 1e-3)) << attempt;
  }
  EXPECT_GE(compared, 5);
}

TEST(Circle, RejectsBadSectors) {
  EXPECT_THROW(circle_test(lag(2, 1.0), gain(-1.0), {1.0, 1.0}), InvalidArgument);
  EXPECT_THROW(circle_test_siso(lag(2, 1.0), gain(-1.0), {-1.0, 1.0}), InvalidArgument);
}

}  // namespace
}  // namespace keel
