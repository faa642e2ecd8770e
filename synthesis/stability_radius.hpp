// Real stability radius of a closed loop under unstructured real perturbations of the controller
// parameters (Qiu, Bernhardsson, Rantzer, Davison, Young, Doyle, Automatica 31(6), 1995;
// shared/REFERENCES.md section 3):
//   r_R = inf { ||Delta||_2 : Delta real, A_cl + M1 Delta M2 not stable }
//       = [ sup_{s on boundary} mu_R(G(s)) ]^-1,
//   mu_R(M) = inf_{gamma in (0,1]} sigma_2([Re M, -gamma Im M; Im M / gamma, Re M]),
// with G(s) = M2 (sI - A_cl)^-1 M1, boundary = imaginary axis or unit circle.
#pragma once

#include <Eigen/Dense>

#include "synthesis/closed_loop.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

/// mu_R(M) and the minimizing gamma. For a real M (||Im M|| <= 1e-14 ||M||) mu_R = sigma_1(M)
/// and gamma = 1. The inner problem is quasiconvex in gamma; it is solved by Brent's method
/// (Boost.Math) in log(gamma) on [1e-8, 1], with both endpoints compared.
struct RealMu {
  double mu = 0.0;
  double gamma = 1.0;
};
RealMu real_mu(const Eigen::Ref<const Eigen::MatrixXcd>& M);

struct StabilityRadiusOptions {
  /// Points of the initial frequency grid (log-spaced for continuous loops, linear in
  /// [0, pi/h] for discrete ones), to which w = 0, the Nyquist frequency (discrete) and the
  /// imaginary parts (angles) of closed-loop eigenvalues with damping ratio < 0.5 are added.
  int grid_points = 400;
};

struct RealStabilityRadius {
  double radius = 0.0;     ///< r_R; 0 if the closed loop is not stable, +inf if mu_R == 0
  double frequency = 0.0;  ///< critical w in rad/s (boundary point s = jw or z = exp(jwh))
  double gamma = 1.0;      ///< minimizing gamma at the critical frequency
  /// A real (m + n_c) x (p + n_c) perturbation of X with ||Delta||_2 = r_R that puts a closed-loop
  /// eigenvalue on the stability boundary at the critical frequency (empty if radius is 0 or inf).
  Eigen::MatrixXd destabilizing_perturbation;
};

/// r_R of the loop (continuous or discrete by loop.sample_time): grid search over the boundary
/// then Brent refinement around every local maximum of mu_R.
RealStabilityRadius real_stability_radius(const ClosedLoop& loop,
                                          const StabilityRadiusOptions& options = {});

/// H-infinity norm sup over the boundary of sigma_max(G) of a stable system, by the
/// Boyd-Balakrishnan / Bruinsma-Steinbuch level-set iteration on the Hamiltonian matrix
/// (imaginary-axis eigenvalues of H(gamma) are the frequencies where gamma is a singular value).
/// Discrete systems are mapped by z = (1 + s)/(1 - s), which preserves the norm, and the
/// frequency is mapped back. Converges quadratically. `norm` is sigma_max(G) attained at
/// `frequency`, at most 2 * tolerance (relative) below the supremum.
struct HinfNorm {
  double norm = 0.0;
  double frequency = 0.0;  ///< rad/s where the peak is attained
};
/// Throws InvalidArgument for an unstable system.
HinfNorm hinf_norm(const StateSpace& sys, double tolerance = 1e-10);

/// Complex stability radius r_C = 1 / ||G||_inf (unstructured complex perturbations of X),
/// 0 for an unstable loop, +inf when G = 0.
struct ComplexStabilityRadius {
  double radius = 0.0;
  double frequency = 0.0;
};
ComplexStabilityRadius complex_stability_radius(const ClosedLoop& loop);

/// G(s) = M2 (sI - A_cl)^-1 M1 of the loop at the boundary point for frequency w (rad/s).
Eigen::MatrixXcd loop_frequency_response(const ClosedLoop& loop, double w);

}  // namespace keel
