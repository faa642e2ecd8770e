// Controller structures beyond the shift-operator state space, all in one implicit form so that
// every finite-word-length measure is computed by the same code for every structure: the
// specialized implicit form (SIF) of Hilaire, Chevrel and Whidborne (2007), docs/structures.md.
//
// A discrete controller with input e (p signals: the plant measurement y), output u (m signals),
// l intermediate variables t and n states x is implemented, at each step k, as
//   J t(k+1) = M x(k) + N e(k)          (J lower triangular with unit diagonal: t_1, t_2, ...
//                                         computed in turn, each one sum of products)
//   x(k+1)   = K t(k+1) + P x(k) + Q e(k)
//   u(k)     = L t(k+1) + R x(k) + S e(k)
// Every coefficient of the implementation is an entry of
//   Z = [-J M N; K P Q; L R S]   ((l + n + m) x (l + n + p); rows t, x, u; columns t, x, e).
// The equivalent state space is A = K J^-1 M + P, B = K J^-1 N + Q, C = L J^-1 M + R,
// D = L J^-1 N + S; its controller matrix X = [D C; B A] (keel's order, closed_loop.hpp) moves
// to first order as dX = Y1 dZ Y2 (ImplicitForm::parameter_map), so d lambda / dZ = Y1^T
// (d lambda / dX) Y2^T: Psi_total and the FWL stability measure of a structure are those of
// fragility.hpp with the sensitivities mapped.
#pragma once

#include <string>

#include "synthesis/eigen.hpp"

#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/fwl_measures.hpp"
#include "synthesis/state_space.hpp"
#include "synthesis/transfer_function.hpp"

namespace keel {

/// A controller realization in the specialized implicit form (see the file comment).
struct ImplicitForm {
  std::string structure;  ///< "state space", "delta", "DFIIt" or "rho-DFIIt"
  Eigen::MatrixXd J, K, L, M, N, P, Q, R, S;
  double sample_time = 0.0;  ///< h > 0 in s
  /// Entries of Z exact by construction although not 0 or +-1 (the power-of-two steps Delta of
  /// the delta and rho operators): 1 there, 0 elsewhere; shape of Z. Passed as
  /// FragilityOptions::exact_parameters by the measures below.
  Eigen::MatrixXd exact;

  Eigen::Index intermediates() const { return J.rows(); }  ///< l
  Eigen::Index states() const { return P.rows(); }         ///< n
  Eigen::Index inputs() const { return N.cols(); }         ///< p
  Eigen::Index outputs() const { return S.rows(); }        ///< m
  /// Z = [-J M N; K P Q; L R S].
  Eigen::MatrixXd Z() const;
  /// The same structure (sizes, `structure`, `exact`, sample time) with the coefficients of Z
  /// (the inverse of Z()); InvalidArgument for a Z of another shape or a J that is not unit lower
  /// triangular.
  ImplicitForm with_z(const Eigen::Ref<const Eigen::MatrixXd>& Z) const;
  /// The equivalent shift-operator state space (A, B, C, D) with the same sample time.
  StateSpace state_space() const;
  /// Y1 ((m + n) x (l + n + m)) and Y2 ((l + n + p) x (p + n)) with dX = Y1 dZ Y2 to first order
  /// at this Z, X = [D C; B A] of state_space().
  void parameter_map(Eigen::MatrixXd& Y1, Eigen::MatrixXd& Y2) const;
};

/// Checks the blocks' sizes, that J is lower triangular with unit diagonal, the entries finite,
/// h > 0 and `exact` of Z's shape; InvalidArgument naming the block otherwise.
void validate_implicit_form(const ImplicitForm& form);

/// The state space itself (l = 0): P = A, Q = B, R = C, S = D.
ImplicitForm state_space_form(const StateSpace& controller);

/// The delta-operator state space (Middleton and Goodwin 1990): x(k+1) = x(k) + Delta t(k+1),
/// t(k+1) = A_d x(k) + B_d e(k), u = C x + D e, with A_d = (A - I) / Delta and B_d = B / Delta
/// (J = I, K = Delta I, P = I; l = n). Delta > 0; when it is a power of two the multiplication by
/// it is a shift and the entries Delta of K are marked exact. A similarity T of the delta form
/// acts on A_d, B_d and C as on A, B and C. Discrete controllers only (InvalidArgument).
ImplicitForm delta_form(const StateSpace& controller, double delta);

/// The transposed direct form II of a SISO discrete transfer function (rho_dfiit_form with every
/// gamma_i = 0 and Delta_i = 1).
ImplicitForm dfiit_form(const TransferFunction& tf);

/// The rho-DFIIt structure (Li 2004; Li, Wan and Bi 2005; docs/structures.md): the DFIIt with
/// each delay z^-1 replaced by rho_i^-1 = Delta_i / (z - gamma_i), i = 1..n,
///   u = beta_0 e + x_1,   v_i = beta_i e - alpha_i u + x_{i+1},
///   x_i(k+1) = gamma_i x_i(k) + Delta_i v_i(k)
/// (x_{n+1} = 0), with t = [u; v_1 .. v_n] (l = n + 1): alpha in J's first column, beta in N,
/// Delta in K, gamma on P's diagonal. alpha and beta are solved from the transfer function (two
/// triangular systems). gamma and Delta have n = deg(den) entries each, Delta_i != 0; gamma = 0,
/// Delta = 1 is the DFIIt, gamma = 1 a delta-operator DFIIt. The powers of two among the Delta_i
/// are marked exact. SISO, proper, discrete transfer functions only (InvalidArgument).
ImplicitForm rho_dfiit_form(const TransferFunction& tf, const Eigen::VectorXd& gamma,
                            const Eigen::VectorXd& delta);

/// The closed loop of `plant` with the form's equivalent state space.
ClosedLoop form_closed_loop(const StateSpace& plant, const ImplicitForm& form);

/// Closed-loop eigenvalue sensitivities with respect to Z: a_k = Y1^T a_k(X), b_k = Y2 b_k(X)
/// (d lambda_k / dZ = a_k b_k^T), from one eigen-decomposition of the loop with the form's
/// equivalent state space. `loop` must be form_closed_loop(plant, form).
EigenSensitivities form_eigen_sensitivity(const ClosedLoop& loop, const ImplicitForm& form,
                                          const FragilityOptions& options = {});

/// Psi_total of the structure: sum_k w_k || (d q_k / dZ) .* W (.* Z) ||_F^2 with the options of
/// fragility.hpp on Z (the form's exact entries added to options.exact_parameters). +inf when
/// the sensitivities are undefined.
double form_psi_total(const ClosedLoop& loop, const ImplicitForm& form,
                      const FragilityOptions& options = {});

/// The closed-loop L2 sensitivity of the structure (synthesis/fwl_measures.hpp) with respect to
/// its coefficients Z: sum_kl W_kl ||dH/dZ_kl||_2^2 with dH/dZ_kl = H_L Y1 e_k e_l^T Y2 H_R, W
/// the options' weighting on Z (SkipTrivial also zeroes the form's exact entries). Equal to
/// l2_sensitivity for the state-space form. `loop` must be form_closed_loop(plant, form); +inf
/// for an unstable loop; InvalidArgument as l2_sensitivity.
double form_l2_sensitivity(const ClosedLoop& loop, const ImplicitForm& form,
                           const L2SensitivityOptions& options = {});

/// The first-order FWL stability measure of fragility.hpp for max-norm perturbations of Z.
FwlStability form_fwl_stability_measure(const ClosedLoop& loop, const ImplicitForm& form,
                                        const FragilityOptions& options = {});

}  // namespace keel
