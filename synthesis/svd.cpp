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

Eigen::VectorXd singular_values(const Eigen::Ref<const Eigen::MatrixXcd>& M) {
  const lapack_int m = static_cast<lapack_int>(M.rows()), n = static_cast<lapack_int>(M.cols());
  Eigen::VectorXd s(std::min(m, n));
  if (s.size() == 0) return s;
  Eigen::MatrixXcd a = M;
  check(LAPACKE_zgesdd(LAPACK_COL_MAJOR, 'N', m, n, a.data(), m, s.data(), nullptr, 1, nullptr, 1),
        "zgesdd");
  return s;
}

}  // namespace keel
