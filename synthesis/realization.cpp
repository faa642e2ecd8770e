#include "synthesis/realization.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "synthesis/controllability.hpp"
#include "synthesis/lyapunov.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using cd = std::complex<double>;

constexpr double kEps = std::numeric_limits<double>::epsilon();

// An eigenvalue cluster (closed under conjugation): its members, and whether it is a group of
// complex pairs (true) or of (numerically) real eigenvalues.
struct Cluster {
  std::vector<cd> members;
  cd center;  // representative (upper half plane for complex clusters)
  bool complex_pair = false;
};

// Groups eigenvalues by single linkage, then merges each cluster with its conjugate image.
std::vector<Cluster> cluster_eigenvalues(const Eigen::VectorXcd& ev, double tol) {
  const Index n = ev.size();
  std::vector<Index> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](Index i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  auto near = [&](cd a, cd b) {
    return std::abs(a - b) <= tol * std::max({1.0, std::abs(a), std::abs(b)});
  };
  for (Index i = 0; i < n; ++i) {
    for (Index j = i + 1; j < n; ++j) {
      if (near(ev[i], ev[j])) parent[find(i)] = find(j);
    }
  }
  // Merge eigenvalue with the cluster of its conjugate partner (closest conjugate).
  for (Index i = 0; i < n; ++i) {
    if (ev[i].imag() == 0.0) continue;
    Index best = -1;
    double bd = std::numeric_limits<double>::infinity();
    for (Index j = 0; j < n; ++j) {
      if (j == i) continue;
      const double d = std::abs(ev[j] - std::conj(ev[i]));
      if (d < bd) bd = d, best = j;
    }
    if (best >= 0) parent[find(i)] = find(best);
  }
  std::vector<Cluster> out;
  std::vector<Index> root_to_cluster(n, -1);
  for (Index i = 0; i < n; ++i) {
    const Index r = find(i);
    if (root_to_cluster[r] < 0) {
      root_to_cluster[r] = static_cast<Index>(out.size());
      out.emplace_back();
    }
    out[root_to_cluster[r]].members.push_back(ev[i]);
  }
  for (Cluster& c : out) {
    cd sum = 0.0;
    double max_imag = 0.0;
    for (cd z : c.members) {
      sum += z;
      max_imag = std::max(max_imag, z.imag());
    }
    const double re = sum.real() / static_cast<double>(c.members.size());
    // A cluster is "real" when its members are within the clustering tolerance of the real axis
    // (e.g. the split of a defective real eigenvalue into a tiny complex pair).
    const double scale = tol * std::max(1.0, std::abs(re));
    c.complex_pair = max_imag > scale;
    c.center = c.complex_pair ? cd(re, max_imag) : cd(re, 0.0);
  }
  std::sort(out.begin(), out.end(), [](const Cluster& a, const Cluster& b) {
    if (a.center.real() != b.center.real()) return a.center.real() > b.center.real();
    return a.center.imag() < b.center.imag();
  });
  return out;
}

// Index of the cluster holding an eigenvalue (nearest member, conjugates included).
Index cluster_of(const std::vector<Cluster>& clusters, cd z) {
  Index best = 0;
  double bd = std::numeric_limits<double>::infinity();
  for (Index c = 0; c < static_cast<Index>(clusters.size()); ++c) {
    for (cd m : clusters[c].members) {
      const double d = std::min(std::abs(z - m), std::abs(z - std::conj(m)));
      if (d < bd) bd = d, best = c;
    }
  }
  return best;
}

// Block-diagonalizes A: returns V (A_bd = V^-1 A V block diagonal up to rounding) and the block
// sizes, one block per cluster, in cluster order.
struct BlockDiagonal {
  MatrixXd V, Vinv, Abd;
  std::vector<Index> sizes;
};

BlockDiagonal block_diagonalize(const MatrixXd& A, const std::vector<Cluster>& clusters) {
  const Index n = A.rows();
  BlockDiagonal out;
  MatrixXd Tm = A;
  MatrixXd Z = MatrixXd::Identity(n, n);
  Index offset = 0;
  // Bring each cluster in turn to the leading position of the trailing block.
  for (Index c = 0; c < static_cast<Index>(clusters.size()); ++c) {
    const Index rest = n - offset;
    const RealSchur s = real_schur(Tm.bottomRightCorner(rest, rest),
                                   [&](cd z) { return cluster_of(clusters, z) == c; });
    // Apply the orthogonal transform diag(I, s.Z) to Tm and Z.
    Tm.topRightCorner(offset, rest) = Tm.topRightCorner(offset, rest) * s.Z;
    Tm.bottomRightCorner(rest, rest) = s.T;
    Z.rightCols(rest) = Z.rightCols(rest) * s.Z;
    out.sizes.push_back(s.selected);
    offset += s.selected;
  }
  if (offset != n) {
    throw NumericalError("modal_form: eigenvalue clusters account for " + std::to_string(offset) +
                         " of " + std::to_string(n) + " eigenvalues");
  }
  // Decouple the block upper-triangular form with Sylvester equations, block row by block row:
  // [I -Y; 0 I] [T11 T12; 0 T22] [I Y; 0 I] with T11 Y - Y T22 = -T12.
  MatrixXd S = MatrixXd::Identity(n, n), Sinv = MatrixXd::Identity(n, n);
  offset = 0;
  for (std::size_t c = 0; c + 1 < out.sizes.size(); ++c) {
    const Index k = out.sizes[c], rest = n - offset - k;
    const MatrixXd T11 = Tm.block(offset, offset, k, k);
    const MatrixXd T22 = Tm.block(offset + k, offset + k, rest, rest);
    const MatrixXd T12 = Tm.block(offset, offset + k, k, rest);
    const MatrixXd Y = solve_sylvester(T11, -T22, -T12);
    // Tm <- [I -Y; 0 I] Tm [I Y; 0 I] on the trailing part.
    Tm.block(offset, offset + k, k, rest).setZero();
    // Columns: S <- S [I Y; 0 I]; rows: Sinv <- [I -Y; 0 I] Sinv.
    S.block(0, offset + k, n, rest) += S.block(0, offset, n, k) * Y;
    Sinv.block(offset, 0, k, n) -= Y * Sinv.block(offset + k, 0, rest, n);
    offset += k;
  }
  out.V = Z * S;
  out.Vinv = Sinv * Z.transpose();
  out.Abd = out.Vinv * A * out.V;
  return out;
}

// Transform inside one diagonal block to its canonical shape; returns P (block-local) and the
// exact canonical block J.
struct CanonicalBlock {
  MatrixXd P, J;
};

CanonicalBlock canonicalize_block(const MatrixXd& M, const Cluster& cl) {
  const Index k = M.rows();
  CanonicalBlock out{MatrixXd::Identity(k, k), M};
  if (k == 1) return out;
  if (cl.complex_pair && k == 2) {
    Eigen::EigenSolver<MatrixXd> es(M);
    Index idx = es.eigenvalues()[0].imag() > 0 ? 0 : 1;
    const cd lambda = es.eigenvalues()[idx];
    const Eigen::VectorXcd v = es.eigenvectors().col(idx);
    out.P.col(0) = v.real();
    out.P.col(1) = v.imag();
    out.J << lambda.real(), lambda.imag(), -lambda.imag(), lambda.real();
    return out;
  }
  if (cl.complex_pair) return out;  // repeated complex pair: left as a Schur block
  const double lambda = M.trace() / static_cast<double>(k);
  MatrixXd N = M;
  N.diagonal().array() -= lambda;
  const double scale = std::max(1.0, std::abs(lambda));
  if (N.norm() <= 1e-6 * scale) {  // semisimple repeated eigenvalue
    out.J = lambda * MatrixXd::Identity(k, k);
    return out;
  }
  MatrixXd Nk1 = MatrixXd::Identity(k, k);
  for (Index i = 0; i + 1 < k; ++i) Nk1 = N * Nk1;
  Eigen::JacobiSVD<MatrixXd> svd(N);
  const Eigen::VectorXd sv = svd.singularValues();
  const bool single_chain = sv[k - 2] > 1e-6 * scale * std::max(1.0, sv[0] / scale);
  if (!single_chain) return out;  // several chains: leave the Schur block
  Eigen::JacobiSVD<MatrixXd> svdk(Nk1, Eigen::ComputeFullV);
  Eigen::VectorXd v = svdk.matrixV().col(0);
  // Chain basis [N^(k-1) v, ..., N v, v]: M P = P J with J the Jordan block.
  for (Index j = k - 1; j >= 0; --j) {
    out.P.col(j) = v;
    v = N * v;
  }
  out.J = lambda * MatrixXd::Identity(k, k);
  for (Index i = 0; i + 1 < k; ++i) out.J(i, i + 1) = 1.0;
  return out;
}

StateSpace with_matrices(const StateSpace& like, MatrixXd A, MatrixXd B, MatrixXd C) {
  return StateSpace(std::move(A), std::move(B), std::move(C), like.D(), like.sample_time());
}

}  // namespace

MatrixXd similarity_inverse(const Eigen::Ref<const MatrixXd>& T, Index n, const char* who) {
  if (T.rows() != n || T.cols() != n) {
    throw InvalidArgument(std::string(who) + ": T is " + std::to_string(T.rows()) + "x" +
                          std::to_string(T.cols()) + ", expected " + std::to_string(n) + "x" +
                          std::to_string(n) + " (controller order)");
  }
  if (n == 0) return MatrixXd(0, 0);
  const Eigen::PartialPivLU<MatrixXd> lu(T);
  const auto piv = lu.matrixLU().diagonal().cwiseAbs();
  const double ratio = piv.minCoeff() / piv.maxCoeff();
  if (!(ratio >= 1e-14)) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3e", ratio);
    throw NumericalError(std::string(who) +
                         ": T is singular to working precision (LU pivot ratio " + buf +
                         " < 1e-14)");
  }
  return lu.inverse();
}

StateSpace similarity_transform(const StateSpace& sys, const Eigen::Ref<const MatrixXd>& T) {
  const Index n = sys.order();
  if (T.rows() != n || T.cols() != n) {
    throw InvalidArgument("similarity_transform: T is " + std::to_string(T.rows()) + "x" +
                          std::to_string(T.cols()) + ", expected " + std::to_string(n) + "x" +
                          std::to_string(n) + " (the order of the system)");
  }
  if (!T.allFinite()) throw InvalidArgument("similarity_transform: T has a non-finite entry");
  if (n == 0) return sys;
  Eigen::PartialPivLU<MatrixXd> lu(T);
  const double rc = lu.rcond();
  if (!(rc >= 1e-14)) {
    throw NumericalError("similarity_transform: T is singular to working precision (rcond " +
                         std::to_string(rc) + ")");
  }
  if (lu.matrixLU().diagonal().cwiseAbs().minCoeff() == 0.0) {
    throw NumericalError("similarity_transform: T is exactly singular");
  }
  return with_matrices(sys, lu.solve(sys.A() * T), lu.solve(sys.B()), sys.C() * T);
}

TransformedRealization modal_form(const StateSpace& sys, const ModalOptions& options) {
  const Index n = sys.order();
  if (n == 0) return {sys, MatrixXd(0, 0), 0.0};
  if (!(options.cluster_tolerance > 0.0)) {
    throw InvalidArgument("modal_form: cluster_tolerance must be positive");
  }
  const Eigen::VectorXcd ev = real_schur(sys.A()).eigenvalues;
  const std::vector<Cluster> clusters = cluster_eigenvalues(ev, options.cluster_tolerance);
  const BlockDiagonal bd = block_diagonalize(sys.A(), clusters);

  MatrixXd P = MatrixXd::Zero(n, n);
  MatrixXd J = MatrixXd::Zero(n, n);
  Index off = 0;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    const Index k = bd.sizes[c];
    const CanonicalBlock cb = canonicalize_block(bd.Abd.block(off, off, k, k), clusters[c]);
    P.block(off, off, k, k) = cb.P;
    J.block(off, off, k, k) = cb.J;
    off += k;
  }
  MatrixXd T = bd.V * P;
  Eigen::PartialPivLU<MatrixXd> lu(T);
  MatrixXd Bm = lu.solve(sys.B());
  MatrixXd Cm = sys.C() * T;

  // Scaling per block.
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(n);
  MatrixXd R = MatrixXd::Identity(n, n);  // rotations inside complex-pair blocks
  off = 0;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    const Index k = bd.sizes[c];
    const double nb = Bm.middleRows(off, k).norm(), nc = Cm.middleCols(off, k).norm();
    if (options.scaling == ModalScaling::EqualInputOutputNorm) {
      if (nb > 0.0 && nc > 0.0) scale.segment(off, k).setConstant(std::sqrt(nb / nc));
    } else if (options.scaling == ModalScaling::UnitOutputGain) {
      if (clusters[c].complex_pair && k == 2) {
        // A rotation commutes with [s w; -w s]: rotate the first output row onto the first
        // state, then one scalar makes the block's output gain unit.
        const double c0 = Cm(0, off), c1 = Cm(0, off + 1), r = std::hypot(c0, c1);
        if (r > 0.0) {
          MatrixXd G(2, 2);
          G << c0 / r, -c1 / r, c1 / r, c0 / r;
          R.block(off, off, 2, 2) = G;
        }
        if (nc > 0.0) scale.segment(off, 2).setConstant(1.0 / nc);
      } else {
        for (Index j = off; j < off + k; ++j) {
          const double cj = Cm.col(j).norm();
          if (cj > 0.0) scale[j] = 1.0 / cj;
        }
      }
    }
    off += k;
  }
  const MatrixXd Sd = R * scale.asDiagonal();
  T = T * Sd;
  const MatrixXd Sdinv = scale.cwiseInverse().asDiagonal() * R.transpose();
  MatrixXd Af = Sdinv * J * Sd;
  // Clean the structure: entries that are exactly zero in J stay zero; unit-scaled ones stay 1.
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i)
      if (J(i, j) == 0.0 && std::abs(Af(i, j)) < 1e3 * kEps * (J.norm() + 1.0)) Af(i, j) = 0.0;
  MatrixXd Bf = Sdinv * Bm;
  MatrixXd Cf = Cm * Sd;
  const MatrixXd A_exact = Eigen::PartialPivLU<MatrixXd>(T).solve(sys.A() * T);
  const double resid = (Af - A_exact).norm() / std::max(sys.A().norm(), kEps);
  return {with_matrices(sys, std::move(Af), std::move(Bf), std::move(Cf)), std::move(T), resid};
}

TransformedRealization normalized_modal_form(const StateSpace& sys) {
  ModalOptions o;
  o.scaling = ModalScaling::EqualInputOutputNorm;
  return modal_form(sys, o);
}

namespace {

// Square-root factor L with W = L L^T for a symmetric positive semidefinite W.
MatrixXd psd_factor(const MatrixXd& W) {
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(W);
  Eigen::VectorXd d = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return es.eigenvectors() * d.asDiagonal();
}

// Stable with a margin: eigenvalues within 1e-10 max(1, ||A||) of the stability boundary
// (e.g. an integrator computed as -1e-16) count as on it.
bool clearly_stable(cd z, double h, double scale) {
  const double margin = 1e-10 * std::max(1.0, scale);
  return h > 0.0 ? std::abs(z) < 1.0 - margin : z.real() < -margin;
}

void require_stable(const StateSpace& sys, const char* who) {
  const Eigen::VectorXcd p = sys.poles();
  const double scale = sys.A().norm();
  for (Index k = 0; k < p.size(); ++k) {
    if (!clearly_stable(p[k], sys.sample_time(), scale)) {
      throw InvalidArgument(std::string(who) + ": system is not asymptotically stable (pole " +
                            std::to_string(p[k].real()) + (p[k].imag() < 0 ? "" : "+") +
                            std::to_string(p[k].imag()) + "j)");
    }
  }
}

// Balanced transform of a stable system: returns T with T^-1 and the Hankel singular values.
struct Balancing {
  MatrixXd T, Tinv;
  Eigen::VectorXd hsv;
};

Balancing square_root_balancing(const StateSpace& sys) {
  const MatrixXd Lc = psd_factor(controllability_gramian(sys));
  const MatrixXd Lo = psd_factor(observability_gramian(sys));
  Eigen::JacobiSVD<MatrixXd> svd(Lo.transpose() * Lc, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Balancing b;
  b.hsv = svd.singularValues();
  const Index n = sys.order();
  if (n > 0 && !(b.hsv[n - 1] > 1e-12 * b.hsv[0])) {
    throw NumericalError(
        "balanced_realization: the stable part is not minimal (smallest Hankel singular value " +
        std::to_string(n > 0 ? b.hsv[n - 1] : 0.0) + " vs largest " +
        std::to_string(n > 0 ? b.hsv[0] : 0.0) + "); reduce it with minimal_realization first");
  }
  const Eigen::VectorXd is = b.hsv.cwiseSqrt().cwiseInverse();
  b.T = Lc * svd.matrixV() * is.asDiagonal();
  b.Tinv = is.asDiagonal() * svd.matrixU().transpose() * Lo.transpose();
  return b;
}

}  // namespace

Eigen::VectorXd hankel_singular_values(const StateSpace& sys) {
  require_stable(sys, "hankel_singular_values");
  if (sys.order() == 0) return Eigen::VectorXd(0);
  const MatrixXd Lc = psd_factor(controllability_gramian(sys));
  const MatrixXd Lo = psd_factor(observability_gramian(sys));
  return Eigen::JacobiSVD<MatrixXd>(Lo.transpose() * Lc).singularValues();
}

TransformedRealization balanced_realization(const StateSpace& sys) {
  const Index n = sys.order();
  if (n == 0) return {sys, MatrixXd(0, 0), 0.0};
  const double h = sys.sample_time();
  // Decouple the stable part (first) from the rest.
  const double scale = sys.A().norm();
  const RealSchur s = real_schur(sys.A(), [h, scale](cd z) { return clearly_stable(z, h, scale); });
  const Index ns = s.selected, nu = n - ns;
  MatrixXd V = s.Z, Vinv = s.Z.transpose();
  if (ns > 0 && nu > 0) {
    const MatrixXd Y = solve_sylvester(s.T.topLeftCorner(ns, ns), -s.T.bottomRightCorner(nu, nu),
                                       -s.T.topRightCorner(ns, nu));
    MatrixXd S = MatrixXd::Identity(n, n), Sinv = MatrixXd::Identity(n, n);
    S.topRightCorner(ns, nu) = Y;
    Sinv.topRightCorner(ns, nu) = -Y;
    V = V * S;
    Vinv = Sinv * Vinv;
  }
  const MatrixXd A = Vinv * sys.A() * V, B = Vinv * sys.B(), C = sys.C() * V;
  MatrixXd T = MatrixXd::Identity(n, n), Tinv = MatrixXd::Identity(n, n);
  if (ns > 0) {
    const StateSpace stable(A.topLeftCorner(ns, ns), B.topRows(ns), C.leftCols(ns), sys.D(), h);
    const Balancing b = square_root_balancing(stable);
    T.topLeftCorner(ns, ns) = b.T;
    Tinv.topLeftCorner(ns, ns) = b.Tinv;
  }
  if (nu > 0) {
    const StateSpace rest(A.bottomRightCorner(nu, nu), B.bottomRows(nu), C.rightCols(nu), sys.D(),
                          h);
    const TransformedRealization m = normalized_modal_form(rest);
    T.bottomRightCorner(nu, nu) = m.T;
    Tinv.bottomRightCorner(nu, nu) = Eigen::PartialPivLU<MatrixXd>(m.T).inverse();
  }
  const MatrixXd Ttot = V * T, Tinv_tot = Tinv * Vinv;
  MatrixXd Ab = Tinv_tot * sys.A() * Ttot;
  // The coupling block between the stable and the other part is rounding residue: set it to 0.
  const double resid = ns > 0 && nu > 0 ? Ab.topRightCorner(ns, nu).norm() / sys.A().norm() : 0.0;
  if (ns > 0 && nu > 0) {
    Ab.topRightCorner(ns, nu).setZero();
    Ab.bottomLeftCorner(nu, ns).setZero();
  }
  return {with_matrices(sys, std::move(Ab), Tinv_tot * sys.B(), sys.C() * Ttot), Ttot, resid};
}

TransformedRealization schur_form(const StateSpace& sys, const EigenvalueSelector& select) {
  const Index n = sys.order();
  if (n == 0) return {sys, MatrixXd(0, 0), 0.0};
  const double h = sys.sample_time();
  const EigenvalueSelector sel =
      select ? select : EigenvalueSelector([h](cd z) { return is_stable_eigenvalue(z, h); });
  const RealSchur s = real_schur(sys.A(), sel);
  return {with_matrices(sys, s.T, s.Z.transpose() * sys.B(), sys.C() * s.Z), s.Z, 0.0};
}

}  // namespace keel
