#include "synthesis/svd.hpp"

#include <complex>
#include <string>

// LAPACKE's complex types as std::complex (layout-compatible with C99 _Complex).
#define lapack_complex_float std::complex<float>
#define lapack_complex_double std::complex<double>
#include <lapacke.h>

#include "base/error.hpp"

namespace keel {

namespace {

void check(lapack_int info, const char* routine) {
  if (info != 0) {
    throw NumericalError(std::string(routine) + ": no convergence (info " + std::to_string(info) +
                         ")");
  }
}

}  // namespace

Eigen::VectorXd singular_values(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  const lapack_int m = static_cast<lapack_int>(M.rows()), n = static_cast<lapack_int>(M.cols());
  Eigen::VectorXd s(std::min(m, n));
  if (s.size() == 0) return s;
  Eigen::MatrixXd a = M;  // overwritten by dgesdd
  check(LAPACKE_dgesdd(LAPACK_COL_MAJOR, 'N', m, n, a.data(), m, s.data(), nullptr, 1, nullptr, 1),
        "dgesdd");
  return s;
}

std::ptrdiff_t zgesdd_slack(std::ptrdiff_t rows) {
  return 2 * rows + 64;
}

Eigen::VectorXd singular_values(const Eigen::Ref<const Eigen::MatrixXcd>& M) {
  const lapack_int m = static_cast<lapack_int>(M.rows()), n = static_cast<lapack_int>(M.cols());
  Eigen::VectorXd s(std::min(m, n));
  if (s.size() == 0) return s;
  // The m x n matrix followed by zgesdd_slack(m) zeros (see svd.hpp: OpenBLAS 0.3.21's zgemv_n
  // reads up to a column past the end of the matrix it is given).
  Eigen::VectorXcd buffer = Eigen::VectorXcd::Zero(M.size() + zgesdd_slack(m));
  Eigen::Map<Eigen::MatrixXcd>(buffer.data(), m, n) = M;
  check(LAPACKE_zgesdd(LAPACK_COL_MAJOR, 'N', m, n, buffer.data(), m, s.data(), nullptr, 1, nullptr,
                       1),
        "zgesdd");
  return s;
}

}  // namespace keel
