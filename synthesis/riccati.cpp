#include "synthesis/riccati.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include <lapacke.h>

#include "base/error.hpp"
#include "synthesis/lyapunov.hpp"
#include "synthesis/schur.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using MatrixXl = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;

std::string shape_text(const Eigen::Ref<const MatrixXd>& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

std::string num(double x) {
  std::ostringstream os;
  os.precision(3);
  os << x;
  return os.str();
}

/// Validated Riccati data with the factorization of R.
struct RiccatiData {
  Index n = 0, m = 0;
  MatrixXd S;  ///< n x m (zeros when the caller passed an empty S)
  Eigen::LLT<MatrixXd> R_llt;
};

RiccatiData validate(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B,
                     const Eigen::Ref<const MatrixXd>& Q, const Eigen::Ref<const MatrixXd>& R,
                     const Eigen::Ref<const MatrixXd>& S, const std::string& who) {
  RiccatiData d;
  if (A.rows() != A.cols()) {
    throw InvalidArgument(who + ": A is " + shape_text(A) + ", expected a square matrix");
  }
  d.n = A.rows();
  if (B.rows() != d.n) {
    throw InvalidArgument(who + ": B has " + std::to_string(B.rows()) + " rows, expected " +
                          std::to_string(d.n) + " (rows of A)");
  }
  d.m = B.cols();
  const std::string nn = std::to_string(d.n) + "x" + std::to_string(d.n);
  const std::string mm = std::to_string(d.m) + "x" + std::to_string(d.m);
  const std::string nm = std::to_string(d.n) + "x" + std::to_string(d.m);
  if (Q.rows() != d.n || Q.cols() != d.n) {
    throw InvalidArgument(who + ": Q is " + shape_text(Q) + ", expected " + nn);
  }
  if (R.rows() != d.m || R.cols() != d.m) {
    throw InvalidArgument(who + ": R is " + shape_text(R) + ", expected " + mm + " (columns of B)");
  }
  const bool has_s = S.size() != 0;
  if (has_s && (S.rows() != d.n || S.cols() != d.m)) {
    throw InvalidArgument(who + ": S is " + shape_text(S) + ", expected " + nm + " or empty");
  }
  const std::pair<const char*, const Eigen::Ref<const MatrixXd>*> all[] = {
      {"A", &A}, {"B", &B}, {"Q", &Q}, {"R", &R}, {"S", &S}};
  for (const auto& [name, M] : all) {
    if (!M->allFinite()) throw InvalidArgument(who + ": " + name + " has a non-finite entry");
  }
  for (const auto& [name, M] : {std::pair{"Q", &Q}, std::pair{"R", &R}}) {
    const double asym = (*M - M->transpose()).norm();
    if (asym > 1e-10 * M->norm()) {
      throw InvalidArgument(who + ": " + name + " is not symmetric (||" + name + " - " + name +
                            "^T||_F / ||" + name + "||_F = " + num(asym / M->norm()) + ")");
    }
  }
  const MatrixXd Rs = 0.5 * (R + R.transpose());
  d.R_llt.compute(Rs);
  if (d.R_llt.info() != Eigen::Success) {
    throw InvalidArgument(who + ": R is not positive definite");
  }
  d.S = has_s ? MatrixXd(S) : MatrixXd(MatrixXd::Zero(d.n, d.m));
  return d;
}

/// X2 X1^-1 (X1, X2 n x n; not symmetrized) by an LU solve of X1^T P^T = X2^T; records cond_2(X1)
/// and refuses a numerically singular X1 (then no stabilizing solution exists).
MatrixXd solve_basis(const MatrixXd& X1, const MatrixXd& X2, double& cond, const std::string& who) {
  const Index n = X1.rows();
  Eigen::JacobiSVD<MatrixXd> svd(X1);
  const auto& sv = svd.singularValues();
  const double smax = sv(0);
  const double smin = sv(n - 1);
  cond = smin > 0.0 ? smax / smin : std::numeric_limits<double>::infinity();
  if (!(smin > static_cast<double>(n) * std::numeric_limits<double>::epsilon() * smax)) {
    throw NumericalError(who +
                         ": no stabilizing solution: the U11 block of the stable invariant "
                         "subspace is singular (cond = " +
                         num(cond) + "; an unstable mode is uncontrollable or unobservable)");
  }
  return X1.transpose().partialPivLu().solve(X2.transpose()).transpose();
}

void check_closed_loop(RiccatiSolution& sol, const Eigen::Ref<const MatrixXd>& A,
                       const Eigen::Ref<const MatrixXd>& B, bool discrete, const std::string& who) {
  const MatrixXd Acl = A - B * sol.K;
  sol.closed_loop_eigenvalues = Acl.eigenvalues();
  for (Index k = 0; k < sol.closed_loop_eigenvalues.size(); ++k) {
    const std::complex<double> z = sol.closed_loop_eigenvalues(k);
    const bool stable = discrete ? std::abs(z) < 1.0 : z.real() < 0.0;
    if (!stable) {
      throw NumericalError(who + ": the computed solution is not stabilizing (closed-loop " +
                           "eigenvalue " + num(z.real()) + (z.imag() < 0 ? "" : "+") +
                           num(z.imag()) + "i)");
    }
  }
}

void check_residual(const RiccatiSolution& sol, const RiccatiOptions& options,
                    const std::string& who) {
  if (!(sol.relative_residual <= options.max_relative_residual)) {
    throw NumericalError(who + ": relative residual " + num(sol.relative_residual) +
                         " exceeds max_relative_residual " + num(options.max_relative_residual) +
                         " (ill-conditioned problem; cond(U11) = " + num(sol.condition_u11) + ")");
  }
}

// A candidate solution with its gain, residual matrix and relative residual.
struct Candidate {
  MatrixXd P, K, res;
  double rel = 0.0, cond = 0.0;
  int steps = 0;
};

// Shared driver: Schur/QZ solution on the balanced problem, iterative refinement by Newton
// corrections while the residual exceeds 10 n eps, and the unbalanced problem as a fallback when
// the residual is still above 1e-12 (balancing can hurt as well as help).
//   solve(balance, cond) -> P;  evaluate(P, K, res) -> relative residual;
//   correction(K, res) -> dP solving the linearized equation (throws NumericalError if singular).
template <class Solve, class Evaluate, class Correction>
Candidate solve_and_refine(Index n, const RiccatiOptions& options, Solve solve, Evaluate evaluate,
                           Correction correction) {
  const double good = 10.0 * static_cast<double>(n) * std::numeric_limits<double>::epsilon();
  auto run = [&](bool balance) {
    Candidate c;
    c.P = solve(balance, c.cond);
    c.rel = evaluate(c.P, c.K, c.res);
    for (int step = 0; step < options.refinement_steps && c.rel > good; ++step) {
      MatrixXd dP;
      try {
        dP = correction(c.K, c.res);
      } catch (const NumericalError&) {
        break;
      }
      MatrixXd Pn = c.P + dP, Kn, resn;
      Pn = (0.5 * (Pn + Pn.transpose())).eval();
      const double rn = evaluate(Pn, Kn, resn);
      if (!(rn < c.rel)) break;
      c.P = std::move(Pn), c.K = std::move(Kn), c.res = std::move(resn), c.rel = rn;
      ++c.steps;
    }
    return c;
  };
  Candidate best = run(true);
  if (best.rel > 1e-12) {
    try {
      Candidate alt = run(false);
      if (alt.rel < best.rel) best = std::move(alt);
    } catch (const NumericalError&) {
      // keep the balanced solution
    }
  }
  return best;
}

}  // namespace

RiccatiSolution solve_care(const Eigen::Ref<const Eigen::MatrixXd>& A,
                           const Eigen::Ref<const Eigen::MatrixXd>& B,
                           const Eigen::Ref<const Eigen::MatrixXd>& Q,
                           const Eigen::Ref<const Eigen::MatrixXd>& R,
                           const Eigen::Ref<const Eigen::MatrixXd>& S,
                           const RiccatiOptions& options) {
  const std::string who = "solve_care";
  const RiccatiData d = validate(A, B, Q, R, S, who);
  const Index n = d.n;
  RiccatiSolution sol;
  sol.P = MatrixXd::Zero(n, n);
  sol.K = MatrixXd::Zero(d.m, n);
  sol.closed_loop_eigenvalues.resize(0);
  if (n == 0) return sol;

  // Remove the cross term: with u = v - R^-1 S^T x the CARE becomes
  // Ah^T P + P Ah - P G P + Qh = 0, Ah = A - B R^-1 S^T, G = B R^-1 B^T, Qh = Q - S R^-1 S^T.
  // Quadratic terms are formed as V^T V with V = L^-1 (.)^T, R = L L^T: symmetric by
  // construction, with errors growing like sqrt(cond R) instead of cond R.
  const auto L = d.R_llt.matrixL();
  const Eigen::LLT<MatrixXl> R_ld(0.5L *
                                  (R.cast<long double>() + R.cast<long double>().transpose()));
  const MatrixXd RinvSt = d.R_llt.solve(d.S.transpose());
  const MatrixXd Ah = A - B * RinvSt;
  const MatrixXd VB = L.solve(B.transpose());
  const MatrixXd G = VB.transpose() * VB;
  const MatrixXd VS = L.solve(d.S.transpose());
  const MatrixXd Qh = Q - VS.transpose() * VS;

  // Scaling: P = alpha Pt, where Pt solves the CARE with G -> alpha G, Qh -> Qh / alpha.
  // alpha = sqrt(||Qh|| / ||G||) balances the off-diagonal blocks of the Hamiltonian, which
  // keeps ||Pt|| near 1 and the basis [U11; U21] well conditioned.
  double alpha = 1.0;
  const double nq = Qh.norm(), ng = G.norm();
  if (nq > 0.0 && ng > 0.0) alpha = std::sqrt(nq / ng);

  // Ordered Schur of the (optionally dgebal-balanced) Hamiltonian; returns P.
  auto schur_solution = [&](bool balance, double& cond) {
    MatrixXd H(2 * n, 2 * n);
    H << Ah, -alpha * G, -Qh / alpha, -Ah.transpose();
    // Diagonal balancing H <- D^-1 H D (LAPACK dgebal, scaling only): the stable invariant
    // subspace of H is D times that of the balanced matrix. Helps badly scaled coordinates.
    Eigen::VectorXd D = Eigen::VectorXd::Ones(2 * n);
    if (balance) {
      const lapack_int n2 = static_cast<lapack_int>(2 * n);
      lapack_int ilo = 0, ihi = 0;
      if (LAPACKE_dgebal(LAPACK_COL_MAJOR, 'S', n2, H.data(), n2, &ilo, &ihi, D.data()) != 0) {
        throw NumericalError(who + ": LAPACK dgebal failed");
      }
    }
    const double boundary = options.boundary_tolerance * H.norm();
    const RealSchur schur = real_schur(H, [](std::complex<double> z) { return z.real() < 0.0; });
    for (Index k = 0; k < 2 * n; ++k) {
      if (std::abs(schur.eigenvalues(k).real()) <= boundary) {
        throw NumericalError(who +
                             ": no stabilizing solution: Hamiltonian has eigenvalues on the "
                             "imaginary axis");
      }
    }
    if (schur.selected != n) {
      throw NumericalError(who + ": no stabilizing solution: the Hamiltonian has " +
                           std::to_string(schur.selected) + " stable eigenvalues, expected " +
                           std::to_string(n));
    }
    const MatrixXd U11 = schur.Z.topLeftCorner(n, n);
    const MatrixXd U21 = schur.Z.bottomLeftCorner(n, n);
    // P = D2 U21 U11^-1 D1^-1 (undo the balancing), times alpha (undo the scaling).
    MatrixXd P = alpha * (D.tail(n).asDiagonal() * solve_basis(U11, U21, cond, who) *
                          D.head(n).cwiseInverse().asDiagonal());
    return MatrixXd(0.5 * (P + P.transpose()));
  };

  // K = R^-1 (B^T P + S^T) and the relative residual, with the original data.
  auto evaluate = [&](const MatrixXd& P, MatrixXd& K, MatrixXd& res) {
    const MatrixXd PBS = P * B + d.S;
    K = L.transpose().solve(L.solve(PBS.transpose()));
    // The residual is evaluated in extended precision (long double): in double, cancellation
    // in the quadratic term hides residuals of ill-conditioned problems (CAREX 2.2 reports
    // 7e-13 in double while its true residual is 6e-10). Mixed-precision residuals are what
    // make the refinement below effective.
    const MatrixXl Pl = P.cast<long double>(), Al = A.cast<long double>();
    const MatrixXl PBSl = Pl * B.cast<long double>() + d.S.cast<long double>();
    const MatrixXl Wl = R_ld.matrixL().solve(PBSl.transpose());
    const MatrixXl AtP = Al.transpose() * Pl;
    const MatrixXl quad = Wl.transpose() * Wl;
    MatrixXl r = AtP + AtP.transpose() - quad + Q.cast<long double>();
    r = (0.5L * (r + r.transpose())).eval();
    res = r.cast<double>();
    const long double terms = 2.0L * AtP.norm() + quad.norm() + Q.cast<long double>().norm();
    return terms > 0.0L ? static_cast<double>(r.norm() / terms) : 0.0;
  };

  // Newton correction: (A - B K)^T dP + dP (A - B K) + Res(P) = 0, one Lyapunov solve.
  const Candidate c = solve_and_refine(n, options, schur_solution, evaluate,
                                       [&](const MatrixXd& K, const MatrixXd& res) {
                                         const MatrixXd Acl = A - B * K;
                                         return solve_lyapunov(Acl.transpose(), res);
                                       });
  sol.P = c.P, sol.K = c.K, sol.relative_residual = c.rel, sol.condition_u11 = c.cond;
  sol.refinement_steps_taken = c.steps;
  check_closed_loop(sol, A, B, false, who);
  check_residual(sol, options, who);
  return sol;
}

RiccatiSolution solve_dare(const Eigen::Ref<const Eigen::MatrixXd>& A,
                           const Eigen::Ref<const Eigen::MatrixXd>& B,
                           const Eigen::Ref<const Eigen::MatrixXd>& Q,
                           const Eigen::Ref<const Eigen::MatrixXd>& R,
                           const Eigen::Ref<const Eigen::MatrixXd>& S,
                           const RiccatiOptions& options) {
  const std::string who = "solve_dare";
  const RiccatiData d = validate(A, B, Q, R, S, who);
  const Index n = d.n, m = d.m;
  RiccatiSolution sol;
  sol.P = MatrixXd::Zero(n, n);
  sol.K = MatrixXd::Zero(m, n);
  sol.closed_loop_eigenvalues.resize(0);
  if (n == 0) return sol;

  // Scaling: P = alpha Pt, where Pt solves the DARE with (Q, R, S) / alpha (the cost scaled);
  // alpha normalizes the weights to the size of A so the pencil blocks are balanced.
  const double nw = Q.norm() + R.norm() + d.S.norm();
  const double alpha = nw > 0.0 ? nw : 1.0;
  const MatrixXd Qs = Q / alpha, Rs = R / alpha, Ss = d.S / alpha;

  // Extended symplectic pencil L - z M acting on (x_k, lambda_k, u_k), lambda_k = P x_k:
  //   x_{k+1}          = A x_k + B u_k
  //   A^T lambda_{k+1} = -Q x_k + lambda_k - S u_k
  //  -B^T lambda_{k+1} = S^T x_k + R u_k
  // (the stationarity conditions of the LQ problem), so
  //   L = [A 0 B; -Q I -S; S^T 0 R],  M = [I 0 0; 0 A^T 0; 0 -B^T 0].
  const Index N = 2 * n + m;
  MatrixXd L = MatrixXd::Zero(N, N), M = MatrixXd::Zero(N, N);
  L.block(0, 0, n, n) = A;
  L.block(0, 2 * n, n, m) = B;
  L.block(n, 0, n, n) = -Qs;
  L.block(n, n, n, n).setIdentity();
  L.block(n, 2 * n, n, m) = -Ss;
  L.block(2 * n, 0, m, n) = Ss.transpose();
  L.block(2 * n, 2 * n, m, m) = Rs;
  M.block(0, 0, n, n).setIdentity();
  M.block(n, n, n, n) = A.transpose();
  M.block(2 * n, n, m, n) = -B.transpose();
  // Compress the u columns: Q2 (N x 2n) spans the orthogonal complement of range([B; -S; R])
  // (full column rank since R > 0). The first 2n columns of Q2^T (L, M) form a 2n x 2n pencil
  // in (x, lambda) with the same finite eigenvalues; no inverse of R or A is needed.
  const Eigen::HouseholderQR<MatrixXd> qr(L.rightCols(m));
  const MatrixXd Qfull = qr.householderQ() * MatrixXd::Identity(N, N);
  const MatrixXd Q2 = Qfull.rightCols(2 * n);
  MatrixXd Lc = Q2.transpose() * L.leftCols(2 * n);
  MatrixXd Mc = Q2.transpose() * M.leftCols(2 * n);
  // Ordered QZ of the (optionally dggbal-balanced) compressed pencil; returns P.
  auto qz_solution = [&](bool balance, double& cond) {
    MatrixXd Lb = Lc, Mb = Mc;
    // Diagonal balancing (LAPACK dggbal, scaling only): (Dl Lc Dr, Dl Mc Dr); the right
    // deflating subspace of the original pencil is Dr times that of the balanced one.
    Eigen::VectorXd Dl = Eigen::VectorXd::Ones(2 * n), Dr = Eigen::VectorXd::Ones(2 * n);
    if (balance) {
      const lapack_int n2 = static_cast<lapack_int>(2 * n);
      lapack_int ilo = 0, ihi = 0;
      if (LAPACKE_dggbal(LAPACK_COL_MAJOR, 'S', n2, Lb.data(), n2, Mb.data(), n2, &ilo, &ihi,
                         Dl.data(), Dr.data()) != 0) {
        throw NumericalError(who + ": LAPACK dggbal failed");
      }
    }
    const GeneralizedSchur qz = generalized_schur(
        Lb, Mb, [](std::complex<double> a, double b) { return std::abs(a) < std::abs(b); });
    // On the unit circle when | |alpha| - |beta| | <= tol * max(|alpha|, |beta|), i.e.
    // ||lambda| - 1| <~ tol: a per-eigenvalue test, independent of the balancing.
    for (Index k = 0; k < 2 * n; ++k) {
      const double aa = std::abs(qz.alpha(k)), bb = std::abs(qz.beta(k));
      if (std::abs(aa - bb) <= options.boundary_tolerance * std::max(aa, bb)) {
        throw NumericalError(who +
                             ": no stabilizing solution: the symplectic pencil has eigenvalues "
                             "on the unit circle");
      }
    }
    if (qz.selected != n) {
      throw NumericalError(who + ": no stabilizing solution: the symplectic pencil has " +
                           std::to_string(qz.selected) + " stable eigenvalues, expected " +
                           std::to_string(n));
    }
    const MatrixXd X1 = qz.Z.topLeftCorner(n, n);
    const MatrixXd X2 = qz.Z.block(n, 0, n, n);
    MatrixXd P = alpha * (Dr.tail(n).asDiagonal() * solve_basis(X1, X2, cond, who) *
                          Dr.head(n).cwiseInverse().asDiagonal());
    return MatrixXd(0.5 * (P + P.transpose()));
  };

  // K = (R + B^T P B)^-1 (B^T P A + S^T) and the relative residual, with the original data.
  auto evaluate = [&](const MatrixXd& P, MatrixXd& K, MatrixXd& res) {
    const MatrixXd PB = P * B;
    MatrixXd Rbar = R + B.transpose() * PB;
    Rbar = (0.5 * (Rbar + Rbar.transpose())).eval();
    const MatrixXd N1 = A.transpose() * PB + d.S;  // A^T P B + S
    K = Rbar.partialPivLu().solve(N1.transpose());
    // Residual in extended precision (long double), as in solve_care.
    const MatrixXl Pl = P.cast<long double>(), Al = A.cast<long double>(),
                   Bl = B.cast<long double>();
    const MatrixXl PBl = Pl * Bl;
    MatrixXl Rbl = R.cast<long double>() + Bl.transpose() * PBl;
    Rbl = (0.5L * (Rbl + Rbl.transpose())).eval();
    const MatrixXl N1l = Al.transpose() * PBl + d.S.cast<long double>();
    const MatrixXl AtPA = Al.transpose() * Pl * Al;
    const MatrixXl quad = N1l * Rbl.ldlt().solve(N1l.transpose());
    MatrixXl r = AtPA - Pl - quad + Q.cast<long double>();
    r = (0.5L * (r + r.transpose())).eval();
    res = r.cast<double>();
    const long double terms = AtPA.norm() + Pl.norm() + quad.norm() + Q.cast<long double>().norm();
    return terms > 0.0L ? static_cast<double>(r.norm() / terms) : 0.0;
  };

  // Newton correction: (A - B K)^T dP (A - B K) - dP + Res(P) = 0, one Stein solve.
  const Candidate c = solve_and_refine(n, options, qz_solution, evaluate,
                                       [&](const MatrixXd& K, const MatrixXd& res) {
                                         const MatrixXd Acl = A - B * K;
                                         return solve_discrete_lyapunov(Acl.transpose(), res);
                                       });
  sol.P = c.P, sol.K = c.K, sol.relative_residual = c.rel, sol.condition_u11 = c.cond;
  sol.refinement_steps_taken = c.steps;
  check_closed_loop(sol, A, B, true, who);
  check_residual(sol, options, who);
  return sol;
}

RiccatiSolution lqr(const StateSpace& sys, const Eigen::Ref<const Eigen::MatrixXd>& Q,
                    const Eigen::Ref<const Eigen::MatrixXd>& R,
                    const Eigen::Ref<const Eigen::MatrixXd>& S, const RiccatiOptions& options) {
  if (sys.is_discrete()) {
    throw InvalidArgument("lqr: sys is discrete (sample_time = " + num(sys.sample_time()) +
                          " s), expected a continuous model; use dlqr");
  }
  return solve_care(sys.A(), sys.B(), Q, R, S, options);
}

RiccatiSolution dlqr(const StateSpace& sys, const Eigen::Ref<const Eigen::MatrixXd>& Q,
                     const Eigen::Ref<const Eigen::MatrixXd>& R,
                     const Eigen::Ref<const Eigen::MatrixXd>& S, const RiccatiOptions& options) {
  if (!sys.is_discrete()) {
    throw InvalidArgument(
        "dlqr: sys is continuous (sample_time = 0), expected a discrete model; use lqr");
  }
  return solve_dare(sys.A(), sys.B(), Q, R, S, options);
}

}  // namespace keel
