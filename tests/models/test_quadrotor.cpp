// Quadrotor model: AD Jacobians against central differences, the coupling terms of
// docs/references.md section 2, the rotor-speed mapping, and the order-6 minimal rotational
// subsystem.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "base/error.hpp"
#include "models/quadrotor.hpp"
#include "synthesis/controllability.hpp"

namespace keel::models {
namespace {

QuadrotorState random_state(std::mt19937& rng) {
  std::uniform_real_distribution<double> rate(-2.0, 2.0), angle(-0.6, 0.6), pos(-5.0, 5.0);
  QuadrotorState X;
  for (int i : {kX, kXd, kY, kYd, kZ, kZd}) X[i] = pos(rng);
  for (int i : {kPhi, kTheta, kPsi}) X[i] = angle(rng);
  for (int i : {kPhid, kThetad, kPsid}) X[i] = rate(rng);
  return X;
}

TEST(Quadrotor, AutodiffJacobiansMatchCentralDifferences) {
  const QuadrotorParameters p;
  std::mt19937 rng(90);
  std::uniform_real_distribution<double> du(-0.5, 0.5);
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const QuadrotorState X = random_state(rng);
    double d[4];  // drawn in sequence, last entry first (argument order is unspecified)
    for (int k = 3; k >= 0; --k) d[k] = du(rng);
    const QuadrotorInput u = hover_input(p) + QuadrotorInput(d[0], d[1], d[2], d[3]);
    const QuadrotorLinearization lin = linearize_quadrotor(X, u, p);
    const double h = 1e-6;
    for (int j = 0; j < 16; ++j) {
      QuadrotorState Xp = X, Xm = X;
      QuadrotorInput up = u, um = u;
      if (j < 12) {
        Xp[j] += h;
        Xm[j] -= h;
      } else {
        up[j - 12] += h;
        um[j - 12] -= h;
      }
      const Eigen::Matrix<double, 12, 1> fd =
          (quadrotor_dynamics<double>(Xp, up, p) - quadrotor_dynamics<double>(Xm, um, p)) / (2 * h);
      const Eigen::Matrix<double, 12, 1> ad = j < 12
                                                  ? Eigen::Matrix<double, 12, 1>(lin.A.col(j))
                                                  : Eigen::Matrix<double, 12, 1>(lin.B.col(j - 12));
      worst = std::max(worst, (fd - ad).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-7);
}

// docs/references.md section 2: the gyroscopic coupling terms of the linearization.
TEST(Quadrotor, CouplingTermsAreTheGyroscopicProducts) {
  const QuadrotorParameters p;
  QuadrotorState X = QuadrotorState::Zero();
  X[kPhid] = 0.7;
  X[kThetad] = -1.3;
  X[kPsid] = 1.9;
  const QuadrotorLinearization lin = linearize_quadrotor(X, hover_input(p), p);
  const double ax = (p.Jy - p.Jz) / p.Jx, ay = (p.Jz - p.Jx) / p.Jy, az = (p.Jx - p.Jy) / p.Jz;
  EXPECT_DOUBLE_EQ(lin.A(kPhid, kThetad), X[kPsid] * ax);
  EXPECT_DOUBLE_EQ(lin.A(kPhid, kPsid), X[kThetad] * ax);
  EXPECT_DOUBLE_EQ(lin.A(kThetad, kPhid), X[kPsid] * ay);
  EXPECT_DOUBLE_EQ(lin.A(kThetad, kPsid), X[kPhid] * ay);
  EXPECT_DOUBLE_EQ(lin.A(kPsid, kPhid), X[kThetad] * az);
  EXPECT_DOUBLE_EQ(lin.A(kPsid, kThetad), X[kPhid] * az);
  // Inputs: l/Jx, l/Jy, 1/Jz on the rate rows; u1/m through the attitude at hover.
  EXPECT_DOUBLE_EQ(lin.B(kPhid, 1), p.l / p.Jx);
  EXPECT_DOUBLE_EQ(lin.B(kThetad, 2), p.l / p.Jy);
  EXPECT_DOUBLE_EQ(lin.B(kPsid, 3), 1.0 / p.Jz);
  EXPECT_DOUBLE_EQ(lin.B(kZd, 0), 1.0 / p.m);
  EXPECT_NEAR(lin.A(kXd, kTheta), p.g, 1e-15);  // xdd = g theta at hover, psi = 0
  EXPECT_NEAR(lin.A(kYd, kPhi), -p.g, 1e-15);   // ydd = -g phi
}

TEST(Quadrotor, RotorMappingRoundTripAndInfeasibleInputs) {
  const QuadrotorParameters p;
  const Eigen::Vector4d o2(3.0e4, 3.2e4, 2.9e4, 3.1e4);
  const QuadrotorInput u = rotor_inputs(o2, p);
  EXPECT_NEAR(u[0], p.b * 12.2e4, 1e-12);
  EXPECT_NEAR(u[1], p.b * (3.1e4 - 3.2e4), 1e-12);
  EXPECT_LT((rotor_speeds_squared(u, p) - o2).norm(), 1e-8 * o2.norm());
  // Hover: all four rotors at m g / (4 b).
  const Eigen::Vector4d hover = rotor_speeds_squared(hover_input(p), p);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(hover[i], p.m * p.g / (4 * p.b), 1e-8);
  // A roll command larger than the thrust can give: rotor 2 would need a negative Omega^2.
  EXPECT_THROW(rotor_speeds_squared(QuadrotorInput(1.0, 2.0, 0.0, 0.0), p), InvalidArgument);
}

// From the 12-state linearization with the attitudes as outputs and u2..u4 as inputs, the
// staircase algorithm leaves the 6-state rotational subsystem (seed eq. 9): x, y, z and their
// rates are either unreachable from u2..u4 or unobservable in the attitudes.
TEST(Quadrotor, MinimalAttitudeModelHasOrderSix) {
  const QuadrotorParameters p;
  std::mt19937 rng(91);
  for (int trial = 0; trial < 5; ++trial) {
    QuadrotorState X = QuadrotorState::Zero();
    if (trial > 0) {
      const QuadrotorState r = random_state(rng);
      for (int i : {kPhid, kThetad, kPsid}) X[i] = r[i];
    }
    const StateSpace full = quadrotor_attitude_model(linearize_quadrotor(X, hover_input(p), p));
    ASSERT_EQ(full.order(), 12);
    EXPECT_EQ(minimal_realization(full).order(), 6) << "trial " << trial;
  }
}

}  // namespace
}  // namespace keel::models
