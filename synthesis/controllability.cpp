#include "synthesis/controllability.hpp"

#include <algorithm>
#include <limits>
#include <string>

#include "base/error.hpp"
#include "synthesis/lyapunov.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;

// Controllability staircase of (A, B) with orthogonal Q: Q^T A Q, Q^T B.
struct PairStaircase {
  MatrixXd A, B, Q;
  Index order = 0;
  std::vector<Index> blocks;
};

PairStaircase staircase_pair(const MatrixXd& A0, const MatrixXd& B0, double tol) {
  const Index n = A0.rows();
  PairStaircase s{A0, B0, MatrixXd::Identity(n, n), 0, {}};
  if (tol <= 0.0) {
    const double nn = static_cast<double>(std::max<Index>(n, 1));
    tol = 10.0 * nn * nn * std::numeric_limits<double>::epsilon() *
          std::max({A0.norm(), B0.norm(), 1e-300});
  }
  Index k = 0;
  MatrixXd Z = B0;  // the block to compress, rows k..n-1
  while (k < n && Z.cols() > 0) {
    const Index rest = n - k;
    Eigen::JacobiSVD<MatrixXd> svd(Z, Eigen::ComputeFullU);
    const Eigen::VectorXd sv = svd.singularValues();
    Index r = 0;
    while (r < sv.size() && sv[r] > tol) ++r;
    if (r == 0) break;
    const MatrixXd U = svd.matrixU();  // rest x rest
    s.A.bottomRows(rest) = U.transpose() * s.A.bottomRows(rest);
    s.A.rightCols(rest) = s.A.rightCols(rest) * U;
    s.B.bottomRows(rest) = U.transpose() * s.B.bottomRows(rest);
    s.Q.rightCols(rest) = s.Q.rightCols(rest) * U;
    // Exact zeros below the rank-r compression.
    if (k == 0) {
      s.B.bottomRows(rest - r).setZero();
    } else {
      s.A.block(k + r, k - s.blocks.back(), rest - r, s.blocks.back()).setZero();
    }
    s.blocks.push_back(r);
    k += r;
    if (k == n) break;
    Z = s.A.block(k, k - r, n - k, r);
  }
  s.order = k;
  if (k < n && k > 0) s.A.block(k, 0, n - k, k).setZero();
  return s;
}

void require_asymptotically_stable(const StateSpace& sys, const char* who) {
  if (!sys.is_stable()) {
    throw InvalidArgument(std::string(who) + ": system is not asymptotically stable");
  }
}

}  // namespace

Staircase controllability_staircase(const StateSpace& sys, double tol) {
  const PairStaircase p = staircase_pair(sys.A(), sys.B(), tol);
  return {StateSpace(p.A, p.B, sys.C() * p.Q, sys.D(), sys.sample_time()), p.Q, p.order, p.blocks};
}

Staircase observability_staircase(const StateSpace& sys, double tol) {
  const PairStaircase p = staircase_pair(sys.A().transpose(), sys.C().transpose(), tol);
  return {StateSpace(p.A.transpose(), p.Q.transpose() * sys.B(), p.B.transpose(), sys.D(),
                     sys.sample_time()),
          p.Q, p.order, p.blocks};
}

StateSpace minimal_realization(const StateSpace& sys, double tol) {
  const Staircase c = controllability_staircase(sys, tol);
  const Index nc = c.order;
  const StateSpace ctrb(c.system.A().topLeftCorner(nc, nc), c.system.B().topRows(nc),
                        c.system.C().leftCols(nc), sys.D(), sys.sample_time());
  const Staircase o = observability_staircase(ctrb, tol);
  const Index no = o.order;
  return StateSpace(o.system.A().topLeftCorner(no, no), o.system.B().topRows(no),
                    o.system.C().leftCols(no), sys.D(), sys.sample_time());
}

MatrixXd controllability_gramian(const StateSpace& sys) {
  require_asymptotically_stable(sys, "controllability_gramian");
  const MatrixXd Q = sys.B() * sys.B().transpose();
  return sys.is_discrete() ? solve_discrete_lyapunov(sys.A(), Q) : solve_lyapunov(sys.A(), Q);
}

MatrixXd observability_gramian(const StateSpace& sys) {
  require_asymptotically_stable(sys, "observability_gramian");
  const MatrixXd Q = sys.C().transpose() * sys.C();
  const MatrixXd At = sys.A().transpose();
  return sys.is_discrete() ? solve_discrete_lyapunov(At, Q) : solve_lyapunov(At, Q);
}

}  // namespace keel
