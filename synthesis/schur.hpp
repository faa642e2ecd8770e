// Real Schur and generalized real Schur (QZ) decompositions with eigenvalue reordering,
// thin wrappers over LAPACK dgees/dtrsen and dgges/dtgsen; and the eigenvalues alone (dgeev).
#pragma once

#include <complex>
#include <functional>

#include "synthesis/eigen.hpp"

namespace keel {

/// Predicate choosing eigenvalues to move to the leading block. Complex conjugate pairs are
/// moved together (LAPACK selects a pair when either member is selected).
using EigenvalueSelector = std::function<bool(std::complex<double>)>;

/// A = Z T Z^T with Z orthogonal and T upper quasi-triangular (1x1 and standardized 2x2 blocks).
struct RealSchur {
  Eigen::MatrixXd T;
  Eigen::MatrixXd Z;
  Eigen::VectorXcd eigenvalues;  ///< diagonal of T in order
  Eigen::Index selected = 0;     ///< size of the leading block holding the selected eigenvalues
};

/// Real Schur form of a square matrix; if `select` is given, the selected eigenvalues are
/// reordered to the top-left block (dtrsen). Throws NumericalError on LAPACK failure
/// (non-convergence, or a reordering that would be ill-conditioned).
RealSchur real_schur(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const EigenvalueSelector& select = nullptr);

/// Every eigenvalue of the square matrix A (LAPACK dgeev with balancing, no eigenvectors), in
/// LAPACK's order (a complex pair as lambda, conj(lambda)). About 2x faster than Eigen's
/// EigenSolver from n = 150 (and not instrumented in sanitizer builds). Throws NumericalError
/// naming `what` when dgeev does not converge.
Eigen::VectorXcd lapack_eigenvalues(Eigen::MatrixXd A, const char* what = "lapack_eigenvalues");

/// Generalized real Schur form of the pencil (A, B): A = Q S Z^T, B = Q T Z^T, S quasi-upper
/// triangular, T upper triangular. Generalized eigenvalue k is alpha[k] / beta[k]
/// (beta = 0: infinite eigenvalue).
struct GeneralizedSchur {
  Eigen::MatrixXd S, T, Q, Z;
  Eigen::VectorXcd alpha;
  Eigen::VectorXd beta;
  Eigen::Index selected = 0;
};

/// Predicate on a generalized eigenvalue given as (alpha, beta), lambda = alpha / beta.
using GeneralizedEigenvalueSelector = std::function<bool(std::complex<double>, double)>;

/// QZ decomposition of (A, B) with optional reordering of the selected eigenvalues to the
/// leading block (dtgsen). Throws NumericalError on LAPACK failure.
GeneralizedSchur generalized_schur(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                   const Eigen::Ref<const Eigen::MatrixXd>& B,
                                   const GeneralizedEigenvalueSelector& select = nullptr);

}  // namespace keel
