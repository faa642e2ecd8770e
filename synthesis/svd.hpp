// Singular values only, by LAPACK's divide-and-conquer SVD (dgesdd / zgesdd with JOBZ = 'N':
// bidiagonalization and dqds), for the frequency sweeps of the stability radii and the peak
// certificates, which need the largest one or two of many medium-sized matrices. Accurate to
// about eps * sigma_max in each value (not to high relative accuracy in the small ones, which
// JacobiSVD gives): use JacobiSVD where a small singular value matters relatively (condition
// numbers, rank decisions).
#pragma once

#include "synthesis/eigen.hpp"

namespace keel {

/// The min(rows, cols) singular values of M, in decreasing order (empty for an empty M). Throws
/// NumericalError if LAPACK reports no convergence.
Eigen::VectorXd singular_values(const Eigen::Ref<const Eigen::MatrixXd>& M);
Eigen::VectorXd singular_values(const Eigen::Ref<const Eigen::MatrixXcd>& M);

}  // namespace keel
