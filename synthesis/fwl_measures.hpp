// Finite-word-length (FWL) measures of a discrete closed loop with respect to the realization of
// its controller (docs/fwl.md):
//   * the closed-loop L2 transfer-function sensitivity (Gevers & Li 1993; closed-loop form of
//     Hilaire, Chevrel & Whidborne 2007),
//   * the roundoff noise gain of the implemented controller in the loop, with l2 dynamic-range
//     scaling of the controller states, and its controller-alone special case, the
//     Mullis-Roberts measure (Mullis & Roberts 1976; Hwang 1977),
// each also as a function of a similarity T of the controller (A_c -> T^-1 A_c T,
// B_c -> T^-1 B_c, C_c -> C_c T) with its analytic gradient, computed from Stein (discrete
// Lyapunov / Sylvester) equations once at T = I, as PsiOfTransform does for Psi_total.
//
// Only discrete loops (sample time h > 0): the continuous-time H2 norms of the sensitivities are
// infinite whenever the controller has a direct path to the output (D_c entries, u outputs,
// measurement-noise inputs), and roundoff noise has no continuous-time meaning, so continuous
// loops are an InvalidArgument.
#pragma once

#include "synthesis/eigen.hpp"

#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

/// The exogenous inputs r and the outputs z of the closed-loop transfer function H(z) (r -> z)
/// that the FWL measures look at. Closed loop with both inputs:
///   x_p(k+1) = A_p x_p + B_p (u + w),  y = C_p x_p,
///   the controller is driven by y + v and produces u (and x_c(k+1)).
/// r stacks [w; v] (the chosen ones, in this order), z stacks [y; u]. The default, w -> y, is
/// the closed-loop input-disturbance response. At least one input and one output must be
/// chosen (InvalidArgument naming the fields otherwise).
struct FwlChannels {
  bool input_disturbance = true;   ///< w (m channels), added to the plant input
  bool measurement_noise = false;  ///< v (p channels), added to the measured output
  bool output_y = true;            ///< plant output y = C_p x_p (p channels)
  bool output_u = false;           ///< control u as applied to the plant (m channels)
};

/// Options of the closed-loop L2 sensitivity.
struct L2SensitivityOptions {
  FwlChannels channels;
  /// W_ij of the entries of X = [D_c C_c; B_c A_c] (parameter_weights): All, or SkipTrivial
  /// (exact 0 / +-1 entries weighted 0). In the transform class W is fixed at T = I.
  ParameterWeighting parameter_weighting = ParameterWeighting::All;
};

/// Closed-loop L2 sensitivity of the loop as it is (dimensionless when H is):
///   M_L2 = sum_ij W_ij || dH/dX_ij ||_2^2,   dH/dX_ij = H_L(z) e_i e_j^T H_R(z),
/// with ||F||_2^2 = (1/2pi) int_0^2pi ||F(e^jw)||_F^2 dw (H2 norm on the unit circle),
/// H_L the transfer matrix from an additive perturbation of the controller's output vector
/// [u; x_c(k+1)] = X [y; x_c] to z, and H_R from r to the controller's input vector [y; x_c].
/// Computed from Stein equations (no frequency sampling). +inf for an unstable loop (the norms
/// are infinite); InvalidArgument for a continuous loop or no chosen input / output.
double l2_sensitivity(const ClosedLoop& loop, const L2SensitivityOptions& options = {});

/// M_L2 as a function of a similarity T of the controller. With D_T = diag(I_m, T) and
/// E_T = diag(I_p, T^-1): H_L(T) = H_L D_T, H_R(T) = E_T H_R, so
///   M(T) = sum_ij W_ij (1/2pi) int (e_i^T D_T^T G_L D_T e_i) (e_j^T E_T G_R E_T^T e_j),
/// G_L = H_L^* H_L, G_R = H_R H_R^*. The integrals of products of entries of G_L and G_R (a
/// 4-index tensor of size (m + n_c)^2 (p + n_c)^2) are computed once at T = I from (m + n_c)
/// (p + n_c) discrete Sylvester equations of the closed-loop matrix; value and gradient are then
/// contractions of that tensor, O((m + n_c)^2 (p + n_c)^2 (m + p + n_c)) per evaluation. W is
/// fixed from X at T = I. The constructor throws NumericalError for an unstable loop and
/// InvalidArgument as l2_sensitivity does.
class L2SensitivityOfTransform {
 public:
  explicit L2SensitivityOfTransform(const ClosedLoop& loop,
                                    const L2SensitivityOptions& options = {});
  Eigen::Index controller_order() const { return nc_; }
  /// M_L2(T). InvalidArgument for a wrong size, NumericalError for a singular T.
  double value(const Eigen::Ref<const Eigen::MatrixXd>& T) const;
  /// M_L2(T) and d M_L2 / d T_ij in `gradient` (n_c x n_c, resized).
  double value_and_gradient(const Eigen::Ref<const Eigen::MatrixXd>& T,
                            Eigen::MatrixXd& gradient) const;
  /// The L2 sensitivity with respect to the coefficients Z of another structure of the same
  /// controller, whose X moves as dX = Y1 dZ Y2 (synthesis/implicit_form.hpp, parameter_map):
  ///   sum_kl Wz_kl || H_L Y1 e_k e_l^T Y2 H_R ||_2^2   at T = I,
  /// from the same tensor. Y1 is (m + n_c) x r, Y2 s x (p + n_c), Wz r x s (InvalidArgument
  /// otherwise).
  double mapped_value(const Eigen::Ref<const Eigen::MatrixXd>& Y1,
                      const Eigen::Ref<const Eigen::MatrixXd>& Y2,
                      const Eigen::Ref<const Eigen::MatrixXd>& Wz) const;

 private:
  double evaluate(const Eigen::Ref<const Eigen::MatrixXd>& T, Eigen::MatrixXd* gradient) const;
  Eigen::Index m_ = 0, p_ = 0, nc_ = 0;
  Eigen::MatrixXd W_;      // (m + nc) x (p + nc) parameter weights at T = I
  Eigen::MatrixXd theta_;  // (m + nc)^2 x (p + nc)^2, symmetrized in (a, b) and in (c, d)
};

/// Dynamic-range scaling of the controller states before the noise gain is taken.
enum class DynamicRangeScaling {
  None,  ///< the realization as it is
  /// l2 scaling: state i divided by sqrt(K_ii), K the closed-loop controllability Gramian of
  /// x_c from the exogenous inputs r (so each scaled state has unit variance for unit white r).
  /// The scaled noise gain of the state rows is sum_i K_ii(T) W_ii(T), invariant under diagonal
  /// scaling of T.
  L2,
  /// Worst-case (l-infinity) scaling: state i divided by the guaranteed upper bound of the
  /// worst-case peak gain from r to x_c,i (the row sum of the WCPG enclosure, synthesis/wcpg.hpp,
  /// width 1e-6 relative), so that |r_j| <= 1 can never drive a scaled state above 1. The scaled
  /// gain of the state rows is sum_i s_i^2 W_ii. roundoff_noise only: the peak gain is not
  /// differentiable in T, so RoundoffNoiseOfTransform refuses it (InvalidArgument).
  WorstCase,
};

/// Options of the roundoff noise gain.
struct RoundoffNoiseOptions {
  /// Inputs: the excitation whose Gramian sets the l2 scaling (unused with scaling None).
  /// Outputs: which noise powers RoundoffNoise::gain and RoundoffNoiseOfTransform sum.
  FwlChannels channels;
  DynamicRangeScaling scaling = DynamicRangeScaling::L2;
  /// All: every row of [u; x_c(k+1)] = X [y; x_c] is rounded once. SkipTrivial: a row whose
  /// entries are all exactly 0 or +-1 is computed exactly (no noise). Fixed at T = I.
  ParameterWeighting parameter_weighting = ParameterWeighting::All;
  /// Quantization step q (> 0, finite): each rounded row adds white noise of variance q^2/12.
  double quantization_step = 1.0;
};

/// Roundoff noise of the implemented controller in the loop. Model: each row of
/// [u; x_c(k+1)] = X [y; x_c] is one sum of products rounded once, adding independent white
/// noise of variance q^2/12; the noise reaches y and u through H_L (see l2_sensitivity), so the
/// gain of row i at an output is (M1^T Q M1 + N^T N)_ii with Q the closed-loop observability
/// Gramian of that output (a discrete Lyapunov equation) and N the output's direct path. Gains
/// are output variances per unit row-noise variance (summed over the output's channels); powers
/// are q^2/12 times the gains, in the output's units squared.
struct RoundoffNoise {
  double gain_y = 0.0;  ///< noise gain at the plant output y
  double gain_u = 0.0;  ///< noise gain at the control u
  double gain = 0.0;    ///< sum of the gains of the outputs chosen in the options
  double power_y = 0.0, power_u = 0.0, power = 0.0;  ///< q^2/12 times the gains
  /// The scaling applied (the scaled realization is T = diag(state_scaling)); ones for None.
  Eigen::VectorXd state_scaling;
  /// 1 for a rounded row of X, 0 for an exact one (SkipTrivial), size m + n_c.
  Eigen::VectorXd noisy_rows;
};

/// The roundoff noise of the loop's controller realization, after the options' dynamic-range
/// scaling. gain / power entries are +inf for an unstable loop. InvalidArgument for a continuous
/// loop, a bad quantization step, no chosen output (or no input with L2 or WorstCase scaling);
/// NumericalError when a controller state is not excited by r (zero Gramian entry or peak gain:
/// the scaling is undefined).
RoundoffNoise roundoff_noise(const ClosedLoop& loop, const RoundoffNoiseOptions& options = {});

/// The roundoff noise gain (RoundoffNoise::gain, per unit row-noise variance) as a function of a
/// similarity T of the controller, scaled as the options say after T is applied:
///   None: c + sum_i r_i (T^T W T)_ii,
///   L2:   c + sum_i r_i (T^-1 K T^-T)_ii (T^T W T)_ii,
/// with c the (T-independent) gain of the output rows, r_i the noisy-row mask of the state
/// rows, W the state-row block of M1^T Q M1 and K the controller-state block of the
/// controllability Gramian from r, all at T = I. Constructors throw NumericalError for an
/// unstable loop (or controller) or a zero Gramian entry (L2), InvalidArgument as roundoff_noise.
class RoundoffNoiseOfTransform {
 public:
  /// The controller in the loop (options.channels choose the outputs and the scaling inputs).
  explicit RoundoffNoiseOfTransform(const ClosedLoop& loop,
                                    const RoundoffNoiseOptions& options = {});
  /// The controller alone (open loop, input y, output u; discrete, stable): K and W are the
  /// controllability and observability Gramians of (A_c, B_c, C_c) and c = 0 (the m output rows
  /// add a T-independent m, left out), so with L2 scaling and All rows this is the
  /// Mullis-Roberts measure sum_i (T^-1 K T^-T)_ii (T^T W T)_ii. options.channels do not apply
  /// (InvalidArgument unless left at their defaults).
  explicit RoundoffNoiseOfTransform(const StateSpace& controller,
                                    const RoundoffNoiseOptions& options = {});
  Eigen::Index controller_order() const { return K_.rows(); }
  /// The T-independent part c.
  double output_rows_gain() const { return c_; }
  /// The gain at T. InvalidArgument for a wrong size, NumericalError for a singular T.
  double value(const Eigen::Ref<const Eigen::MatrixXd>& T) const;
  /// The gain and its gradient d / d T_ij (n_c x n_c, resized).
  double value_and_gradient(const Eigen::Ref<const Eigen::MatrixXd>& T,
                            Eigen::MatrixXd& gradient) const;

 private:
  double evaluate(const Eigen::Ref<const Eigen::MatrixXd>& T, Eigen::MatrixXd* gradient) const;
  double c_ = 0.0;
  bool scaled_ = true;
  Eigen::VectorXd r_;      // noisy-row mask of the state rows
  Eigen::MatrixXd K_, W_;  // nc x nc Gramian blocks at T = I
};

/// Mullis-Roberts roundoff noise measure of a discrete stable controller realization (A, B, C)
/// (the controller alone, l2-scaled, every state row rounded): sum_i K_ii W_ii with K, W its
/// controllability and observability Gramians. NumericalError for an unstable controller,
/// InvalidArgument for a continuous one.
double mullis_roberts_gain(const StateSpace& controller);

/// The minimum of mullis_roberts_gain over all realizations (similarities T) of the controller:
/// (1/n) (sum_i sigma_i)^2 with sigma_i its Hankel singular values (Mullis & Roberts 1976;
/// Hwang 1977). 0 for n = 0. Same errors as mullis_roberts_gain.
double mullis_roberts_minimum(const StateSpace& controller);

}  // namespace keel
