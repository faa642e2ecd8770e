// The observer-based (LQG) attitude controller of the quadrotor: the separation principle (the
// closed loop is block triangular in the coordinates [x; x - x_hat], so its eigenvalues are those
// of A - B K and A - L C), the Kalman filter's Riccati equation and its closed form for the
// decoupled double integrators at hover, and the controller's structure and sign convention.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "base/error.hpp"
#include "models/quadrotor_control.hpp"
#include "models/quadrotor_lqg.hpp"
#include "synthesis/closed_loop.hpp"

namespace keel::models {
namespace {

// Greedy nearest matching of two spectra; the largest distance relative to max(1, |lambda|).
double spectrum_mismatch(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  EXPECT_EQ(a.size(), b.size());
  std::vector<bool> used(b.size(), false);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    Eigen::Index best = -1;
    double d = INFINITY;
    for (Eigen::Index j = 0; j < b.size(); ++j) {
      if (!used[j] && std::abs(a[i] - b[j]) < d) {
        d = std::abs(a[i] - b[j]);
        best = j;
      }
    }
    if (best < 0) return INFINITY;
    used[best] = true;
    worst = std::max(worst, d / std::max(1.0, std::abs(a[i])));
  }
  return worst;
}

TEST(QuadrotorLqg, ControllerIsTheObserverBasedCompensatorOfOrderSix) {
  const AttitudeLqg lqg = hover_attitude_lqg();
  const StateSpace& k = lqg.controller;
  ASSERT_EQ(k.order(), 6);
  ASSERT_EQ(k.inputs(), 3);   // phi, theta, psi
  ASSERT_EQ(k.outputs(), 3);  // u2, u3, u4
  EXPECT_FALSE(k.is_discrete());
  const StateSpace& g = lqg.plant;
  EXPECT_EQ((k.A() - (g.A() - g.B() * lqg.K - lqg.L * g.C())).norm(), 0.0);
  EXPECT_EQ((k.B() - lqg.L).norm(), 0.0);
  EXPECT_EQ((k.C() + lqg.K).norm(), 0.0);
  EXPECT_EQ(k.D().norm(), 0.0);
  // The state feedback is the hover LQR of docs/quadrotor.md.
  EXPECT_EQ((lqg.K - hover_attitude_lqr(QuadrotorParameters{}).K).norm(), 0.0);
}

TEST(QuadrotorLqg, ClosedLoopIsBlockTriangularInStateAndErrorCoordinates) {
  // With e = x - x_c, the loop x' = A x - B K x_c, x_c' = L C x + (A - B K - L C) x_c becomes
  // [x; e]' = [A - B K, B K; 0, A - L C] [x; e]: form_closed_loop must give exactly this when
  // the controller's output is added to the plant input (u = C_c x_c = -K x_c).
  const AttitudeLqg lqg = hover_attitude_lqg();
  const Eigen::MatrixXd Acl = form_closed_loop(lqg.plant, lqg.controller).A_cl();
  ASSERT_EQ(Acl.rows(), 12);
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(12, 12);  // [x; x_c] = S [x; e], S = S^-1
  S.topLeftCorner(6, 6).setIdentity();
  S.bottomLeftCorner(6, 6).setIdentity();
  S.bottomRightCorner(6, 6) = -Eigen::MatrixXd::Identity(6, 6);
  const Eigen::MatrixXd Ate = S * Acl * S;
  const StateSpace& g = lqg.plant;
  const double scale = Acl.norm();
  EXPECT_LT((Ate.topLeftCorner(6, 6) - (g.A() - g.B() * lqg.K)).norm(), 1e-13 * scale);
  EXPECT_LT((Ate.topRightCorner(6, 6) - g.B() * lqg.K).norm(), 1e-13 * scale);
  EXPECT_LT(Ate.bottomLeftCorner(6, 6).norm(), 1e-13 * scale);
  EXPECT_LT((Ate.bottomRightCorner(6, 6) - (g.A() - lqg.L * g.C())).norm(), 1e-13 * scale);
}

TEST(QuadrotorLqg, ClosedLoopEigenvaluesAreRegulatorAndEstimatorPoles) {
  const AttitudeLqg lqg = hover_attitude_lqg();
  const StateSpace& g = lqg.plant;
  const Eigen::MatrixXd Acl = form_closed_loop(g, lqg.controller).A_cl();
  Eigen::VectorXcd expected(12);
  expected << Eigen::MatrixXd(g.A() - g.B() * lqg.K).eigenvalues(),
      Eigen::MatrixXd(g.A() - lqg.L * g.C()).eigenvalues();
  const Eigen::VectorXcd cl = Acl.eigenvalues();
  EXPECT_LT(spectrum_mismatch(cl, expected), 1e-9);
  EXPECT_LT(spectrum_mismatch(expected, cl), 1e-9);
  for (Eigen::Index i = 0; i < cl.size(); ++i) EXPECT_LT(cl[i].real(), 0.0);
  // The Riccati solver's own record of eig(A - L C) agrees with the matrix.
  EXPECT_LT(spectrum_mismatch(lqg.estimator.closed_loop_eigenvalues, expected.tail(6)), 1e-9);
}

TEST(QuadrotorLqg, KalmanGainSolvesTheFilterRiccatiEquation) {
  // A P + P A^T - P C^T V^-1 C P + W = 0, P symmetric positive semidefinite, L = P C^T V^-1.
  const AttitudeLqg lqg = hover_attitude_lqg();
  const Eigen::MatrixXd& A = lqg.plant.A();
  const Eigen::MatrixXd& C = lqg.plant.C();
  const Eigen::MatrixXd& P = lqg.estimator.P;
  const Eigen::MatrixXd Vinv = lqg.V.inverse();
  const Eigen::MatrixXd quad = P * C.transpose() * Vinv * C * P;
  const Eigen::MatrixXd res = A * P + P * A.transpose() - quad + lqg.W;
  const double terms = 2.0 * (A * P).norm() + quad.norm() + lqg.W.norm();
  EXPECT_LT(res.norm() / terms, 1e-12);
  EXPECT_LT((P - P.transpose()).norm(), 1e-14 * P.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().minCoeff(), 0.0);
  EXPECT_LT((lqg.L - P * C.transpose() * Vinv).norm(), 1e-12 * lqg.L.norm());
}

TEST(QuadrotorLqg, KalmanGainHasTheDoubleIntegratorClosedForm) {
  // At hover each axis is a double integrator angle'' = tau/J measured as the angle. With rate
  // noise intensity q and measurement noise intensity r the filter Riccati equation has the
  // solution P = [sqrt2 q^1/4 r^3/4, sqrt(q r); sqrt(q r), sqrt2 q^3/4 r^1/4], so
  // L = [sqrt2 w; w^2] with w = (q / r)^1/4: estimator poles w (-1 +- j) / sqrt2.
  const QuadrotorParameters p;
  const AttitudeNoiseModel noise;
  const AttitudeLqg lqg = hover_attitude_lqg(p, noise);
  const double s_tau = noise.torque_rms * noise.torque_rms * noise.noise_period;
  const double r = noise.attitude_rms * noise.attitude_rms * noise.noise_period;
  const double J[3] = {p.Jx, p.Jy, p.Jz};
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(6, 3);
  for (int i = 0; i < 3; ++i) {
    const double w = std::pow(s_tau / (J[i] * J[i]) / r, 0.25);
    expected(2 * i, i) = std::sqrt(2.0) * w;
    expected(2 * i + 1, i) = w * w;
  }
  EXPECT_LT((lqg.L - expected).norm(), 1e-9 * expected.norm()) << lqg.L;
}

TEST(QuadrotorLqg, RejectsMismatchedGains) {
  const AttitudeLqg lqg = hover_attitude_lqg();
  EXPECT_THROW(observer_based_controller(lqg.plant, lqg.K.transpose(), lqg.L), InvalidArgument);
  EXPECT_THROW(observer_based_controller(lqg.plant, lqg.K, lqg.L.transpose()), InvalidArgument);
}

}  // namespace
}  // namespace keel::models
