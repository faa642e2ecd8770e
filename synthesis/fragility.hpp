// Fragility measures of a closed loop with respect to its controller parameters
// X = [D_c C_c; B_c A_c] (docs/references.md section 3; seed eqs. 13-14): closed-loop
// eigenvalue sensitivities and the weighted sensitivity Psi_total, also as a function of a
// similarity transform T of the controller, with its analytic gradient.
#pragma once

#include "synthesis/eigen.hpp"

#include "synthesis/closed_loop.hpp"

namespace keel {

/// How a controller parameter x_i is perturbed.
enum class Perturbation {
  Additive,        ///< x_i -> x_i + delta:  uses d lambda / d x_i
  Multiplicative,  ///< x_i -> x_i (1 + delta), the floating-point model: x_i d lambda / d x_i
};

/// Weighting W of the entries of X.
enum class ParameterWeighting {
  All,          ///< every entry weighted 1
  SkipTrivial,  ///< entries exactly 0 or +-1 weighted 0 (they cost nothing in finite precision)
};

/// Weights w_k of the closed-loop eigenvalues.
enum class EigenvalueWeighting {
  Unit,             ///< w_k = 1
  StabilityMargin,  ///< 1/(Re lambda_k)^2 (continuous) or 1/(1 - |lambda_k|)^2 (discrete)
  User,             ///< FragilityOptions::user_weights
};

/// Which function of lambda_k is differentiated.
enum class SensitivityOf {
  Eigenvalue,  ///< lambda_k itself (complex): || d lambda_k / dX ||
  /// The distance that decides stability: Re lambda_k for continuous loops, |lambda_k| for
  /// discrete loops (d|lambda|/dX = Re(conj(lambda)/|lambda| d lambda/dX)).
  StabilityDistance,
};

struct FragilityOptions {
  Perturbation perturbation = Perturbation::Additive;
  SensitivityOf sensitivity_of = SensitivityOf::Eigenvalue;
  ParameterWeighting parameter_weighting = ParameterWeighting::All;
  EigenvalueWeighting eigenvalue_weighting = EigenvalueWeighting::Unit;
  /// One non-negative weight per closed-loop eigenvalue, in the order of
  /// EigenSensitivities::eigenvalues; used with EigenvalueWeighting::User.
  Eigen::VectorXd user_weights;
  /// The measure is undefined (Psi = +inf, EigenSensitivities::well_defined = false) when the
  /// 2-norm condition number of the unit-column eigenvector matrix exceeds this (repeated or
  /// defective closed-loop eigenvalues).
  double max_eigenvector_condition = 1e10;
  /// ... or when EigenSensitivities::eigenvector_error exceeds this: a repeated eigenvalue with
  /// a full set of eigenvectors (every basis of its eigenspace is a valid choice and Psi changes
  /// with it: error +inf) or a defective one that rounding splits into two close eigenvalues
  /// with nearly parallel eigenvectors (eigenvector condition ~1e8, below
  /// max_eigenvector_condition; the bound is then of order one or more, since the split is
  /// ~sqrt(eps ||A_cl||)); the split Jordan block of docs/edge-cases.md gives 37. Distinct
  /// eigenvalues sit below: UH-60 unscaled modal form 0.054 (eigenvector condition 1.1e7, Psi
  /// 9.8e10, a poor but defined figure), TF form 6e-6, quadrotor LQG 5e-11; a threshold of
  /// 1e-3 would make the unscaled modal form's Psi undefined.
  double max_eigenvector_error = 0.5;
  /// Entries of the parameter matrix that are exact by construction and cost nothing in an
  /// implementation although they are not 0 or +-1, e.g. the power-of-two step Delta of a
  /// delta-operator form (a shift; synthesis/implicit_form.hpp): nonzero = exact, weighted 0
  /// under ParameterWeighting::SkipTrivial (ignored under All, like the 0/+-1 entries). Empty
  /// (the default): none. Otherwise the shape of the parameter matrix (InvalidArgument).
  Eigen::MatrixXd exact_parameters;
};

/// d lambda_k / dX = a_k b_k^T for every closed-loop eigenvalue (rank one), with
/// a_k = M1^T conj(y_k), b_k = M2 x_k and left/right eigenvectors scaled so y_k^H x_k = 1.
struct EigenSensitivities {
  Eigen::VectorXcd eigenvalues;        ///< lambda_k of A_cl (rad/s, or z for discrete loops)
  Eigen::MatrixXcd a;                  ///< column k: a_k, size (m + n_c)
  Eigen::MatrixXcd b;                  ///< column k: b_k, size (p + n_c)
  double eigenvector_condition = 0.0;  ///< cond_2 of the eigenvector matrix, unit columns
  /// First-order bound on the change of the unit eigenvectors under a backward error
  /// eps ||A_cl||_F of the eigensolver: max_k eps ||A_cl||_F sum_{j != k} kappa_j /
  /// |lambda_k - lambda_j|, kappa_j = ||y_j|| ||x_j|| (y_j^H x_j = 1); +inf for a repeated
  /// eigenvalue. Computed only when eigenvector_condition passes (else +inf).
  double eigenvector_error = 0.0;
  /// eigenvector_condition <= max_eigenvector_condition and eigenvector_error <=
  /// max_eigenvector_error.
  bool well_defined = false;
  /// The full (m + n_c) x (p + n_c) sensitivity matrix of eigenvalue k.
  Eigen::MatrixXcd derivative(Eigen::Index k) const { return a.col(k) * b.col(k).transpose(); }
};

/// The first-order eigenvector error bound of EigenSensitivities::eigenvector_error:
/// max_k backward sum_{j != k} kappa_j / |lambda_k - lambda_j| (+inf for a repeated eigenvalue),
/// with kappa_j = ||y_j|| ||x_j|| (y_j^H x_j = 1) and backward the eigensolver's backward error
/// (eps ||A||_F).
double eigenvector_error_bound(const Eigen::VectorXcd& eigenvalues, const Eigen::VectorXd& kappa,
                               double backward);

/// Eigen-decomposition of A_cl and the sensitivity factors (one eigensolver call).
EigenSensitivities closed_loop_eigen_sensitivity(const ClosedLoop& loop,
                                                 const FragilityOptions& options = {});

/// The parameter weight mask W for X: 1 everywhere (ParameterWeighting::All), or 0 where X is
/// exactly 0 or +-1 (SkipTrivial).
Eigen::MatrixXd parameter_weights(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                  ParameterWeighting weighting);
/// The same for options.parameter_weighting, with options.exact_parameters also weighted 0 under
/// SkipTrivial.
Eigen::MatrixXd parameter_weights(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                  const FragilityOptions& options);

/// Eigenvalue weights w_k for the options (validates the user vector's size and signs).
Eigen::VectorXd eigenvalue_weights(const Eigen::VectorXcd& eigenvalues, double sample_time,
                                   const FragilityOptions& options);

/// Psi_total = sum_k w_k || (d q_k / dX) .* W (.* X if multiplicative) ||_F^2 for the
/// controller as it is in `loop`, q_k = lambda_k or its stability distance (SensitivityOf).
/// +inf when the sensitivities are not well defined.
double psi_total(const ClosedLoop& loop, const FragilityOptions& options = {});

/// The terms of Psi_total, one per eigenvalue of `s` (same order), weights included, for the
/// controller parameters X = [D_c C_c; B_c A_c] and sample time h (0 = continuous): psi_total is
/// their sum when s holds every eigenvalue. NumericalError if s is not well defined.
Eigen::VectorXd psi_terms(const EigenSensitivities& s, const Eigen::MatrixXd& X, double sample_time,
                          const FragilityOptions& options = {});

/// First-order finite-word-length stability measure (max-norm perturbations of X):
///   mu = min_k dist(lambda_k, boundary) / sum_ij W_ij s_ij |d lambda_k / d X_ij|,
/// dist = -Re lambda_k (continuous) or 1 - |lambda_k| (discrete); s_ij = 1 (additive: every
/// entry moved by at most mu keeps the loop stable to first order) or |X_ij| (multiplicative:
/// relative changes up to mu). `bits` is the implied word length: fractional bits f of a
/// rounding fixed-point format (|error| <= 2^-(f+1) < mu) for additive perturbations, mantissa
/// bits b of a floating-point format (relative error <= 2^-b < mu) for multiplicative ones.
/// Options used: perturbation, parameter_weighting, max_eigenvector_condition,
/// max_eigenvector_error.
struct FwlStability {
  double mu = 0.0;                   ///< 0 for an unstable loop or undefined sensitivities
  int bits = 0;                      ///< implied word length (see above); -1 if mu == 0
  Eigen::Index critical_index = -1;  ///< the eigenvalue attaining the minimum
};
FwlStability fwl_stability_measure(const ClosedLoop& loop, const FragilityOptions& options = {});
/// The same from sensitivities computed elsewhere (every eigenvalue of the loop; X = [D_c C_c;
/// B_c A_c], h the sample time, 0 = continuous), e.g. the ones psi_terms also uses.
FwlStability fwl_stability_measure(const EigenSensitivities& s, const Eigen::MatrixXd& X,
                                   double sample_time, const FragilityOptions& options = {});

/// Psi_total as a function of a similarity T of the controller (A_c -> T^-1 A_c T,
/// B_c -> T^-1 B_c, C_c -> C_c T), from one eigen-decomposition at T = I: each evaluation costs
/// O(N (m + p + n_c) n_c) plus one n_c x n_c LU, no eigensolver. The parameter weighting W is
/// fixed from the realization at T = I. Throws NumericalError if the measure is undefined there.
class PsiOfTransform {
 public:
  PsiOfTransform(const ClosedLoop& loop, const FragilityOptions& options = {});
  /// The same from sensitivities computed elsewhere: `s` for the loop's eigenvalues (all of them,
  /// or a subset such as partial_eigen_sensitivities of a sparse loop, which makes Psi the partial
  /// sum over that subset), X = [D_c C_c; B_c A_c] at T = I, n_c the controller order and h the
  /// sample time (0 = continuous). Throws NumericalError if s is not well defined,
  /// InvalidArgument if the sizes of s and X disagree with n_c.
  PsiOfTransform(const EigenSensitivities& s, const Eigen::MatrixXd& X,
                 Eigen::Index controller_order, double sample_time,
                 const FragilityOptions& options = {});

  Eigen::Index controller_order() const { return nc_; }
  /// The eigenvalues whose terms are summed (every closed-loop eigenvalue, or the given subset).
  const Eigen::VectorXcd& eigenvalues() const { return s_.eigenvalues; }
  /// Psi_total(T). Throws InvalidArgument for a wrong size, NumericalError for a singular T.
  double value(const Eigen::Ref<const Eigen::MatrixXd>& T) const;
  /// Psi_total(T) and d Psi_total / d T_ij in `gradient` (n_c x n_c, resized).
  double value_and_gradient(const Eigen::Ref<const Eigen::MatrixXd>& T,
                            Eigen::MatrixXd& gradient) const;

 private:
  double evaluate(const Eigen::Ref<const Eigen::MatrixXd>& T, Eigen::MatrixXd* gradient) const;
  double evaluate_distance(const Eigen::Ref<const Eigen::MatrixXd>& T, const Eigen::MatrixXd& Tinv,
                           const Eigen::MatrixXd& G, const Eigen::MatrixXd& XT,
                           Eigen::MatrixXd* gradient) const;
  void add_multiplicative_gradient(const Eigen::MatrixXd& Tinv, const Eigen::MatrixXd& XT,
                                   const Eigen::MatrixXd& Ptot, Eigen::MatrixXd& gradient) const;

  Eigen::Index m_ = 0, p_ = 0, nc_ = 0;
  Perturbation perturbation_;
  bool stability_distance_ = false;
  Eigen::MatrixXd uac_re_, uac_im_;    // controller parts of u_k a_k (stability distance)
  Eigen::MatrixXcd ua_;                // u_k a_k, all rows
  Eigen::MatrixXd W_;                  // parameter weights (m + nc) x (p + nc), entries 0 or 1
  Eigen::MatrixXd X0_;                 // controller parameters at T = I
  Eigen::VectorXd w_;                  // eigenvalue weights
  Eigen::MatrixXd pa_head_, qb_head_;  // |plant parts of a_k|^2, |b_k|^2 (T-independent)
  Eigen::MatrixXd ac_re_, ac_im_, bc_re_, bc_im_;  // controller parts of a_k, b_k at T = I
  EigenSensitivities s_;
};

}  // namespace keel
