// Envelope sweep and gain schedule of the quadrotor attitude LQR (docs/quadrotor-envelope.md).
//
// The sweep varies ONE rotational state of the operating point at a time (phi, phid, theta,
// thetad, psi, psid; the others at hover), linearizes the nonlinear model there
// (linearize_quadrotor at (X_e, hover_input)), takes the rotational subsystem and designs an LQR
// with the default weights. A non-zero rate is not an equilibrium of the full model: with one
// rate non-zero the rate equations are in steady spin (every product of two rates vanishes) but
// the angle that rate drives keeps moving, so X_e is a point on a trajectory and the
// linearization there is a local (frozen) model about that point. The regulator is still
// u = u_hover + [0; -K x_r], driving x_r to zero.
//
// Stability margins of the state-feedback loop broken at the plant input,
// L(s) = K (sI - A)^-1 B (3 x 3):
//   alpha   = inf_w sigma_min(I + L(jw)) (= 1 / ||S_i||_inf, S_i = (I + L)^-1): the closed loop
//             stays stable for every input perturbation u -> (I + Delta)^-1 u with
//             ||Delta||_2 < alpha, in particular simultaneous independent channel gains in
//             (1/(1+alpha), 1/(1-alpha)) or phases within +-2 asin(alpha/2);
//   alpha_R = inf_w sigma_min(R^1/2 (I + L(jw)) R^-1/2): the same for the R-weighted loop. The
//             LQR return-difference inequality (I + L)^H R (I + L) >= R gives alpha_R >= 1;
//             since diagonal perturbations commute with R^1/2 (R diagonal), alpha_R >= 1 means
//             channel gains in (1/2, inf) and phases within +-60 deg simultaneously.
//   per input channel i (the other two loops closed), l_i(s) = K_i (sI - A + B_-i K_-i)^-1 B_i:
//             the disk value alpha_i = inf_w |1 + l_i(jw)| (1 + l_i = 1 / [(I + L)^-1]_ii, so
//             alpha_R >= 1 implies alpha_i >= 1) and the classical phase margin
//             180 deg - |arg l_i(j w_c)| at the gain crossovers |l_i(j w_c)| = 1 (the smallest
//             phase change of either sign that moves l_i(j w_c) onto -1).
// Infima are over a log-spaced frequency grid plus the limit w -> inf (where L = 0, so
// sigma = 1).
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "synthesis/eigen.hpp"

#include "models/quadrotor.hpp"
#include "models/quadrotor_control.hpp"
#include "synthesis/riccati.hpp"

namespace keel::models {

/// The rotational states x_r = [phi phid theta thetad psi psid] as indices of X.
constexpr std::array<int, 6> kRotationalStates{kPhi, kPhid, kTheta, kThetad, kPsi, kPsid};
/// Their names, in x_r order.
constexpr std::array<const char*, 6> kRotationalNames{"phi",    "phid", "theta",
                                                      "thetad", "psi",  "psid"};
/// True for the rates (x_r indices 1, 3, 5).
constexpr bool is_rate_axis(int axis) {
  return axis % 2 == 1;
}

/// The six gyroscopic coupling entries of the rotational A (x_r order), in this order:
/// d(phidd)/d(thetad) = A(1,3), d(phidd)/d(psid) = A(1,5), d(thetadd)/d(phid) = A(3,1),
/// d(thetadd)/d(psid) = A(3,5), d(psidd)/d(phid) = A(5,1), d(psidd)/d(thetad) = A(5,3).
constexpr std::array<std::array<int, 2>, 6> kCouplingEntries{
    {{1, 3}, {1, 5}, {3, 1}, {3, 5}, {5, 1}, {5, 3}}};
constexpr std::array<const char*, 6> kCouplingNames{"dphidd/dthetad", "dphidd/dpsid",
                                                    "dthetadd/dphid", "dthetadd/dpsid",
                                                    "dpsidd/dphid",   "dpsidd/dthetad"};
std::array<double, 6> coupling_terms(const Eigen::MatrixXd& A_rot);

struct EnvelopeOptions {
  double angle_limit = 0.6;  ///< rad: phi, theta, psi swept over [-angle_limit, angle_limit]
  double rate_limit = 2.0;   ///< rad/s: phid, thetad, psid swept over [-rate_limit, rate_limit]
  /// Grid points per axis, evenly spaced, odd >= 3 so that hover (0) is a node.
  int points = 13;
  /// Frequency grid of the margins: `frequencies` log-spaced points in [w_min, w_max] rad/s.
  double w_min = 1e-3, w_max = 1e3;
  int frequencies = 2000;
  Eigen::MatrixXd Q = default_attitude_q();  ///< LQR state weight (6 x 6)
  Eigen::MatrixXd R = default_attitude_r();  ///< LQR input weight (3 x 3, diagonal)
};

/// `points` evenly spaced values in [-limit, limit] (the middle one exactly 0).
std::vector<double> envelope_grid(double limit, int points);
/// `n` log-spaced frequencies from w_min to w_max (rad/s), both included.
std::vector<double> log_frequency_grid(double w_min, double w_max, int n);

struct ChannelMargins {
  double alpha = 0.0;            ///< inf_w |1 + l_i(jw)|
  double alpha_frequency = 0.0;  ///< rad/s where attained (inf: the limit w -> inf)
  /// Classical phase margin 180 - |arg l_i(j w_c)| (deg, in [0, 180]) at the lowest-margin gain
  /// crossover w_c; inf if |l_i| never
  /// crosses 1 on the grid. Crossovers located by linear interpolation of log|l_i| in log w.
  double phase_margin_deg = std::numeric_limits<double>::infinity();
  double crossover_frequency = std::numeric_limits<double>::quiet_NaN();  ///< rad/s
};

struct LoopMargins {
  double alpha = 0.0;                    ///< inf_w sigma_min(I + L(jw))
  double alpha_frequency = 0.0;          ///< rad/s where attained (inf: the limit w -> inf)
  double alpha_weighted = 0.0;           ///< inf_w sigma_min(R^1/2 (I + L(jw)) R^-1/2)
  double gain_margin_low = 0.0;          ///< 1/(1 + alpha)
  double gain_margin_high = 0.0;         ///< 1/(1 - alpha), inf for alpha >= 1
  double phase_margin_deg = 0.0;         ///< 2 asin(min(alpha, 2)/2) in degrees
  std::vector<ChannelMargins> channels;  ///< per input (u2, u3, u4)
};

/// Margins of u = -K x on x' = A x + B u (A n x n, B n x m, K m x n, R m x m diagonal positive)
/// over the frequency grid w (rad/s, positive). Throws InvalidArgument on bad sizes.
LoopMargins state_feedback_margins(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                   const Eigen::MatrixXd& K, const Eigen::MatrixXd& R,
                                   const std::vector<double>& w);

struct EnvelopePoint {
  int axis = 0;          ///< the x_r index that is varied (0..5, kRotationalNames)
  double value = 0.0;    ///< its value at this point (rad or rad/s)
  QuadrotorState X_e;    ///< the operating point (hover except state kRotationalStates[axis])
  Eigen::MatrixXd A, B;  ///< rotational subsystem of the linearization at (X_e, hover_input)
  std::array<double, 6> coupling{};  ///< coupling_terms(A)
  double open_loop_abscissa = 0.0;   ///< max Re eig(A)
  RiccatiSolution lqr;               ///< K, P, eig(A - B K), CARE residual
  double spectral_abscissa = 0.0;    ///< max Re eig(A - B K)
  double min_damping = 0.0;          ///< min over eig(A - B K) of -Re(lambda)/|lambda|
  LoopMargins margins;
  /// The fixed hover gain applied to this point's linearization: max Re eig(A - B K_hover) and
  /// the margins of L = K_hover (sI - A)^-1 B (how much a schedule could add at all).
  double hover_gain_abscissa = 0.0;
  LoopMargins hover_gain_margins;
};

struct EnvelopeSweep {
  EnvelopeOptions options;
  std::vector<double> frequencies;  ///< the margin frequency grid (rad/s)
  RiccatiSolution hover;            ///< the LQR at hover (X_e = 0)
  /// Per swept axis (x_r order), the grid points in increasing value.
  std::array<std::vector<EnvelopePoint>, 6> axes;
};

/// The one-state-at-a-time sweep. Throws InvalidArgument for bad options, NumericalError if an
/// LQR cannot be designed.
EnvelopeSweep sweep_quadrotor_envelope(const QuadrotorParameters& p,
                                       const EnvelopeOptions& options = {});

/// K as a function of the operating point, from one-axis grids:
///   K(X) = K_hover + sum_i (K_i(X_i) - K_hover),
/// K_i piecewise-linear in the value of rotational state i along its grid, clamped at the grid
/// ends (no extrapolation). Exact at the sweep points (one state off hover); between them and
/// with several states off hover at once it is an interpolation/superposition rule, not the LQR
/// of the linearization there. An axis with no grid contributes nothing.
struct GainSchedule {
  struct Axis {
    std::vector<double> values;      ///< strictly increasing
    std::vector<Eigen::MatrixXd> K;  ///< 3 x 6 gains at the values
  };
  Eigen::MatrixXd K_hover;   ///< 3 x 6
  std::array<Axis, 6> axes;  ///< x_r order (kRotationalNames)

  /// K(X), 3 x 6 on x_r. Throws InvalidArgument for an inconsistent schedule.
  Eigen::MatrixXd gain(const QuadrotorState& X) const;
  /// The interpolated K_i(x) of one axis (clamped).
  Eigen::MatrixXd axis_gain(int axis, double x) const;
};

/// The schedule of a sweep: the grid gains of every axis.
GainSchedule make_gain_schedule(const EnvelopeSweep& sweep);

/// Figures of a closed-loop trajectory. The integrals use the trapezoidal rule on the stored
/// samples (output_step apart).
struct TrajectoryMetrics {
  double settling_time_1mrad = 0.0;  ///< as QuadrotorTrajectory
  double peak_attitude = 0.0;        ///< max over t of max(|phi|, |theta|, |psi|), rad
  double peak_rate = 0.0;            ///< max over t of max(|phid|, |thetad|, |psid|), rad/s
  double lqr_cost = 0.0;             ///< int x_r^T Q x_r + v^T R v dt, v = u_{2..4} (applied)
  double control_effort = 0.0;       ///< int |v|^2 dt (N^2 s, with u4 in N m)
  double peak_rotor_speed = 0.0;     ///< max Omega_i, rad/s
  /// min over t and rotors of the Omega_i^2 the applied u needs (rad^2/s^2); negative means the
  /// (unsaturated) command asks a rotor for negative thrust, which a real rotor cannot give.
  double min_omega_squared = 0.0;
};
TrajectoryMetrics trajectory_metrics(const QuadrotorTrajectory& tr, const Eigen::MatrixXd& Q,
                                     const Eigen::MatrixXd& R, const QuadrotorParameters& p);

/// Initial condition with phi = theta = psi = attitude (rad), all three rates = rate (rad/s).
QuadrotorState attitude_initial_condition(double attitude, double rate);

}  // namespace keel::models
