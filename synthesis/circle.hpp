// Circle criterion for a sector-bounded static nonlinearity in the loop of a plant and a controller
// (keel's sign convention, synthesis/nyquist.hpp; docs/stability-analysis.md).
//
// Where the nonlinearity sits: at the plant input, in series with the controller output (where a
// quantizer or actuator saturation of the implemented controller acts):
//   u = phi(v, t),  v = K(s) y  (controller output),  y = P(s) u.
// Nominally phi(v) = v. The linear part from phi's output u to its input v is v = K P u = -G u
// with G(s) = L(s) = -K(s) P(s) (m x m), i.e. the Lur'e loop y = G e, e = -psi(y) with e = u,
// y = -v and psi(y) = -phi(-y), which lies in the same sector as phi.
// Sector [k1, k2] (k1 < k2, scalars; for MIMO (phi - k1 v)^T (phi - k2 v) <= 0 for all v, t,
// which includes decentralized per-channel nonlinearities with slopes in [k1, k2]).
//
// Circle criterion (Khalil, Nonlinear Systems, 3rd ed., Thm. 7.1 and its multivariable form):
// the origin is globally exponentially stable for every phi in the sector if
//   (a) G_T = G (I + k1 G)^-1 is Hurwitz (= the loop with phi = k1 I is stable), and
//   (b) Z(s) = (I + k2 G)(I + k1 G)^-1 = I + (k2 - k1) G_T is strictly positive real.
#pragma once

#include <functional>
#include <limits>
#include <vector>

#include "synthesis/eigen.hpp"

#include "synthesis/state_space.hpp"

namespace keel {

struct Sector {
  double lower = 0.0;  ///< k1
  double upper = 1.0;  ///< k2 (> k1; may be +inf only in the [0, k] bisection result)
};

struct CircleTestResult {
  bool certified = false;          ///< (a) and (b) hold
  bool lower_gain_stable = false;  ///< (a): the loop with phi = k1 I is stable (assess_stability)
  /// min over the frequency sweep of lambda_min(Z(jw) + Z(jw)^H) / 2 (MIMO test), or of the
  /// distance of the Nyquist plot of L to the disk minus its radius / of Re L + 1/k2 (SISO
  /// test). Positive when (b) holds on the grid.
  double min_margin = std::numeric_limits<double>::quiet_NaN();
  double min_frequency = std::numeric_limits<double>::quiet_NaN();  ///< rad/s of that minimum
  /// MIMO test: the Hamiltonian of Z + Z^~ has no imaginary-axis eigenvalue (the certificate).
  bool hamiltonian_clear = false;
};

/// MIMO circle test of the sector (any k1 < k2, k2 finite): (a) by the eigenvalues of the loop
/// with the controller output scaled by k1; (b) by the Hamiltonian (KYP) test on a realization
/// (A_T, B_T, C_T, I) of Z: with R = D + D^T = 2 I,
///   H = [A - B R^-1 C, -B R^-1 B^T; C^T R^-1 C, -(A - B R^-1 C)^T],
/// Z(jw) + Z(jw)^H is nonsingular for every w iff H has no eigenvalue on the imaginary axis
/// (|Re lambda| <= 100 eps max(1, ||H||) + 1e-8 |lambda|
/// counts as on it); since it equals 2 I at w = inf it is then
/// positive definite everywhere. Discrete loops are mapped by z = (1 + s)/(1 - s) first (positive
/// realness on the unit circle = on the imaginary axis). A dense sweep of lambda_min reports the
/// margin. InvalidArgument as form_closed_loop, or unless k1 < k2 < inf.
CircleTestResult circle_test(const StateSpace& plant, const StateSpace& controller,
                             const Sector& sector);

/// SISO geometric circle test (InvalidArgument unless SISO, 0 <= k1 < k2 < inf):
///   k1 > 0: the Nyquist plot of L stays outside the disk D(k1, k2) (the real-axis diameter
///           [-1/k1, -1/k2]) and encircles it counterclockwise as many times as L has unstable
///           poles (generalized_nyquist of the loop with the controller scaled by the disk's
///           centre gain: the predicted closed loop is stable), the distance over the adaptively
///           refined contour samples;
///   k1 = 0: L stable (no poles on the boundary either) and Re L(jw) > -1/k2 for all w.
CircleTestResult circle_test_siso(const StateSpace& plant, const StateSpace& controller,
                                  const Sector& sector);

/// Families of sectors the bisection searches.
enum class SectorFamily {
  AroundNominal,  ///< [1 - e, 1 + e], 0 <= e < 1: phi(v) = v + deviation (quantizer, saturation)
  FromZero,       ///< [0, k], k > 0
};

struct LargestSector {
  bool exists = false;     ///< some sector of the family is certified
  Sector sector;           ///< the largest certified one (bisection lower end)
  double parameter = 0.0;  ///< e or k
  int iterations = 0;
};

/// Bisection on e (in [0, 1)) or k (in (0, 1e8]; +inf reported when 1e8 is certified) with
/// circle_test (mimo = true) or circle_test_siso, to relative width `tolerance`.
LargestSector largest_certified_sector(const StateSpace& plant, const StateSpace& controller,
                                       SectorFamily family, bool mimo = true,
                                       double tolerance = 1e-6);

/// A static (possibly time-varying) nonlinearity u = phi(v, t) at the plant input (v: controller
/// output, m-vector; t in s).
using InputNonlinearity = std::function<Eigen::VectorXd(const Eigen::VectorXd& v, double t)>;

struct NonlinearLoopSimulation {
  std::vector<double> t;           ///< s
  std::vector<double> state_norm;  ///< ||[x_p; x_c]||_2 at t
  double final_ratio = 0.0;        ///< state_norm.back() / state_norm.front()
  bool diverged = false;  ///< the norm exceeded 1e6 x the initial one (simulation stopped there)
};

/// The run-length checks of simulate_nonlinear_loop alone, before any work: t_end finite and
/// > 0, and for a discrete loop (sample_time > 0 s) at most kMaxSimulationPoints steps t_end / h
/// (synthesis/simulation.hpp). InvalidArgument, one line naming --t-end, the count, the bound and
/// the longest t_end that fits, otherwise.
void check_nonlinear_run_length(double t_end, double sample_time);

/// Simulates x_p' = A_p x_p + B_p phi(v, t), x_c' = A_c x_c + B_c C_p x_p, v = C_c x_c + D_c C_p
/// x_p from x0 = [x_p0; x_c0] over [0, t_end]: continuous loops by Dormand-Prince 5(4)
/// (Boost.Odeint, absolute and relative tolerance 1e-10), discrete ones by the recurrence. `points`
/// samples of the state norm, evenly spaced (continuous loops are integrated in t / t_end, so any
/// t_end > 0 down to the smallest double works). InvalidArgument for bad sizes, t_end <= 0, more
/// than kMaxSimulationPoints points, or a discrete run beyond the bound
/// (check_nonlinear_run_length).
NonlinearLoopSimulation simulate_nonlinear_loop(const StateSpace& plant,
                                                const StateSpace& controller,
                                                const InputNonlinearity& phi,
                                                const Eigen::VectorXd& x0, double t_end,
                                                int points = 601);

}  // namespace keel
