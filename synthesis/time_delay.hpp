// Time delay in sampled-data loops (the seed's "time delay compensation"): the plant
// with an input delay as a delay-augmented discrete model, delay margins (exact for the sampled
// loop, and the classical phase-margin / crossover-frequency estimate), and an observer-based
// predictor that compensates a d-sample computational delay.
//
// Convention: the delay sits at the plant input, u_plant(t) = u(t - tau); a d-sample
// computational delay is tau = d h (the controller output computed from y[k] reaches the plant
// at sample k + d). Loops are in keel's sign convention (u = +controller(y), L = -K P).
#pragma once

#include <complex>
#include <limits>
#include <vector>

#include "synthesis/eigen.hpp"

#include "synthesis/state_space.hpp"

namespace keel {

/// A discrete plant (A, B, C, D = 0) with a d-sample input delay u_plant[k] = u[k - d], as the
/// delay-augmented model with state [x; u[k-1]; ...; u[k-d]] (order n + d m):
///   A_d = [A 0 ... 0 B; 0 0 ... 0 0; 0 I ... 0 0; ...; 0 0 ... I 0], B_d = [0; I; 0; ...; 0],
///   C_d = [C 0 ... 0]. d = 0 returns the plant. InvalidArgument for a continuous plant, D != 0 or
/// d < 0.
StateSpace delay_input(const StateSpace& discrete_plant, int d);

/// Zero-order-hold discretization at period h of a continuous plant (D = 0) with a continuous
/// input delay tau >= 0 s. With tau = d h + eps, 0 <= eps < h:
///   x[k+1] = Phi x[k] + Gamma0 u[k - d] + Gamma1 u[k - d - 1],
///   Phi = e^{A h}, Gamma0 = int_0^{h - eps} e^{A s} ds B, Gamma1 = e^{A (h - eps)} int_0^eps e^{A
///   s} ds B,
/// exact for an input held between samples; the state is [x; u[k-1]; ...; u[k-d-1]] (the last
/// slot only when eps > 0), so the order is n + (d + [eps > 0]) m. tau = d h gives
/// delay_input(discretize(plant, h), d). InvalidArgument for a discrete plant, D != 0, h <= 0 or
/// tau < 0 / non-finite.
StateSpace discretize_with_input_delay(const StateSpace& continuous_plant, double h, double tau);

/// Spectral radius of the closed loop of a discrete plant (D = 0) and controller, i.e.
/// max |eig(A_cl)| (stable iff < 1).
double closed_loop_spectral_radius(const StateSpace& discrete_plant, const StateSpace& controller);

struct DelayMarginOptions {
  /// Delays are scanned on [0, max_delay_samples h] ...
  double max_delay_samples = 100.0;
  /// ... at this many points per sample period, then the first stable -> unstable change is
  /// refined by bisection to `tolerance` (relative to h). A loss of stability on a delay interval
  /// shorter than h / grid_per_sample between two stable grid points can be missed.
  int grid_per_sample = 16;
  double tolerance = 1e-12;
  /// The loop already carries this many samples of delay (the one a predictor compensates);
  /// delays and margins below are then the extra delay on top of it.
  int base_delay_samples = 0;
};

/// Delay margin of the sampled-data loop of a continuous plant (ZOH at the controller's period h)
/// and a discrete controller, from the eigenvalues of the delay-augmented closed loop. For a
/// discrete plant at h the loop exists at whole samples of delay only: the scan visits the
/// integers, `delay` is the first unstable one (every integer delay below it is stable) and no
/// bisection is done.
struct SampledDelayMargin {
  /// Stable with no (extra) delay; everything below is 0 / empty when false.
  bool stable_without_delay = false;
  /// Supremum of tau such that the loop is stable for every delay in [0, tau) (s); +inf when it
  /// stays stable up to max_delay_samples h (then `within_scan` is false).
  double delay = std::numeric_limits<double>::infinity();
  double delay_samples = std::numeric_limits<double>::infinity();  ///< delay / h
  bool within_scan = false;
  /// The closed-loop eigenvalue closest to the unit circle at tau = delay, and its frequency
  /// arg(z) / h (rad/s).
  std::complex<double> critical_eigenvalue{0.0, 0.0};
  double critical_frequency = 0.0;
  /// Largest d such that every integer delay 0, 1, ..., d samples keeps the loop stable (from the
  /// eigenvalues of delay_input loops; -1 when unstable without delay; capped at
  /// max_delay_samples).
  int integer_margin = -1;
  /// The scan: delay (s) and closed-loop spectral radius.
  std::vector<double> scan_delay, scan_radius;
};
SampledDelayMargin sampled_delay_margin(const StateSpace& plant,
                                        const StateSpace& discrete_controller,
                                        const DelayMarginOptions& options = {});

/// The classical delay margin of a SISO loop L = -K P from its gain crossovers w_i (|L| = 1):
/// the loop with e^{-s tau} (continuous) or with the fractional delay e^{-j w tau} on the unit
/// circle (discrete) gets a characteristic root on the boundary at w_i when
/// tau_i = phi_i / w_i, phi_i = (arg L(w_i) + pi) mod 2 pi in [0, 2 pi). delay = min_i tau_i. For a
/// continuous loop that is stable without delay this is the exact delay margin; for a discrete
/// loop, delay / h is the phase-margin estimate in samples (integer delays d < delay / h keep it
/// stable when the loop has one crossover).
struct PhaseDelayMargin {
  bool closed_loop_stable = false;  ///< at tau = 0; the fields below are 0 when false
  double delay = std::numeric_limits<double>::infinity();       ///< s; +inf without crossovers
  double frequency = std::numeric_limits<double>::quiet_NaN();  ///< rad/s, the minimizing w_i
  double phase = std::numeric_limits<double>::quiet_NaN();      ///< phi_i there, rad
  std::vector<double> crossover_frequencies, crossover_delays;  ///< every w_i and tau_i
};
PhaseDelayMargin phase_delay_margin(const StateSpace& plant, const StateSpace& controller);

/// Steady-state Kalman predictor gain of a discrete plant, L = A P C^T (C P C^T + V)^-1 with
/// P the stabilizing DARE solution of the dual problem (A^T, C^T, W, V): process noise covariance W
/// (n x n, >= 0) and measurement noise V (p x p, > 0). eig(A - L C) is inside the unit circle.
Eigen::MatrixXd kalman_predictor_gain(const StateSpace& discrete_plant,
                                      const Eigen::Ref<const Eigen::MatrixXd>& W,
                                      const Eigen::Ref<const Eigen::MatrixXd>& V);

/// Observer-based predictor compensating a d-sample input delay of a discrete plant (A, B, C)
/// for a discrete controller designed without the delay (finite spectrum assignment with an
/// observer). With the state q = [xh; w_1; ...; w_d; x_c] (w_j = u[k - j], xh the observer's
/// estimate of x[k] from y up to k - 1):
///   yh[k] = C (A^d xh + sum_{i=0}^{d-1} A^{d-1-i} B w_{d-i})   (predicted y[k + d])
///   u[k] = C_c x_c + D_c (yh[k] - r[k]),  x_c+ = A_c x_c + B_c (yh[k] - r[k]),
///   xh+ = A xh + B u_plant[k] + L (y[k] - C xh) (u_plant = w_d, or u[k] when d = 0),
///   w_1+ = u[k], w_{j+1}+ = w_j.
/// `compensator` has inputs [y; r] (2p) and output u (m), order n + d m + n_c; its first p
/// input columns (r = 0) close the loop; D = [0, -D_c] (strictly proper from y). With the exact
/// model the closed loop with delay_input(plant, d) has the eigenvalues of the undelayed loop,
/// those of A - L C and 2 d m at 0 (a defective eigenvalue: Psi_total is not defined there, r_R
/// is), and the response is that of the undelayed loop delayed by d samples once the observer has
/// converged.
struct DelayPredictor {
  StateSpace compensator;
  /// The compensator from y alone (r = 0), for closed-loop analysis.
  StateSpace feedback_part() const;
};
DelayPredictor delay_predictor(const StateSpace& discrete_plant, const StateSpace& controller,
                               int d, const Eigen::Ref<const Eigen::MatrixXd>& observer_gain);

}  // namespace keel
