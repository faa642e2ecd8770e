#include "synthesis/schur.hpp"

#include <string>
#include <vector>

#include <lapacke.h>

#include "base/error.hpp"

namespace keel {

namespace {

void require_square_finite(const Eigen::Ref<const Eigen::MatrixXd>& A, const char* who,
                           const char* name) {
  if (A.rows() != A.cols()) {
    throw InvalidArgument(std::string(who) + ": " + name + " is " + std::to_string(A.rows()) + "x" +
                          std::to_string(A.cols()) + ", expected a square matrix");
  }
  if (!A.allFinite()) {
    throw InvalidArgument(std::string(who) + ": " + name + " has a non-finite entry");
  }
}

}  // namespace

Eigen::VectorXcd lapack_eigenvalues(Eigen::MatrixXd A, const char* what) {
  if (A.rows() != A.cols()) throw InvalidArgument(std::string(what) + ": matrix is not square");
  const lapack_int n = static_cast<lapack_int>(A.rows());
  Eigen::VectorXcd out(n);
  if (n == 0) return out;
  Eigen::VectorXd wr(n), wi(n);
  double dummy = 0.0;
  const lapack_int info = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', n, A.data(), n, wr.data(),
                                        wi.data(), &dummy, 1, &dummy, 1);
  if (info != 0) {
    throw NumericalError(std::string(what) +
                         ": LAPACK dgeev failed (info = " + std::to_string(info) + ")");
  }
  for (lapack_int k = 0; k < n; ++k) out[k] = {wr[k], wi[k]};
  return out;
}

RealSchur real_schur(const Eigen::Ref<const Eigen::MatrixXd>& A, const EigenvalueSelector& select) {
  require_square_finite(A, "real_schur", "A");
  const lapack_int n = static_cast<lapack_int>(A.rows());
  RealSchur out;
  out.T = A;
  out.Z = Eigen::MatrixXd::Identity(n, n);
  out.eigenvalues.resize(n);
  if (n == 0) return out;
  Eigen::VectorXd wr(n), wi(n);
  lapack_int sdim = 0;
  lapack_int info = LAPACKE_dgees(LAPACK_COL_MAJOR, 'V', 'N', nullptr, n, out.T.data(), n, &sdim,
                                  wr.data(), wi.data(), out.Z.data(), n);
  if (info != 0) {
    throw NumericalError("real_schur: LAPACK dgees failed (info = " + std::to_string(info) +
                         "): the QR algorithm did not converge");
  }
  if (select) {
    std::vector<lapack_logical> sel(n, 0);
    for (lapack_int k = 0; k < n; ++k) sel[k] = select({wr[k], wi[k]}) ? 1 : 0;
    lapack_int m = 0;
    double s = 0.0, sep = 0.0;
    // Explicit workspace: LAPACKE_dtrsen's own allocation passes no iwork for job = 'N'.
    std::vector<double> work(static_cast<std::size_t>(n) * n + 1);
    std::vector<lapack_int> iwork(static_cast<std::size_t>(n) * n + 1);
    info = LAPACKE_dtrsen_work(LAPACK_COL_MAJOR, 'N', 'V', sel.data(), n, out.T.data(), n,
                               out.Z.data(), n, wr.data(), wi.data(), &m, &s, &sep, work.data(),
                               static_cast<lapack_int>(work.size()), iwork.data(),
                               static_cast<lapack_int>(iwork.size()));
    if (info != 0) {
      throw NumericalError("real_schur: LAPACK dtrsen could not reorder the Schur form (info = " +
                           std::to_string(info) +
                           "): selected and unselected eigenvalues are too close");
    }
    out.selected = m;
  }
  for (lapack_int k = 0; k < n; ++k) out.eigenvalues[k] = {wr[k], wi[k]};
  return out;
}

GeneralizedSchur generalized_schur(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                   const Eigen::Ref<const Eigen::MatrixXd>& B,
                                   const GeneralizedEigenvalueSelector& select) {
  require_square_finite(A, "generalized_schur", "A");
  require_square_finite(B, "generalized_schur", "B");
  if (A.rows() != B.rows()) {
    throw InvalidArgument("generalized_schur: B is " + std::to_string(B.rows()) + "x" +
                          std::to_string(B.cols()) + ", expected the size of A (" +
                          std::to_string(A.rows()) + ")");
  }
  const lapack_int n = static_cast<lapack_int>(A.rows());
  GeneralizedSchur out;
  out.S = A;
  out.T = B;
  out.Q = Eigen::MatrixXd::Identity(n, n);
  out.Z = Eigen::MatrixXd::Identity(n, n);
  out.alpha.resize(n);
  out.beta.resize(n);
  if (n == 0) return out;
  Eigen::VectorXd ar(n), ai(n), be(n);
  lapack_int sdim = 0;
  lapack_int info =
      LAPACKE_dgges(LAPACK_COL_MAJOR, 'V', 'V', 'N', nullptr, n, out.S.data(), n, out.T.data(), n,
                    &sdim, ar.data(), ai.data(), be.data(), out.Q.data(), n, out.Z.data(), n);
  if (info != 0) {
    throw NumericalError("generalized_schur: LAPACK dgges failed (info = " + std::to_string(info) +
                         "): the QZ iteration did not converge");
  }
  if (select) {
    std::vector<lapack_logical> sel(n, 0);
    for (lapack_int k = 0; k < n; ++k) sel[k] = select({ar[k], ai[k]}, be[k]) ? 1 : 0;
    lapack_int m = 0;
    double pl = 0.0, pr = 0.0;
    double dif[2] = {0.0, 0.0};
    std::vector<double> work(static_cast<std::size_t>(4) * n + 16 +
                             static_cast<std::size_t>(n) * n);
    std::vector<lapack_int> iwork(static_cast<std::size_t>(n) + 6);
    info = LAPACKE_dtgsen_work(
        LAPACK_COL_MAJOR, 0, 1, 1, sel.data(), n, out.S.data(), n, out.T.data(), n, ar.data(),
        ai.data(), be.data(), out.Q.data(), n, out.Z.data(), n, &m, &pl, &pr, dif, work.data(),
        static_cast<lapack_int>(work.size()), iwork.data(), static_cast<lapack_int>(iwork.size()));
    if (info != 0) {
      throw NumericalError(
          "generalized_schur: LAPACK dtgsen could not reorder the pencil (info = " +
          std::to_string(info) + "): selected and unselected eigenvalues are too close");
    }
    out.selected = m;
  }
  for (lapack_int k = 0; k < n; ++k) {
    out.alpha[k] = {ar[k], ai[k]};
    out.beta[k] = be[k];
  }
  return out;
}

}  // namespace keel
