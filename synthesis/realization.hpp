// Equivalent realizations of one system: similarity transforms and canonical forms.
//
// Convention: a similarity T maps (A, B, C, D) to (T^-1 A T, T^-1 B, C T, D); new state
// x_new = T^-1 x_old. Every function below returns the transformed system together with the T
// that produced it, so that result.system == similarity_transform(original, result.T).
#pragma once

#include "synthesis/eigen.hpp"

#include "synthesis/schur.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

/// (T^-1 A T, T^-1 B, C T, D). Throws InvalidArgument for a wrong size and NumericalError when
/// T is singular to working precision (reciprocal condition number below 1e-14).
StateSpace similarity_transform(const StateSpace& sys, const Eigen::Ref<const Eigen::MatrixXd>& T);

/// T^-1 for a similarity T of an n-state controller, checked cheaply for the objectives' hot
/// paths: InvalidArgument "WHO: T is RxC, expected nxn (controller order)" for a wrong size,
/// NumericalError when the ratio of the extreme LU pivots is below 1e-14 (singular to working
/// precision). 0 x 0 for n = 0.
Eigen::MatrixXd similarity_inverse(const Eigen::Ref<const Eigen::MatrixXd>& T, Eigen::Index n,
                                   const char* who);

/// A realization together with the transform that produced it from the original.
struct TransformedRealization {
  StateSpace system;
  Eigen::MatrixXd T;  ///< system = similarity_transform(original, T), up to structure_residual
  /// ||A_returned - T^-1 A T||_F / ||A||_F: canonical forms set their structural entries
  /// exactly (zeros off the block diagonal, unit Jordan superdiagonals, [s w; -w s] blocks);
  /// this records how far that moved A from the computed similarity (rounding level, or about
  /// the eigenvalue splitting eps^(1/k) for a defective eigenvalue of multiplicity k).
  double structure_residual = 0.0;
};

/// How modal_form scales each mode (each diagonal block) after block diagonalization.
enum class ModalScaling {
  /// No scaling: blocks as produced by the block diagonalization.
  None,
  /// Each block (a real pole, a complex pair or a Jordan chain) is scaled by one scalar so that
  /// its rows of B and its columns of C have equal Frobenius norm ("normalized modal form").
  /// Jordan blocks keep their unit superdiagonal.
  EqualInputOutputNorm,
  /// Each state is scaled so that its column of C has unit 2-norm (entries of zero columns are
  /// left alone). Jordan superdiagonals then carry the ratio of neighbouring scales.
  UnitOutputGain,
};

struct ModalOptions {
  /// Eigenvalues closer than cluster_tolerance * max(1, |lambda|) are treated as one repeated
  /// eigenvalue (one block). Defective eigenvalues of multiplicity k split by about eps^(1/k) in
  /// floating point, so this must sit well above that.
  double cluster_tolerance = 1e-5;
  ModalScaling scaling = ModalScaling::None;
};

/// Real modal form: block diagonal A with 1x1 blocks for real eigenvalues, 2x2 blocks
/// [sigma omega; -omega sigma] (omega > 0) for complex pairs, and real Jordan blocks (lambda on
/// the diagonal, 1 on the superdiagonal) for a repeated real eigenvalue with a single chain.
/// Computed by ordered real Schur + Sylvester decoupling of eigenvalue clusters (Bavely-Stewart),
/// then a Jordan chain basis inside each cluster. A cluster that is neither (e.g. a repeated
/// complex pair, or several chains of one eigenvalue) is left as its upper quasi-triangular
/// Schur block. Blocks are ordered by decreasing real part, then increasing imaginary part.
TransformedRealization modal_form(const StateSpace& sys, const ModalOptions& options = {});

/// modal_form with ModalScaling::EqualInputOutputNorm.
TransformedRealization normalized_modal_form(const StateSpace& sys);

/// Hankel singular values of a stable system, descending (sqrt of eig(Wc Wo)).
/// Throws InvalidArgument for unstable systems.
Eigen::VectorXd hankel_singular_values(const StateSpace& sys);

/// Balanced realization by the square-root method: Cholesky factors of the controllability and
/// observability Gramians, SVD of their product, Wc = Wo = diag(hankel singular values).
/// If the system has poles on or outside the stability boundary (e.g. an integrator), the
/// stable and the remaining parts are decoupled first (ordered Schur + Sylvester); the stable
/// part is balanced and placed first, the rest is put in normalized modal form (each block scaled
/// to equal input and output norm, so the unstable part is not left badly scaled) and placed last.
/// Throws NumericalError when the stable part is not minimal (a zero Hankel singular value,
/// below 1e-12 relative): reduce it with minimal_realization first.
TransformedRealization balanced_realization(const StateSpace& sys);

/// Ordered real Schur form: T orthogonal, A upper quasi-triangular; the eigenvalues chosen by
/// `select` (default: the stable ones) come first.
TransformedRealization schur_form(const StateSpace& sys,
                                  const EigenvalueSelector& select = nullptr);

}  // namespace keel
