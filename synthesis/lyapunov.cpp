#include "synthesis/lyapunov.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <lapacke.h>

#include "base/error.hpp"
#include "synthesis/schur.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;

std::string dims(const Eigen::Ref<const MatrixXd>& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

void require_square(const Eigen::Ref<const MatrixXd>& M, const char* who, const char* name) {
  if (M.rows() != M.cols()) {
    throw InvalidArgument(std::string(who) + ": " + name + " is " + dims(M) +
                          ", expected a square matrix");
  }
}

void require_shape(const Eigen::Ref<const MatrixXd>& M, Index rows, Index cols, const char* who,
                   const char* name) {
  if (M.rows() != rows || M.cols() != cols) {
    throw InvalidArgument(std::string(who) + ": " + name + " is " + dims(M) + ", expected " +
                          std::to_string(rows) + "x" + std::to_string(cols));
  }
}

void require_finite(const Eigen::Ref<const MatrixXd>& M, const char* who, const char* name) {
  if (!M.allFinite()) {
    throw InvalidArgument(std::string(who) + ": " + name + " has a non-finite entry");
  }
}

void require_symmetric(const Eigen::Ref<const MatrixXd>& M, const char* who, const char* name) {
  const double asym = (M - M.transpose()).norm();
  if (asym > 1e-10 * M.norm()) {
    throw InvalidArgument(
        std::string(who) + ": " + name +
        " is not symmetric (||M - M^T||_F / ||M||_F = " + std::to_string(asym / M.norm()) + ")");
  }
}

/// Starting indices of the diagonal blocks of an upper quasi-triangular matrix (LAPACK sets the
/// subdiagonal entries outside the 2x2 blocks exactly to zero), with a final sentinel T.rows().
std::vector<Index> diagonal_blocks(const MatrixXd& T) {
  std::vector<Index> starts;
  const Index n = T.rows();
  for (Index k = 0; k < n;) {
    starts.push_back(k);
    k += (k + 1 < n && T(k + 1, k) != 0.0) ? 2 : 1;
  }
  starts.push_back(n);
  return starts;
}

/// Solves Ta Y Tb - Y = F for Y by Bartels-Stewart back substitution; Ta (n x n) and Tb (m x m)
/// upper quasi-triangular. Block (i, j) of Y depends on blocks (k, l) with k >= i and l <= j,
/// so column blocks are processed left to right and, within one, row blocks bottom to top.
/// Each block needs a small (<= 4 x 4) Kronecker solve (kron(Tb_jj^T, Ta_ii) - I) vec Y_ij.
MatrixXd solve_quasi_triangular_stein(const MatrixXd& Ta, const MatrixXd& Tb, const MatrixXd& F,
                                      const char* who, const char* why_singular) {
  const Index n = Ta.rows();
  const Index m = Tb.rows();
  const std::vector<Index> rb = diagonal_blocks(Ta);
  const std::vector<Index> cb = diagonal_blocks(Tb);
  const double eps = std::numeric_limits<double>::epsilon();
  // A block system counts as singular when its smallest singular value is below this: a
  // product of eigenvalues lambda_i(A) mu_j(B) is within rounding of 1.
  const double scale = std::max(1.0, Ta.cwiseAbs().maxCoeff() * Tb.cwiseAbs().maxCoeff());
  const double smin = 4.0 * eps * scale;
  auto singular = [&]() {
    return NumericalError(std::string(who) + ": the equation is singular or nearly so (" +
                          why_singular + ")");
  };

  MatrixXd Y = MatrixXd::Zero(n, m);
  for (std::size_t jb = 0; jb + 1 < cb.size(); ++jb) {
    const Index j0 = cb[jb];
    const Index bj = cb[jb + 1] - j0;
    // G = F_j - Ta * sum_{l < j} Y_l Tb_lj  (n x bj)
    MatrixXd G = F.middleCols(j0, bj);
    if (j0 > 0) G.noalias() -= Ta * (Y.leftCols(j0) * Tb.block(0, j0, j0, bj));
    const MatrixXd Tbjj = Tb.block(j0, j0, bj, bj);
    // Ta Y_j Tbjj - Y_j = G, row blocks bottom-up.
    for (std::size_t ib = rb.size() - 1; ib-- > 0;) {
      const Index i0 = rb[ib];
      const Index bi = rb[ib + 1] - i0;
      const Index below = n - (i0 + bi);
      MatrixXd rhs = G.middleRows(i0, bi);
      if (below > 0) {
        rhs.noalias() -=
            (Ta.block(i0, i0 + bi, bi, below) * Y.block(i0 + bi, j0, below, bj)) * Tbjj;
      }
      const MatrixXd Taii = Ta.block(i0, i0, bi, bi);
      if (bi == 1 && bj == 1) {
        const double d = Taii(0, 0) * Tbjj(0, 0) - 1.0;
        if (std::abs(d) <= smin) throw singular();
        Y(i0, j0) = rhs(0, 0) / d;
        continue;
      }
      // vec(Taii Y Tbjj) = kron(Tbjj^T, Taii) vec(Y), column-major vec.
      const Index k = bi * bj;
      MatrixXd M(k, k);
      for (Index c = 0; c < bj; ++c) {
        for (Index r = 0; r < bj; ++r) {
          M.block(r * bi, c * bi, bi, bi) = Tbjj(c, r) * Taii;
        }
      }
      M -= MatrixXd::Identity(k, k);
      Eigen::JacobiSVD<MatrixXd> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
      if (svd.singularValues()(k - 1) <= smin) throw singular();
      const Eigen::VectorXd v = svd.solve(Eigen::Map<const Eigen::VectorXd>(rhs.data(), k));
      Y.block(i0, j0, bi, bj) = Eigen::Map<const MatrixXd>(v.data(), bi, bj);
    }
  }
  if (!Y.allFinite()) {
    throw NumericalError(std::string(who) + ": the solution overflowed (equation nearly singular)");
  }
  return Y;
}

/// Calls dtrsyl for op(Ta) Y + Y op(Tb) = F (F overwritten by Y) and undoes the scaling.
void trsyl(char trana, char tranb, const MatrixXd& Ta, const MatrixXd& Tb, MatrixXd& F,
           const char* who, const char* why_singular) {
  const lapack_int n = static_cast<lapack_int>(Ta.rows());
  const lapack_int m = static_cast<lapack_int>(Tb.rows());
  double scale = 1.0;
  const lapack_int info = LAPACKE_dtrsyl(LAPACK_COL_MAJOR, trana, tranb, 1, n, m, Ta.data(), n,
                                         Tb.data(), m, F.data(), n, &scale);
  if (info == 1) {
    throw NumericalError(std::string(who) + ": the equation is singular or nearly so (" +
                         why_singular + "); LAPACK dtrsyl had to perturb it");
  }
  if (info != 0) {
    throw NumericalError(std::string(who) +
                         ": LAPACK dtrsyl failed (info = " + std::to_string(info) + ")");
  }
  // dtrsyl returns X with op(Ta) X + X op(Tb) = scale * F (scale <= 1 avoids overflow).
  if (scale != 1.0) F /= scale;
  if (!F.allFinite()) {
    throw NumericalError(std::string(who) + ": the solution overflowed (equation nearly singular)");
  }
}

// A, B square, C of size rows(A) x rows(B), all finite.
void validate_sylvester(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B,
                        const Eigen::Ref<const MatrixXd>& C, const char* who) {
  require_square(A, who, "A");
  require_square(B, who, "B");
  require_shape(C, A.rows(), B.rows(), who, "C");
  require_finite(A, who, "A");
  require_finite(B, who, "B");
  require_finite(C, who, "C");
}

// A square, Q of the size of A, both finite.
void validate_lyapunov(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& Q,
                       const char* who) {
  require_square(A, who, "A");
  require_shape(Q, A.rows(), A.rows(), who, "Q");
  require_finite(A, who, "A");
  require_finite(Q, who, "Q");
}

}  // namespace

Eigen::MatrixXd solve_sylvester(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                const Eigen::Ref<const Eigen::MatrixXd>& B,
                                const Eigen::Ref<const Eigen::MatrixXd>& C) {
  constexpr const char* who = "solve_sylvester";
  validate_sylvester(A, B, C, who);
  if (A.rows() == 0 || B.rows() == 0) return MatrixXd::Zero(A.rows(), B.rows());
  // A = U Ta U^T, B = V Tb V^T  =>  Ta Y + Y Tb = U^T C V with X = U Y V^T.
  const RealSchur sa = real_schur(A);
  const RealSchur sb = real_schur(B);
  MatrixXd F = sa.Z.transpose() * C * sb.Z;
  trsyl('N', 'N', sa.T, sb.T, F, who, "A and -B have a common or close eigenvalue");
  return sa.Z * F * sb.Z.transpose();
}

Eigen::MatrixXd solve_discrete_sylvester(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                         const Eigen::Ref<const Eigen::MatrixXd>& B,
                                         const Eigen::Ref<const Eigen::MatrixXd>& C) {
  constexpr const char* who = "solve_discrete_sylvester";
  validate_sylvester(A, B, C, who);
  if (A.rows() == 0 || B.rows() == 0) return MatrixXd::Zero(A.rows(), B.rows());
  // Ta Y Tb - Y = U^T C V with X = U Y V^T.
  const RealSchur sa = real_schur(A);
  const RealSchur sb = real_schur(B);
  const MatrixXd Y =
      solve_quasi_triangular_stein(sa.T, sb.T, sa.Z.transpose() * C * sb.Z, who,
                                   "lambda mu = 1 for an eigenvalue lambda of A and mu of B");
  return sa.Z * Y * sb.Z.transpose();
}

Eigen::MatrixXd solve_lyapunov(const Eigen::Ref<const Eigen::MatrixXd>& A,
                               const Eigen::Ref<const Eigen::MatrixXd>& Q) {
  constexpr const char* who = "solve_lyapunov";
  validate_lyapunov(A, Q, who);
  require_symmetric(Q, who, "Q");
  if (A.rows() == 0) return MatrixXd(0, 0);
  // A = U T U^T  =>  T Y + Y T^T = -U^T Q U with X = U Y U^T (one Schur form suffices).
  const RealSchur s = real_schur(A);
  MatrixXd F = -(s.Z.transpose() * Q * s.Z);
  trsyl('N', 'T', s.T, s.T, F, who, "lambda_i + lambda_j = 0 for eigenvalues of A");
  MatrixXd X = s.Z * F * s.Z.transpose();
  return 0.5 * (X + X.transpose());
}

Eigen::MatrixXd solve_discrete_lyapunov(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                        const Eigen::Ref<const Eigen::MatrixXd>& Q) {
  constexpr const char* who = "solve_discrete_lyapunov";
  validate_lyapunov(A, Q, who);
  require_symmetric(Q, who, "Q");
  const Index n = A.rows();
  if (n == 0) return MatrixXd(0, 0);
  // A = U T U^T  =>  T Y T^T - Y = -U^T Q U. T^T is lower quasi-triangular; with the reversal
  // permutation J, Tr = J T^T J is upper quasi-triangular and W = Y J solves T W Tr - W = F J.
  const RealSchur s = real_schur(A);
  const MatrixXd Tr = s.T.transpose().reverse();
  const MatrixXd F = -(s.Z.transpose() * Q * s.Z);
  const MatrixXd W = solve_quasi_triangular_stein(s.T, Tr, F.rowwise().reverse(), who,
                                                  "lambda_i lambda_j = 1 for eigenvalues of A");
  const MatrixXd Y = W.rowwise().reverse();
  MatrixXd X = s.Z * Y * s.Z.transpose();
  return 0.5 * (X + X.transpose());
}

}  // namespace keel
