// Quadrotor attitude control: the rotational subsystem equals the minimal realization, the hover
// LQR is stabilizing, the integrator conserves the rotational energy of the torque-free motion,
// and the seed's initial condition settles in the nonlinear closed loop.
#include <gtest/gtest.h>

#include <cmath>

#include "base/error.hpp"
#include "models/quadrotor_control.hpp"
#include "synthesis/controllability.hpp"

namespace keel::models {
namespace {

TEST(QuadrotorControl, RotationalSubsystemIsTheMinimalRealization) {
  const QuadrotorParameters p;
  QuadrotorState X = QuadrotorState::Zero();
  X[kPhid] = 0.4;
  X[kPsid] = -0.9;
  const QuadrotorLinearization lin = linearize_quadrotor(X, hover_input(p), p);
  const StateSpace rot = rotational_subsystem(lin);
  const StateSpace minimal = minimal_realization(quadrotor_attitude_model(lin));
  ASSERT_EQ(rot.order(), 6);
  for (double w : {0.1, 1.0, 7.0, 40.0}) {
    const Eigen::MatrixXcd a = rot.frequency_response(w), b = minimal.frequency_response(w);
    EXPECT_LT((a - b).norm(), 1e-9 * b.norm()) << w;
  }
}

TEST(QuadrotorControl, HoverLqrStabilizesTheRotationalSubsystem) {
  const RiccatiSolution s = hover_attitude_lqr(QuadrotorParameters{});
  ASSERT_EQ(s.K.rows(), 3);
  ASSERT_EQ(s.K.cols(), 6);
  for (Eigen::Index k = 0; k < s.closed_loop_eigenvalues.size(); ++k) {
    EXPECT_LT(s.closed_loop_eigenvalues[k].real(), 0.0);
  }
  EXPECT_LT(s.relative_residual, 1e-12);
}

// With K = 0 (hover thrust only) the rotational motion is torque-free:
// d/dt (Jx phid^2 + Jy thetad^2 + Jz psid^2) = 2 phid thetad psid ((Jy - Jz) + (Jz - Jx) +
// (Jx - Jy)) = 0, so the Dormand-Prince solution must conserve it.
TEST(QuadrotorControl, TorqueFreeMotionConservesRotationalEnergy) {
  const QuadrotorParameters p;
  const QuadrotorState X0 = seed_initial_condition();
  QuadrotorSimulationOptions o;
  o.t_end = 5.0;
  o.abs_tolerance = o.rel_tolerance = 1e-11;
  const QuadrotorTrajectory tr = simulate_quadrotor(X0, Eigen::MatrixXd::Zero(3, 6), p, o);
  auto energy = [&](const QuadrotorState& X) {
    return p.Jx * X[kPhid] * X[kPhid] + p.Jy * X[kThetad] * X[kThetad] + p.Jz * X[kPsid] * X[kPsid];
  };
  const double e0 = energy(X0);
  double worst = 0.0;
  for (const QuadrotorState& X : tr.X) worst = std::max(worst, std::abs(energy(X) - e0) / e0);
  EXPECT_LT(worst, 1e-8);
  EXPECT_EQ(tr.t.size(), 501u);
}

// Seed initial condition (attitudes 0.5 rad, rates 0.5 rad/s): the nonlinear and the linear
// closed loop with the hover LQR bring every attitude within 1e-3 rad in under 4 s (measured
// 2.57 s, docs/quadrotor.md), also with the rotor speeds saturated at 316 rad/s.
TEST(QuadrotorControl, SeedInitialConditionSettles) {
  const QuadrotorParameters p;
  const RiccatiSolution lqr = hover_attitude_lqr(p);
  for (const bool linear : {false, true}) {
    for (const double sat : {0.0, 1e5}) {
      QuadrotorSimulationOptions o;
      o.linear = linear;
      o.max_omega_squared = sat;
      const QuadrotorTrajectory tr = simulate_quadrotor(seed_initial_condition(), lqr.K, p, o);
      EXPECT_TRUE(std::isfinite(tr.settling_time_1mrad)) << linear << " " << sat;
      EXPECT_LT(tr.settling_time_1mrad, 4.0) << linear << " " << sat;
      if (sat > 0) {
        for (const Eigen::Vector4d& w : tr.omega) EXPECT_LE(w.maxCoeff(), std::sqrt(sat) + 1e-9);
      }
    }
  }
  EXPECT_THROW(simulate_quadrotor(seed_initial_condition(), Eigen::MatrixXd::Zero(3, 5), p),
               InvalidArgument);
}

}  // namespace
}  // namespace keel::models
