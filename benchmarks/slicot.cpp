// The one place that calls SLICOT: Fortran 77 prototypes (column-major arrays, every argument by
// pointer, INTEGER and LOGICAL as 32-bit int, the hidden CHARACTER lengths as size_t after the
// last argument, gfortran's convention) and documented minimum workspace sizes (SLICOT 5.0 has no
// workspace queries in these routines; a larger block size is given where "prefer larger").
#include "benchmarks/slicot.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "base/error.hpp"

namespace keel::bench {

#if KEEL_WITH_SLICOT

using Eigen::MatrixXd;
using fint = int;

extern "C" {
void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo,
             const char* jobl, const char* sort, const fint* n, const fint* m, const fint* p,
             const double* a, const fint* lda, const double* b, const fint* ldb, double* q,
             const fint* ldq, double* r, const fint* ldr, double* l, const fint* ldl, double* rcond,
             double* x, const fint* ldx, double* alfar, double* alfai, double* beta, double* s,
             const fint* lds, double* t, const fint* ldt, double* u, const fint* ldu,
             const double* tol, fint* iwork, double* dwork, const fint* ldwork, fint* bwork,
             fint* info, std::size_t, std::size_t, std::size_t, std::size_t, std::size_t,
             std::size_t);
void sb03md_(const char* dico, const char* job, const char* fact, const char* trana, const fint* n,
             double* a, const fint* lda, double* u, const fint* ldu, double* c, const fint* ldc,
             double* scale, double* sep, double* ferr, double* wr, double* wi, fint* iwork,
             double* dwork, const fint* ldwork, fint* info, std::size_t, std::size_t, std::size_t,
             std::size_t);
void sb04md_(const fint* n, const fint* m, double* a, const fint* lda, double* b, const fint* ldb,
             double* c, const fint* ldc, double* z, const fint* ldz, fint* iwork, double* dwork,
             const fint* ldwork, fint* info);
void ab13dd_(const char* dico, const char* jobe, const char* equil, const char* jobd, const fint* n,
             const fint* m, const fint* p, double* fpeak, const double* a, const fint* lda,
             const double* e, const fint* lde, const double* b, const fint* ldb, const double* c,
             const fint* ldc, const double* d, const fint* ldd, double* gpeak, const double* tol,
             fint* iwork, double* dwork, const fint* ldwork, std::complex<double>* cwork,
             const fint* lcwork, fint* info, std::size_t, std::size_t, std::size_t, std::size_t);
}

namespace {

fint to_fint(Eigen::Index v) {
  if (v > std::numeric_limits<fint>::max()) {
    throw InvalidArgument("SLICOT: dimension " + std::to_string(v) + " exceeds a Fortran INTEGER");
  }
  return static_cast<fint>(v);
}

std::vector<double> workspace(long long size) {
  if (size > std::numeric_limits<fint>::max()) {
    throw InvalidArgument("SLICOT: workspace of " + std::to_string(size) +
                          " doubles exceeds a Fortran INTEGER");
  }
  return std::vector<double>(static_cast<std::size_t>(std::max(size, 1LL)));
}

void check_info(const char* routine, fint info, const std::string& meaning) {
  if (info == 0) return;
  throw NumericalError(std::string(routine) + ": INFO = " + std::to_string(info) +
                       (meaning.empty() ? "" : " (" + meaning + ")"));
}

std::string sb02od_meaning(fint info) {
  switch (info) {
    case 1:
      return "the extended matrix pencil is singular";
    case 2:
      return "the QZ algorithm failed";
    case 3:
      return "reordering of the generalized eigenvalues failed";
    case 4:
      return "after reordering, roundoff moved eigenvalues across the boundary";
    case 5:
      return "the computed stable subspace does not have dimension N";
    case 6:
      return "singular matrix while solving for X";
    default:
      return info < 0 ? "illegal argument " + std::to_string(-info) : "";
  }
}

MatrixXd riccati(char dico, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                 const MatrixXd& R, const MatrixXd& S) {
  const Eigen::Index n = A.rows(), m = B.cols();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != m ||
      R.cols() != m || (S.size() && (S.rows() != n || S.cols() != m))) {
    throw InvalidArgument("SB02OD: inconsistent dimensions");
  }
  const fint N = to_fint(n), M = to_fint(m), P = 0, one = 1;
  const fint nnm = to_fint(2 * n + m), nn = to_fint(2 * n);
  MatrixXd q = Q, r = R, l = S.size() ? S : MatrixXd::Zero(n, m), x(n, n);
  MatrixXd s(nnm, nnm), t(nnm, nn), u(nn, nn);
  std::vector<double> alfar(2 * n), alfai(2 * n), beta(2 * n);
  // LDWORK >= max(7 (2N + 1) + 16, 16 N, 2N + M, 3M); "prefer larger": room for a block size
  // of 64 in DGGES/DGEQRF on the 2N + M columns.
  const long long min_work =
      std::max<long long>({7 * (2 * n + 1) + 16, 16 * n, 2 * n + m, 3 * m, 3});
  const long long ld = std::max<long long>(min_work, 64LL * (2 * n + m) + 8 * n + 16);
  std::vector<double> dwork = workspace(ld);
  const fint ldwork = static_cast<fint>(dwork.size());
  std::vector<fint> iwork(static_cast<std::size_t>(std::max<Eigen::Index>({1, m, 2 * n}))),
      bwork(static_cast<std::size_t>(std::max<Eigen::Index>(1, 2 * n)));
  double rcond = 0.0, tol = 0.0;  // TOL <= 0: SLICOT's default, machine epsilon
  fint info = 0;
  const char jobl = S.size() ? 'N' : 'Z';
  sb02od_(&dico, "B", "N", "U", &jobl, "S", &N, &M, &P, A.data(), &N, B.data(), &N, q.data(), &N,
          r.data(), &M, l.data(), &N, &rcond, x.data(), &N, alfar.data(), alfai.data(), beta.data(),
          s.data(), &nnm, t.data(), &nnm, u.data(), &nn, &tol, iwork.data(), dwork.data(), &ldwork,
          bwork.data(), &info, one, one, one, one, one, one);
  check_info("SB02OD", info, sb02od_meaning(info));
  return x;
}

}  // namespace

bool slicot_built_in() {
  return true;
}

MatrixXd slicot_care(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                     const MatrixXd& S) {
  return riccati('C', A, B, Q, R, S);
}

MatrixXd slicot_dare(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                     const MatrixXd& S) {
  return riccati('D', A, B, Q, R, S);
}

MatrixXd slicot_lyapunov(const MatrixXd& A, const MatrixXd& Q) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || Q.rows() != n || Q.cols() != n) {
    throw InvalidArgument("SB03MD: inconsistent dimensions");
  }
  const fint N = to_fint(n);
  MatrixXd a = A, u(n, n), c = -Q;  // TRANA = 'T': A X + X A^T = scale C with C = -Q
  std::vector<double> wr(n), wi(n);
  // JOB = 'X', FACT = 'N': LDWORK >= max(N^2, 3N); more for DGEES's blocked Hessenberg step.
  std::vector<double> dwork =
      workspace(std::max<long long>({static_cast<long long>(n) * n, 3LL * n, 64LL * n + 16}));
  const fint ldwork = static_cast<fint>(dwork.size());
  fint iwork = 0, info = 0;  // IWORK is not referenced for JOB = 'X'
  double scale = 1.0, sep = 0.0, ferr = 0.0;
  sb03md_("C", "X", "N", "T", &N, a.data(), &N, u.data(), &N, c.data(), &N, &scale, &sep, &ferr,
          wr.data(), wi.data(), &iwork, dwork.data(), &ldwork, &info, 1, 1, 1, 1);
  check_info("SB03MD", info,
             info == N + 1 ? "A and -A^T have common or close eigenvalues; perturbed values used"
             : info > 0    ? "the QR algorithm failed"
                           : "illegal argument " + std::to_string(-info));
  if (scale != 1.0) {
    throw NumericalError("SB03MD: SCALE = " + std::to_string(scale) +
                         " (the solution was scaled down to avoid overflow)");
  }
  return c;
}

MatrixXd slicot_sylvester(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C) {
  const Eigen::Index n = A.rows(), m = B.rows();
  if (A.cols() != n || B.cols() != m || C.rows() != n || C.cols() != m) {
    throw InvalidArgument("SB04MD: inconsistent dimensions");
  }
  const fint N = to_fint(n), M = to_fint(m);
  MatrixXd a = A, b = B, c = C, z(m, m);
  std::vector<fint> iwork(static_cast<std::size_t>(std::max<Eigen::Index>(1, 4 * n)));
  // LDWORK >= max(1, 2N^2 + 8N, 5M, N + M); with N M more the transformations use BLAS 3.
  std::vector<double> dwork =
      workspace(std::max<long long>({2LL * n * n + 8 * n, 5LL * m, static_cast<long long>(n) + m}) +
                static_cast<long long>(n) * m + 64LL * (n + m));
  const fint ldwork = static_cast<fint>(dwork.size());
  fint info = 0;
  sb04md_(&N, &M, a.data(), &N, b.data(), &M, c.data(), &N, z.data(), &M, iwork.data(),
          dwork.data(), &ldwork, &info);
  check_info("SB04MD", info,
             info < 0    ? "illegal argument " + std::to_string(-info)
             : info <= M ? "the QR algorithm failed"
                         : "singular system for column " + std::to_string(info - M) + " of X");
  return c;
}

SlicotNorm slicot_linf_norm(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C,
                            const MatrixXd& D, double sample_time, double tolerance) {
  const Eigen::Index n = A.rows(), m = B.cols(), p = C.rows();
  if (A.cols() != n || B.rows() != n || C.cols() != n || D.rows() != p || D.cols() != m) {
    throw InvalidArgument("AB13DD: inconsistent dimensions");
  }
  const fint N = to_fint(n), M = to_fint(m), P = to_fint(p), one = 1;
  const fint ldn = std::max<fint>(1, N), ldp = std::max<fint>(1, P);
  const long long nl = n, ml = m, pl = p, mn = std::min(ml, pl), mx = std::max(ml, pl);
  // The documented upper bound of the minimum LDWORK (any DICO, JOBE, JOBD) and LCWORK, with
  // room for blocked LAPACK calls.
  std::vector<double> dwork =
      workspace(15 * nl * nl + pl * pl + ml * ml + (6 * nl + 3) * (pl + ml) + 4 * pl * ml +
                nl * ml + 22 * nl + 7 * mn + 64 * nl);
  const fint ldwork = static_cast<fint>(dwork.size());
  const long long lc = std::max(1LL, (nl + ml) * (nl + pl) + 2 * mn + mx) + 64 * (nl + ml);
  if (lc > std::numeric_limits<fint>::max()) throw InvalidArgument("AB13DD: workspace too large");
  std::vector<std::complex<double>> cwork(static_cast<std::size_t>(lc));
  const fint lcwork = static_cast<fint>(lc);
  std::vector<fint> iwork(static_cast<std::size_t>(std::max<Eigen::Index>(1, n)));
  double fpeak[2] = {0.0, 1.0}, gpeak[2] = {0.0, 0.0};
  const double e = 0.0;  // JOBE = 'I': E not referenced
  fint info = 0;
  const char dico = sample_time > 0 ? 'D' : 'C';
  const bool with_d = D.size() > 0 && D.cwiseAbs().maxCoeff() > 0.0;
  const char jobd = with_d ? 'D' : 'Z';
  ab13dd_(&dico, "I", "N", &jobd, &N, &M, &P, fpeak, A.data(), &ldn, &e, &one, B.data(), &ldn,
          C.data(), &ldp, D.data(), &ldp, gpeak, &tolerance, iwork.data(), dwork.data(), &ldwork,
          cwork.data(), &lcwork, &info, 1, 1, 1, 1);
  check_info("AB13DD", info,
             info == 1   ? "E is numerically singular"
             : info == 2 ? "the QR or QZ algorithm did not converge"
             : info == 3 ? "the SVD did not converge"
             : info == 4 ? "the tolerance is too small; no convergence"
                         : "illegal argument " + std::to_string(-info));
  SlicotNorm out;
  out.norm = gpeak[1] == 0.0 ? std::numeric_limits<double>::infinity() : gpeak[0] / gpeak[1];
  const double omega =
      fpeak[1] == 0.0 ? std::numeric_limits<double>::infinity() : fpeak[0] / fpeak[1];
  out.frequency = sample_time > 0 ? omega / sample_time : omega;
  return out;
}

#else  // no SLICOT in this build

bool slicot_built_in() {
  return false;
}

Eigen::MatrixXd slicot_care(const Eigen::MatrixXd&, const Eigen::MatrixXd&, const Eigen::MatrixXd&,
                            const Eigen::MatrixXd&, const Eigen::MatrixXd&) {
  throw SlicotNotBuilt();
}
Eigen::MatrixXd slicot_dare(const Eigen::MatrixXd&, const Eigen::MatrixXd&, const Eigen::MatrixXd&,
                            const Eigen::MatrixXd&, const Eigen::MatrixXd&) {
  throw SlicotNotBuilt();
}
Eigen::MatrixXd slicot_lyapunov(const Eigen::MatrixXd&, const Eigen::MatrixXd&) {
  throw SlicotNotBuilt();
}
Eigen::MatrixXd slicot_sylvester(const Eigen::MatrixXd&, const Eigen::MatrixXd&,
                                 const Eigen::MatrixXd&) {
  throw SlicotNotBuilt();
}
SlicotNorm slicot_linf_norm(const Eigen::MatrixXd&, const Eigen::MatrixXd&, const Eigen::MatrixXd&,
                            const Eigen::MatrixXd&, double, double) {
  throw SlicotNotBuilt();
}

#endif

}  // namespace keel::bench
