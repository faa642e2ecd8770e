// Singular values only, by LAPACK's divide-and-conquer SVD (dgesdd / zgesdd with JOBZ = 'N':
// bidiagonalization and dqds), for the frequency sweeps of the stability radii and the peak
// certificates, which need the largest one or two of many medium-sized matrices. Accurate to
// about eps * sigma_max in each value (not to high relative accuracy in the small ones, which
// JacobiSVD gives): use JacobiSVD where a small singular value matters relatively (condition
// numbers, rank decisions).
#pragma once

#include <cstddef>

#include "synthesis/eigen.hpp"

namespace keel {

/// The min(rows, cols) singular values of M, in decreasing order (empty for an empty M). Throws
/// NumericalError if LAPACK reports no convergence.
Eigen::VectorXd singular_values(const Eigen::Ref<const Eigen::MatrixXd>& M);
Eigen::VectorXd singular_values(const Eigen::Ref<const Eigen::MatrixXcd>& M);

/// Zero complex elements the complex singular_values places after the copy of an m-row matrix it
/// hands to zgesdd: OpenBLAS 0.3.21 (Debian 12) has an out-of-bounds read in its Haswell/Zen
/// zgemv_n kernel (OpenBLAS issue #4013, fixed upstream in 0.3.22) that reads up to one column
/// past the end of the matrix and crashes when that lands on an unmapped page. Measured here: at
/// most 0.995 columns for every size up to 60 x 60 and at sizes to 400 x 400 (Haswell kernel;
/// CI's machines take the Zen one); the slack is two columns plus 64 elements, twice that.
/// tests/synthesis/test_svd.cpp checks it behind a guard page.
std::ptrdiff_t zgesdd_slack(std::ptrdiff_t rows);

}  // namespace keel
