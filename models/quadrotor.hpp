// Quadrotor 6-DOF model (seed sections 1-3 and 4.3, with the corrections of
// docs/references.md section 2; docs/quadrotor.md lists the differences from the seed).
//
// State X = [x xd y yd z zd phi phid theta thetad psi psid] (m, m/s, rad, rad/s; z up), inputs
// u = [u1 u2 u3 u4]: total thrust u1 (N), the roll and pitch thrust differences u2, u3 (N; the
// torques are l u2, l u3) and the yaw torque u4 (N m). Rotor i gives thrust b Omega_i^2 and drag
// torque d Omega_i^2 (Omega in rad/s).
#pragma once

#include <cmath>

#include "synthesis/eigen.hpp"

#include "synthesis/state_space.hpp"

namespace keel::models {

struct QuadrotorParameters {
  double l = 0.3;      ///< arm length, m (seed 4.3)
  double Jx = 0.0158;  ///< roll inertia, kg m^2 (seed 4.3)
  double Jy = 0.0154;  ///< pitch inertia, kg m^2 (seed 4.3)
  double Jz = 0.0309;  ///< yaw inertia, kg m^2 (seed 4.3)
  double m = 0.6;      ///< mass, kg (seed 4.3)
  double g = 9.81;     ///< gravity, m/s^2
  double b = 3.13e-5;  ///< thrust factor, N s^2 (not in the seed; OS4-class default)
  double d = 7.5e-7;   ///< drag factor, N m s^2 (not in the seed; OS4-class default)
};

using QuadrotorState = Eigen::Matrix<double, 12, 1>;
using QuadrotorInput = Eigen::Vector4d;

/// State indices.
enum QuadrotorIndex : int {
  kX = 0,
  kXd,
  kY,
  kYd,
  kZ,
  kZd,
  kPhi,
  kPhid,
  kTheta,
  kThetad,
  kPsi,
  kPsid
};

/// Xdot = f(X, u), templated on the scalar so that Jacobians come from automatic
/// differentiation (docs/references.md section 2):
///   xdd = (c phi s theta c psi + s phi s psi) u1/m,  ydd = (c phi s theta s psi - s phi c psi)
///   u1/m, zdd = -g + c phi c theta u1/m, phidd = thetad psid (Jy - Jz)/Jx + l u2/Jx,  thetadd =
///   phid psid (Jz - Jx)/Jy + l u3/Jy, psidd = phid thetad (Jx - Jy)/Jz + u4/Jz.
template <class S>
Eigen::Matrix<S, 12, 1> quadrotor_dynamics(const Eigen::Matrix<S, 12, 1>& X,
                                           const Eigen::Matrix<S, 4, 1>& u,
                                           const QuadrotorParameters& p) {
  using std::cos;
  using std::sin;
  const S cphi = cos(X[kPhi]), sphi = sin(X[kPhi]), cth = cos(X[kTheta]), sth = sin(X[kTheta]);
  const S cpsi = cos(X[kPsi]), spsi = sin(X[kPsi]);
  Eigen::Matrix<S, 12, 1> f;
  f[kX] = X[kXd];
  f[kXd] = (cphi * sth * cpsi + sphi * spsi) * u[0] / p.m;
  f[kY] = X[kYd];
  f[kYd] = (cphi * sth * spsi - sphi * cpsi) * u[0] / p.m;
  f[kZ] = X[kZd];
  f[kZd] = -p.g + cphi * cth * u[0] / p.m;
  f[kPhi] = X[kPhid];
  f[kPhid] = X[kThetad] * X[kPsid] * ((p.Jy - p.Jz) / p.Jx) + p.l * u[1] / p.Jx;
  f[kTheta] = X[kThetad];
  f[kThetad] = X[kPhid] * X[kPsid] * ((p.Jz - p.Jx) / p.Jy) + p.l * u[2] / p.Jy;
  f[kPsi] = X[kPsid];
  f[kPsid] = X[kPhid] * X[kThetad] * ((p.Jx - p.Jy) / p.Jz) + u[3] / p.Jz;
  return f;
}

/// The linear map u = M Omega^2 of seed eq. 2 (rows u1..u4, columns rotors 1..4).
Eigen::Matrix4d rotor_mixing_matrix(const QuadrotorParameters& p);

/// u from the squared rotor speeds Omega_i^2 (rad^2/s^2), seed eq. 2:
/// u1 = b sum, u2 = b (O4^2 - O2^2), u3 = b (O3^2 - O1^2), u4 = d (O2^2 + O4^2 - O1^2 - O3^2).
QuadrotorInput rotor_inputs(const Eigen::Vector4d& omega_squared, const QuadrotorParameters& p);
/// The inverse: squared rotor speeds for u. Throws InvalidArgument naming the rotor when a
/// squared speed would be negative (u not reachable with positive thrusts).
Eigen::Vector4d rotor_speeds_squared(const QuadrotorInput& u, const QuadrotorParameters& p);

/// Hover input at any attitude-free equilibrium: u = (m g, 0, 0, 0).
QuadrotorInput hover_input(const QuadrotorParameters& p);

/// Jacobians of f at (X_e, u_e) by forward-mode automatic differentiation (Eigen AutoDiff).
struct QuadrotorLinearization {
  Eigen::Matrix<double, 12, 12> A;
  Eigen::Matrix<double, 12, 4> B;
};
QuadrotorLinearization linearize_quadrotor(const QuadrotorState& X_e, const QuadrotorInput& u_e,
                                           const QuadrotorParameters& p);

/// The linearization as a state-space model with the attitudes (phi, theta, psi) as outputs and
/// u2..u4 as inputs (continuous, 12 states); minimal_realization of it leaves the 6-state
/// rotational subsystem (seed eq. 9).
StateSpace quadrotor_attitude_model(const QuadrotorLinearization& lin);

}  // namespace keel::models
