#include "synthesis/stability_radius.hpp"
#include "synthesis/stability_verdict.hpp"
#include "synthesis/svd.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/roots.hpp>

#include "base/error.hpp"
#include "synthesis/schur.hpp"

namespace keel {

namespace {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;

MatrixXd gamma_matrix(const MatrixXd& R, const MatrixXd& I, double g) {
  MatrixXd M(2 * R.rows(), 2 * R.cols());
  M << R, -g * I, I / g, R;
  return M;
}

double sigma2(const MatrixXd& R, const MatrixXd& I, double g) {
  return Eigen::JacobiSVD<MatrixXd>(gamma_matrix(R, I, g)).singularValues()(1);
}

constexpr double kLogGammaMin = -18.420680743952367;  // log(1e-8)
// sigma_2 and sigma_3 of P(gamma*) closer than this (relative) are a crossing of two branches
// (real_mu_gradient); Brent and the TOMS 748 polish put gamma* on a crossing to ~1e-8 in log
// gamma, so the two values agree there to far better than this.
constexpr double kTieTolerance = 1e-6;

double sigma_max_small(const MatrixXcd& G) {
  return G.size() ? singular_values(G)(0) : 0.0;
}

}  // namespace

RealMu real_mu(const Eigen::Ref<const MatrixXcd>& M) {
  const MatrixXd R = M.real(), I = M.imag();
  RealMu out;
  if (M.size() == 0) return out;
  if (I.norm() <= 1e-14 * M.norm()) {
    out.mu = Eigen::JacobiSVD<MatrixXd>(R).singularValues()(0);
    return out;
  }
  auto f = [&](double t) { return sigma2(R, I, std::exp(t)); };
  auto [t, v] = boost::math::tools::brent_find_minima(f, kLogGammaMin, 0.0, 52);
  // Brent locates a smooth minimum only to ~sqrt(eps) in t; the destabilizing perturbation
  // needs the stationary point itself. d sigma_2 / dt = u^T (dM/dt) v with
  // dM/dt = [0, -gamma Im; -Im / gamma, 0]; polish its root by TOMS 748 on a small bracket.
  auto df = [&](double tt) {
    const double g = std::exp(tt);
    const Eigen::JacobiSVD<MatrixXd> svd(gamma_matrix(R, I, g),
                                         Eigen::ComputeThinU | Eigen::ComputeThinV);
    MatrixXd dM = MatrixXd::Zero(2 * R.rows(), 2 * R.cols());
    dM.topRightCorner(R.rows(), R.cols()) = -g * I;
    dM.bottomLeftCorner(R.rows(), R.cols()) = -I / g;
    return svd.matrixU().col(1).dot(dM * svd.matrixV().col(1));
  };
  const double lo = std::max(kLogGammaMin, t - 1e-4), hi = std::min(0.0, t + 1e-4);
  const double dlo = df(lo), dhi = df(hi);
  if (dlo < 0.0 && dhi > 0.0) {
    boost::uintmax_t iters = 60;
    const auto root = boost::math::tools::toms748_solve(
        df, lo, hi, dlo, dhi, boost::math::tools::eps_tolerance<double>(50), iters);
    const double tr = 0.5 * (root.first + root.second);
    const double vr = f(tr);
    if (vr <= v * (1.0 + 1e-12)) t = tr, v = vr;
  }
  out.mu = v;
  out.gamma = std::exp(t);
  for (double te : {0.0, kLogGammaMin}) {  // the endpoints, which Brent only approaches
    const double fe = f(te);
    if (fe < out.mu) out.mu = fe, out.gamma = std::exp(te);
  }
  return out;
}

RealMuGradient real_mu_gradient(const Eigen::Ref<const MatrixXcd>& M) {
  RealMuGradient out;
  const RealMu rm = real_mu(M);
  out.mu = rm.mu;
  out.gamma = rm.gamma;
  const Index p = M.rows(), m = M.cols();
  out.Z = MatrixXcd::Zero(p, m);
  if (M.size() == 0) return out;
  const MatrixXd R = M.real(), I = M.imag();
  if (I.norm() <= 1e-14 * M.norm()) {
    const Eigen::JacobiSVD<MatrixXd> svd(R, Eigen::ComputeThinU | Eigen::ComputeThinV);
    out.Z = (svd.matrixU().col(0) * svd.matrixV().col(0).transpose()).cast<cd>();
    return out;
  }
  const double g = rm.gamma;
  if (g == 1.0) {
    // P(1) is the real form of M: its singular values are those of M, each twice, so sigma_2 =
    // sigma_1(M) is double there; differentiate sigma_1(M) instead: d sigma_1 = Re(u^H dM v).
    const Eigen::JacobiSVD<MatrixXcd> csvd(M, Eigen::ComputeThinU | Eigen::ComputeThinV);
    out.Z = csvd.matrixU().col(0) * csvd.matrixV().col(0).adjoint();
    return out;
  }
  const Eigen::JacobiSVD<MatrixXd> svd(gamma_matrix(R, I, g),
                                       Eigen::ComputeThinU | Eigen::ComputeThinV);
  // d sigma = u^T dP v for a simple singular value with vectors (u, v), dP = [dR, -g dI;
  // dI / g, dR].
  auto z_of = [&](const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
    const Eigen::VectorXd ua = u.head(p), ub = u.tail(p), va = v.head(m), vb = v.tail(m);
    MatrixXcd Z(p, m);
    Z.real() = ua * va.transpose() + ub * vb.transpose();
    Z.imag() = -g * ua * vb.transpose() + ub * va.transpose() / g;
    return Z;
  };
  const Eigen::VectorXd s = svd.singularValues();
  out.Z = z_of(svd.matrixU().col(1), svd.matrixV().col(1));
  if (s.size() < 3 || s(1) - s(2) > kTieTolerance * s(1)) return out;
  // sigma_2 = sigma_3 at gamma*: the minimum over gamma sits where two branches of singular
  // values cross with slopes d_a > 0 > d_b in gamma (first order: sigma + eig of the symmetric
  // part of U2^T dP V2 on the two-dimensional singular subspaces). Holding the crossing as the
  // data move gives d mu = alpha d s_a + (1 - alpha) d s_b, alpha = -d_b / (d_a - d_b), the
  // derivative when the branches do not interact (e.g. block-diagonal G) and otherwise an
  // element of the generalized gradient.
  const MatrixXd U2 = svd.matrixU().middleCols(1, 2), V2 = svd.matrixV().middleCols(1, 2);
  MatrixXd dPg = MatrixXd::Zero(2 * p, 2 * m);
  dPg.topRightCorner(p, m) = -I;
  dPg.bottomLeftCorner(p, m) = -I / (g * g);
  const MatrixXd Mg = U2.transpose() * dPg * V2;
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(0.5 * (Mg + Mg.transpose()));
  const double db = es.eigenvalues()(0), da = es.eigenvalues()(1);
  if (!(db < 0.0 && da > 0.0)) return out;
  const double alpha = -db / (da - db);
  const Eigen::Vector2d qa = es.eigenvectors().col(1), qb = es.eigenvectors().col(0);
  out.Z = alpha * z_of(U2 * qa, V2 * qa) + (1.0 - alpha) * z_of(U2 * qb, V2 * qb);
  return out;
}

namespace {

cd boundary_point(double h, double w) {
  return h > 0.0 ? std::exp(cd(0.0, w * h)) : cd(0.0, w);
}

// mu_R for scanning the frequency grid: sigma_2(P(gamma)) from the eigenvalues of the Gram
// matrix P^T P, assembled from R^T R, I^T I and R^T I without forming P (G is transposed first
// when it is wide: mu_R(G^T) = mu_R(G)). The eigenvalues have absolute error ~ eps sigma_1^2, so
// when sigma_2^2 < 1e-8 sigma_1^2 the SVD of P is used instead; the relative error of the scan
// value is then below ~1e-7. The exact value at the critical frequency comes from real_mu.
class MuKernel {
 public:
  explicit MuKernel(const MatrixXcd& G) {
    if (G.cols() > G.rows()) {
      R_ = G.real().transpose();
      I_ = G.imag().transpose();
    } else {
      R_ = G.real();
      I_ = G.imag();
    }
    real_ = I_.norm() <= 1e-14 * std::sqrt(R_.squaredNorm() + I_.squaredNorm());
    if (real_) return;
    RR_ = R_.transpose() * R_;
    II_ = I_.transpose() * I_;
    RI_ = R_.transpose() * I_;
  }

  double sigma2(double g) const {
    const Index c = R_.cols();
    MatrixXd gram(2 * c, 2 * c);
    gram.topLeftCorner(c, c) = RR_ + II_ / (g * g);
    // SelfAdjointEigenSolver reads the lower triangle only.
    gram.bottomLeftCorner(c, c) = RI_ / g - g * RI_.transpose();
    gram.bottomRightCorner(c, c) = RR_ + (g * g) * II_;
    const Eigen::SelfAdjointEigenSolver<MatrixXd> es(gram, Eigen::EigenvaluesOnly);
    const Eigen::VectorXd& l = es.eigenvalues();  // ascending
    const double l1 = l(2 * c - 1), l2 = l(2 * c - 2);
    if (l2 >= 1e-8 * l1) return std::sqrt(l2);
    return keel::sigma2(R_, I_, g);
  }

  // min over gamma in [1e-8, 1] by Brent in log(gamma) to `bits`, endpoints included.
  RealMu minimize(int bits) const {
    RealMu out;
    if (R_.size() == 0) return out;
    if (real_) {
      out.mu = Eigen::JacobiSVD<MatrixXd>(R_).singularValues()(0);
      return out;
    }
    auto f = [&](double t) { return sigma2(std::exp(t)); };
    boost::uintmax_t iters = 100;
    const auto [t, v] = boost::math::tools::brent_find_minima(f, kLogGammaMin, 0.0, bits, iters);
    out.mu = v;
    out.gamma = std::exp(t);
    for (double te : {0.0, kLogGammaMin}) {
      const double fe = f(te);
      if (fe < out.mu) out.mu = fe, out.gamma = std::exp(te);
    }
    return out;
  }

  bool real() const { return real_; }

 private:
  MatrixXd R_, I_, RR_, II_, RI_;
  bool real_ = false;
};

constexpr int kScanBits = 20;  // log(gamma) and w located to ~2^-19 relative while scanning

// sigma_1(G) from the eigenvalues of the Gram matrix on the smaller side.
double sigma1_bound(const MatrixXcd& G) {
  if (G.size() == 0) return 0.0;
  const MatrixXcd gram =
      G.cols() <= G.rows() ? MatrixXcd(G.adjoint() * G) : MatrixXcd(G * G.adjoint());
  const Eigen::SelfAdjointEigenSolver<MatrixXcd> es(gram, Eigen::EigenvaluesOnly);
  // Pad by the eigenvalue error so that the bound stays an upper bound.
  const double l = es.eigenvalues()(es.eigenvalues().size() - 1);
  return std::sqrt(std::max(0.0, l) * (1.0 + 1e-12));
}

// (sum_i sigma_i^8)^(1/8) = ||(G^H G)^2||_F^(1/4) >= sigma_1(G) >= mu_R(G): a cheap bound within a
// factor rank^(1/8) of sigma_1 (1.19 for rank 4), padded against rounding.
double schatten8_bound(const MatrixXcd& G) {
  if (G.size() == 0) return 0.0;
  const MatrixXcd gram =
      G.cols() <= G.rows() ? MatrixXcd(G.adjoint() * G) : MatrixXcd(G * G.adjoint());
  return std::sqrt(std::sqrt((gram * gram).norm())) * (1.0 + 1e-12);
}

struct Peak {
  double mu = -1.0;
  double w = 0.0;
};

// sup over the grid of mu_R(G(w)), then Brent refinement of the interior local maxima.
// G[i] = G(grid[i]); at(w) evaluates G elsewhere.
template <class At>
Peak sup_real_mu(const std::vector<double>& grid, const std::vector<MatrixXcd>& G, const At& at,
                 const StabilityRadiusOptions& options) {
  const std::size_t n = grid.size();
  constexpr double kNone = -1.0;
  std::vector<double> mu(n, kNone);
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::vector<double> frob(n);
  if (options.use_bounds) {
    for (std::size_t i = 0; i < n; ++i) frob[i] = G[i].norm();
  }
  if (options.use_bounds) {
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return frob[a] > frob[b]; });
  }
  Peak best;
  double best_gamma = 1.0;
  for (std::size_t idx : order) {
    if (options.use_bounds) {
      // The rest are sorted by ||G||_F, itself an upper bound on mu_R: all pruned.
      if (frob[idx] <= best.mu) break;
      if (schatten8_bound(G[idx]) <= best.mu || sigma1_bound(G[idx]) <= best.mu) continue;
    }
    const MuKernel kernel(G[idx]);
    if (options.use_bounds && best_gamma < 1.0 && !kernel.real() &&
        kernel.sigma2(best_gamma) <= best.mu) {
      continue;
    }
    const RealMu rm = kernel.minimize(kScanBits);
    mu[idx] = rm.mu;
    if (rm.mu > best.mu) best.mu = rm.mu, best.w = grid[idx], best_gamma = rm.gamma;
  }
  // Interior local maxima among the evaluated points. A pruned neighbour never disqualifies a
  // point (its mu_R is unknown, only bounded), so every point the full scan would refine and
  // that was evaluated here is refined too.
  auto above = [&](std::size_t j, double v) { return mu[j] != kNone && mu[j] > v; };
  std::vector<std::size_t> candidates;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (mu[i] == kNone || mu[i] < options.refine_fraction * best.mu) continue;
    if (above(i - 1, mu[i]) || above(i + 1, mu[i])) continue;
    // A plateau (equal neighbours: a frequency-independent G, found by fuzzing) is refined at
    // its first point only; refining every point of it cost ~400 Brent searches for nothing.
    if (mu[i - 1] == mu[i]) continue;
    candidates.push_back(i);
  }
  std::sort(candidates.begin(), candidates.end(),
            [&](std::size_t a, std::size_t b) { return mu[a] > mu[b]; });
  for (std::size_t i : candidates) {
    boost::uintmax_t iters = 100;
    const auto [wr, negm] = boost::math::tools::brent_find_minima(
        [&](double x) {
          // Beyond the scan precision, mu_R with the polished gamma (real_mu): Brent alone
          // leaves a V-shaped minimum over gamma (two crossing singular values) ~1e-8 too high,
          // which would hide the peak in w.
          return options.refine_bits > kScanBits ? -real_mu(at(x)).mu
                                                 : -MuKernel(at(x)).minimize(kScanBits).mu;
        },
        grid[i - 1], grid[i + 1], options.refine_bits, iters);
    if (-negm > best.mu) best.mu = -negm, best.w = wr;
  }
  return best;
}

// r_R, gamma and the destabilizing perturbation at the critical frequency w, with the exact
// (fully converged) mu_R of G = G(w).
RealStabilityRadius finish_real_radius(const MatrixXcd& G, double w) {
  RealStabilityRadius out;
  const RealMu rm = real_mu(G);
  if (!(rm.mu > 0.0)) {
    out.radius = std::numeric_limits<double>::infinity();
    return out;
  }
  out.radius = 1.0 / rm.mu;
  out.frequency = w;
  out.gamma = rm.gamma;
  // Destabilizing perturbation (Qiu et al. 1995): with M(gamma) v = mu u for sigma_2,
  // w = v1 + j gamma v2 satisfies G w = mu (u1 + j gamma u2), so the real Delta with
  // Delta [u1, gamma u2] = [v1, gamma v2] / mu gives Delta G w = w: det(I - Delta G) = 0.
  const Index p = G.rows(), m = G.cols();
  const MatrixXd R = G.real(), I = G.imag();
  if (I.norm() <= 1e-14 * G.norm()) {
    const Eigen::JacobiSVD<MatrixXd> svd(R, Eigen::ComputeThinU | Eigen::ComputeThinV);
    out.destabilizing_perturbation =
        svd.matrixV().col(0) * svd.matrixU().col(0).transpose() / svd.singularValues()(0);
    return out;
  }
  const Eigen::JacobiSVD<MatrixXd> svd(gamma_matrix(R, I, rm.gamma),
                                       Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd u = svd.matrixU().col(1), v = svd.matrixV().col(1);
  MatrixXd U(p, 2), V(m, 2);
  U << u.head(p), rm.gamma * u.tail(p);
  V << v.head(m), rm.gamma * v.tail(m);
  const MatrixXd Upinv = U.completeOrthogonalDecomposition().pseudoInverse();
  out.destabilizing_perturbation = V * Upinv / svd.singularValues()(1);
  return out;
}

// keel's verdict (stability_verdict: rounding bounds, then the exact test of A_cl formed exactly
// from the loop's doubles): the radii are computed only for a loop proved stable.
bool clear_of_boundary(const ClosedLoop& loop) {
  return stability_verdict(loop).verdict == StabilityVerdict::Stable;
}

// The scan's peak after the certificate (certify_boundary_peak): raised where the level sets
// found a higher value, with the verdict.
struct CertifiedPeak {
  Peak peak;
  bool certified = false;
  double tolerance = 0.0;
  std::string reason;
};
CertifiedPeak certify_peak(const Peak& scan, const std::function<MatrixXcd(double)>& at,
                           PeakKind kind, const StabilityRadiusOptions& o,
                           const BoundaryTriple* system) {
  CertifiedPeak out{scan, false, 0.0, {}};
  if (!o.certify) {
    out.reason = "certificate not run (certify = false): the frequency scan alone";
    return out;
  }
  if (!system) {
    out.reason =
        "no dense state-space triple for the level sets (a sparse loop whose pencil is above "
        "certificate_max_pencil)";
    return out;
  }
  PeakCertificateOptions po;
  po.tolerance = o.certificate_tolerance;
  po.max_pencil_dimension = o.certificate_max_pencil;
  const PeakCertificate c = certify_boundary_peak(*system, kind, at, scan.mu, scan.w, po);
  if (c.mu > scan.mu) out.peak = {c.mu, c.frequency};
  out.certified = c.certified;
  out.tolerance = c.certified ? c.tolerance : 0.0;
  out.reason = c.reason;
  return out;
}

void check_options(const StabilityRadiusOptions& options) {
  if (options.grid_points < 10) {
    throw InvalidArgument("StabilityRadiusOptions.grid_points must be >= 10");
  }
  if (!(options.refine_fraction >= 0.0 && options.refine_fraction <= 1.0)) {
    throw InvalidArgument("StabilityRadiusOptions.refine_fraction must be in [0, 1]");
  }
  if (options.refine_bits < 8 || options.refine_bits > 52) {
    throw InvalidArgument("StabilityRadiusOptions.refine_bits must be in [8, 52]");
  }
  if (!(options.certificate_tolerance > 0.0 && options.certificate_tolerance < 1.0)) {
    throw InvalidArgument("StabilityRadiusOptions.certificate_tolerance must be in (0, 1)");
  }
  if (options.certificate_max_pencil < 0) {
    throw InvalidArgument("StabilityRadiusOptions.certificate_max_pencil must be >= 0");
  }
}

// r_R from the scan's peak: +inf (not certified) when mu_R vanished on the grid, else the
// certified peak finished at full precision. `exact(w)` is G(w) for the finishing step.
RealStabilityRadius real_radius_from_peak(const Peak& scan,
                                          const std::function<MatrixXcd(double)>& at,
                                          const std::function<MatrixXcd(double)>& exact,
                                          const StabilityRadiusOptions& options,
                                          const BoundaryTriple* system) {
  if (std::isnan(scan.mu)) throw NumericalError("real_stability_radius: mu_R is NaN on the grid");
  if (!(scan.mu > 0.0)) {
    RealStabilityRadius out;
    out.radius = std::numeric_limits<double>::infinity();
    out.not_certified_reason = "mu_R vanishes on the frequency grid";
    return out;
  }
  const CertifiedPeak c = certify_peak(scan, at, PeakKind::RealMu, options, system);
  RealStabilityRadius out = finish_real_radius(exact(c.peak.w), c.peak.w);
  out.certified = c.certified;
  out.certified_tolerance = c.tolerance;
  out.not_certified_reason = c.reason;
  return out;
}

}  // namespace

EigenvalueRoundingBounds eigenvalue_rounding_bounds(const MatrixXd& A) {
  EigenvalueRoundingBounds out;
  out.eigenvalues = Eigen::VectorXcd(0);
  out.bounds = Eigen::VectorXd(0);
  if (A.rows() == 0) return out;
  const Eigen::EigenSolver<MatrixXd> es(A, true);
  if (es.info() != Eigen::Success)
    throw NumericalError("stability boundary test: eigensolver failed");
  out.eigenvalues = es.eigenvalues();
  MatrixXcd V = es.eigenvectors();
  for (Index k = 0; k < V.cols(); ++k) V.col(k).normalize();
  const Eigen::VectorXd kappa = V.partialPivLu().inverse().rowwise().norm();
  // The eigensolver's backward error: n eps ||A||_F (the Hessenberg QR algorithm's bound is a
  // modest multiple of n eps ||A||). With eps ||A||_F alone, OpenBLAS's dgeev put the pair on the
  // unit circle of a 300-state loop (SparseVerdictStress) farther inside than its bound, and the
  // marginal loop was called stable.
  const double eps = std::numeric_limits<double>::epsilon(), norm = A.norm();
  const double n_eps = static_cast<double>(A.rows()) * eps;
  out.bounds.resize(out.eigenvalues.size());
  for (Index k = 0; k < out.eigenvalues.size(); ++k) {
    out.bounds[k] = std::isfinite(kappa[k]) ? std::min(kappa[k] * n_eps, std::sqrt(n_eps)) * norm
                                            : std::sqrt(n_eps) * norm;
  }
  return out;
}

double boundary_distance(std::complex<double> lambda, double h) {
  return h > 0.0 ? 1.0 - std::abs(lambda) : -lambda.real();
}

BoundaryClearance boundary_clearance(const MatrixXd& A, double h) {
  BoundaryClearance out;
  if (A.rows() == 0) return out;
  const EigenvalueRoundingBounds eb = eigenvalue_rounding_bounds(A);
  const Eigen::VectorXcd& ev = eb.eigenvalues;
  for (Index k = 0; k < ev.size(); ++k) {
    if (!is_stable_eigenvalue(ev[k], h)) {
      out.clear = false;
      out.unstable = true;
      out.eigenvalue = ev[k];
      out.distance = boundary_distance(ev[k], h);
      return out;
    }
  }
  for (Index k = 0; k < ev.size(); ++k) {
    if (!(boundary_distance(ev[k], h) > eb.bounds[k])) {
      out.clear = false;
      out.eigenvalue = ev[k];
      out.distance = boundary_distance(ev[k], h);
      out.bound = eb.bounds[k];
      return out;
    }
  }
  return out;
}

std::string to_string(StabilityVerdict v) {
  switch (v) {
    case StabilityVerdict::Stable:
      return "stable";
    case StabilityVerdict::Unstable:
      return "unstable";
    case StabilityVerdict::NotEstablished:
      break;
  }
  return "not established";
}

namespace {

std::string eigenvalue_text(cd l) {
  char buf[80];
  std::snprintf(buf, sizeof buf, "%.6g%+.6gj", l.real(), l.imag());
  return buf;
}

std::string short_sci(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

StabilityAssessment assess_stability(const MatrixXd& A, double h) {
  StabilityAssessment out;
  if (A.rows() == 0) {
    out.verdict = StabilityVerdict::Stable;
    out.reason = "no states";
    return out;
  }
  const BoundaryClearance c = boundary_clearance(A, h);
  if (c.clear) {
    // The eigenvalue nearest the boundary, for the record.
    const Eigen::VectorXcd ev = A.eigenvalues();
    Index k = 0;
    for (Index i = 1; i < ev.size(); ++i) {
      const double di = h > 0.0 ? std::abs(ev[i]) : ev[i].real();
      const double dk = h > 0.0 ? std::abs(ev[k]) : ev[k].real();
      if (di > dk) k = i;
    }
    out.verdict = StabilityVerdict::Stable;
    out.critical_eigenvalue = ev[k];
    out.reason =
        "every eigenvalue is farther from the stability boundary than its rounding "
        "bound (dense eigenvalues; nearest " +
        eigenvalue_text(ev[k]) + ")";
    return out;
  }
  out.critical_eigenvalue = c.eigenvalue;
  if (c.unstable) {
    out.verdict = StabilityVerdict::Unstable;
    out.reason =
        "eigenvalue " + eigenvalue_text(c.eigenvalue) +
        (h > 0.0 ? " is not inside the unit circle" : " is not in the open left half-plane");
    return out;
  }
  out.verdict = StabilityVerdict::NotEstablished;
  out.reason = "eigenvalue " + eigenvalue_text(c.eigenvalue) + " is " + short_sci(c.distance) +
               " from the stability boundary, within its rounding bound " + short_sci(c.bound);
  return out;
}

LoopFrequencyResponse::LoopFrequencyResponse(const ClosedLoop& loop) : h_(loop.sample_time) {
  const MatrixXd A = loop.A_cl();
  const Index n = A.rows();
  minus_A_ = -A.cast<cd>();
  left_ = loop.M2.cast<cd>();
  right_ = loop.M1.cast<cd>();
  if (n == 0) {
    modal_ = true;
    return;
  }
  const Eigen::EigenSolver<MatrixXd> es(A);
  if (es.info() != Eigen::Success)
    throw NumericalError("LoopFrequencyResponse: eigensolver failed");
  lambda_ = es.eigenvalues();
  const MatrixXcd V = es.eigenvectors();
  const Eigen::PartialPivLU<MatrixXcd> lu(V);
  const MatrixXcd Vinv = lu.inverse();
  const double cond =
      V.cwiseAbs().colwise().sum().maxCoeff() * Vinv.cwiseAbs().colwise().sum().maxCoeff();
  if (std::isfinite(cond) && cond <= 1e6) {
    modal_ = true;
    left_ = left_ * V;
    right_ = Vinv * right_;
  }
}

MatrixXcd LoopFrequencyResponse::operator()(double w) const {
  const cd s = boundary_point(h_, w);
  if (!modal_) {
    MatrixXcd E = minus_A_;
    E.diagonal().array() += s;
    return left_ * E.partialPivLu().solve(right_);
  }
  const Eigen::VectorXcd d = (s - lambda_.array()).inverse().matrix();
  MatrixXcd G = left_ * d.asDiagonal() * right_;
  // A real system has a real G at real s (w = 0, and w = pi/h for discrete loops); the modal
  // sum leaves rounding noise in the imaginary part there, which would make mu_R look complex.
  if (s.imag() == 0.0 || (h_ > 0.0 && std::abs(s.imag()) <= 1e-15)) G = G.real().cast<cd>();
  return G;
}

std::vector<double> boundary_frequency_grid(const Eigen::VectorXcd& ev, double h, int grid_points) {
  std::vector<double> grid{0.0};
  const double pi = std::acos(-1.0);
  if (h > 0.0) {
    // Log-spaced from 1e-3 x the slowest continuous-equivalent pole frequency |log z| / h up to
    // Nyquist: a linear grid is far too coarse where the dynamics are when h is small.
    const double nyquist = pi / h;
    double lo = nyquist;
    for (Index k = 0; k < ev.size(); ++k) {
      const double r = std::abs(std::log(ev[k])) / h;
      if (r > 0.0 && std::isfinite(r)) lo = std::min(lo, r);
    }
    lo = std::min(1e-3 * lo, 1e-3 * nyquist);
    for (int i = 0; i < grid_points; ++i)
      grid.push_back(lo * std::pow(nyquist / lo, static_cast<double>(i) / (grid_points - 1)));
    grid.push_back(nyquist);
    for (Index k = 0; k < ev.size(); ++k) grid.push_back(std::abs(std::arg(ev[k])) / h);
  } else {
    double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
    for (Index k = 0; k < ev.size(); ++k) {
      const double r = std::abs(ev[k]);
      if (r > 0.0) lo = std::min(lo, r), hi = std::max(hi, r);
    }
    if (!std::isfinite(lo)) lo = hi = 1.0;
    lo *= 1e-3;
    hi *= 1e2;
    for (int i = 0; i < grid_points; ++i)
      grid.push_back(lo * std::pow(hi / lo, static_cast<double>(i) / (grid_points - 1)));
    for (Index k = 0; k < ev.size(); ++k) {
      const double r = std::abs(ev[k]);
      if (r > 0.0 && -ev[k].real() / r < 0.5) grid.push_back(std::abs(ev[k].imag()));
    }
  }
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  return grid;
}

MatrixXcd loop_frequency_response(const ClosedLoop& loop, double w) {
  MatrixXcd E = -loop.A_cl().cast<cd>();
  E.diagonal().array() += boundary_point(loop.sample_time, w);
  return loop.M2.cast<cd>() * E.partialPivLu().solve(loop.M1.cast<cd>());
}

RealStabilityRadius real_stability_radius(const ClosedLoop& loop,
                                          const StabilityRadiusOptions& options) {
  check_options(options);
  const LoopFrequencyResponse response(loop);
  if (!clear_of_boundary(loop)) {
    RealStabilityRadius out;  // radius 0: exact for a loop that is not (clearly) stable
    out.certified = true;
    return out;
  }
  const std::vector<double> grid =
      boundary_frequency_grid(response.eigenvalues(), loop.sample_time, options.grid_points);
  std::vector<MatrixXcd> G(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) G[i] = response(grid[i]);
  const Peak peak = sup_real_mu(grid, G, response, options);
  const BoundaryTriple system{loop.A_cl(), loop.M1, loop.M2, loop.sample_time};
  return real_radius_from_peak(
      peak, [&](double w) { return response(w); },
      [&](double w) { return loop_frequency_response(loop, w); }, options, &system);
}

RealStabilityRadius real_stability_radius_on_grid(const std::vector<double>& grid,
                                                  const std::vector<MatrixXcd>& G,
                                                  const std::function<MatrixXcd(double)>& at,
                                                  const StabilityRadiusOptions& options,
                                                  const BoundaryTriple* system) {
  check_options(options);
  if (grid.size() != G.size()) {
    throw InvalidArgument("real_stability_radius_on_grid: " + std::to_string(G.size()) +
                          " responses for " + std::to_string(grid.size()) + " frequencies");
  }
  const Peak peak = sup_real_mu(grid, G, at, options);
  return real_radius_from_peak(peak, at, at, options, system);
}

ComplexStabilityRadius complex_stability_radius_on_grid(const std::vector<double>& grid,
                                                        const std::vector<MatrixXcd>& G,
                                                        const std::function<MatrixXcd(double)>& at,
                                                        const StabilityRadiusOptions& options,
                                                        const BoundaryTriple* system) {
  check_options(options);
  const std::size_t n = grid.size();
  if (G.size() != n) {
    throw InvalidArgument("complex_stability_radius_on_grid: " + std::to_string(G.size()) +
                          " responses for " + std::to_string(n) + " frequencies");
  }
  std::vector<double> s(n);
  for (std::size_t i = 0; i < n; ++i) {
    s[i] = sigma_max_small(G[i]);
    if (std::isnan(s[i])) throw NumericalError("complex_stability_radius: sigma_max is NaN");
  }
  double best = -1.0, best_w = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (s[i] > best) best = s[i], best_w = grid[i];
  }
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (s[i] < s[i - 1] || s[i] < s[i + 1] || s[i] < options.refine_fraction * best) continue;
    boost::uintmax_t iters = 100;
    const auto [wr, negs] = boost::math::tools::brent_find_minima(
        [&](double x) { return -sigma_max_small(at(x)); }, grid[i - 1], grid[i + 1], 40, iters);
    if (-negs > best) best = -negs, best_w = wr;
  }
  ComplexStabilityRadius out;
  if (!(best > 0.0)) {
    out.radius = std::numeric_limits<double>::infinity();
    out.not_certified_reason = "sigma_max(G) vanishes on the frequency grid";
    return out;
  }
  const CertifiedPeak c = certify_peak({best, best_w}, at, PeakKind::SigmaMax, options, system);
  out.radius = 1.0 / c.peak.mu;
  out.frequency = c.peak.w;
  out.certified = c.certified;
  out.certified_tolerance = c.tolerance;
  out.not_certified_reason = c.reason;
  return out;
}

StabilityRadiiOfTransform::StabilityRadiiOfTransform(const ClosedLoop& loop,
                                                     const StabilityRadiusOptions& options)
    : nc_(loop.controller_order), options_(options) {
  check_options(options);
  const auto response = std::make_shared<const LoopFrequencyResponse>(loop);
  response_ = [response](double w) { return (*response)(w); };
  stable_ = clear_of_boundary(loop);
  if (!stable_) return;
  system_ = BoundaryTriple{loop.A_cl(), loop.M1, loop.M2, loop.sample_time};
  grid_ = boundary_frequency_grid(response->eigenvalues(), loop.sample_time, options.grid_points);
  G_.resize(grid_.size());
  for (std::size_t i = 0; i < grid_.size(); ++i) G_[i] = response_(grid_[i]);
}

StabilityRadiiOfTransform::StabilityRadiiOfTransform(Index controller_order, bool stable,
                                                     std::vector<double> grid,
                                                     std::vector<MatrixXcd> G,
                                                     std::function<MatrixXcd(double)> response,
                                                     const StabilityRadiusOptions& options,
                                                     std::optional<BoundaryTriple> system)
    : nc_(controller_order),
      stable_(stable),
      options_(options),
      response_(std::move(response)),
      grid_(std::move(grid)),
      G_(std::move(G)),
      system_(std::move(system)) {
  check_options(options);
  if (grid_.size() != G_.size() || (stable_ && grid_.empty()) || !response_) {
    throw InvalidArgument("StabilityRadiiOfTransform: " + std::to_string(grid_.size()) +
                          " frequencies and " + std::to_string(G_.size()) +
                          " responses (expected as many, at least one, and a response function)");
  }
}

namespace {

MatrixXd checked_inverse(const Eigen::Ref<const MatrixXd>& T, Index nc, const char* who) {
  if (T.rows() != nc || T.cols() != nc) {
    throw InvalidArgument(std::string(who) + ": T must be " + std::to_string(nc) + " x " +
                          std::to_string(nc));
  }
  const Eigen::FullPivLU<MatrixXd> lu(T);
  if (!lu.isInvertible()) throw NumericalError(std::string(who) + ": T is singular");
  return lu.inverse();
}

}  // namespace

void transform_frequency_response(MatrixXcd& G, const MatrixXd& T, const MatrixXd& Tinv) {
  const Index nc = T.rows();
  G.rightCols(nc) = G.rightCols(nc) * T;
  G.bottomRows(nc) = Tinv * G.bottomRows(nc);
}

std::vector<MatrixXcd> StabilityRadiiOfTransform::transformed_grid(const MatrixXd& T,
                                                                   const MatrixXd& Tinv) const {
  std::vector<MatrixXcd> G = G_;
  for (MatrixXcd& g : G) transform_frequency_response(g, T, Tinv);
  return G;
}

std::optional<BoundaryTriple> StabilityRadiiOfTransform::transformed_system(
    const MatrixXd& T, const MatrixXd& Tinv) const {
  if (!system_) return std::nullopt;
  BoundaryTriple s = *system_;
  s.B.rightCols(nc_) = s.B.rightCols(nc_) * T;
  s.C.bottomRows(nc_) = Tinv * s.C.bottomRows(nc_);
  return s;
}

RealStabilityRadius StabilityRadiiOfTransform::real(const Eigen::Ref<const MatrixXd>& T) const {
  return real(T, options_.certify);
}

RealStabilityRadius StabilityRadiiOfTransform::real(const Eigen::Ref<const MatrixXd>& T_in,
                                                    bool certify) const {
  const MatrixXd Tinv = checked_inverse(T_in, nc_, "StabilityRadiiOfTransform::real");
  if (!stable_) {
    RealStabilityRadius out;
    out.certified = true;
    return out;
  }
  const MatrixXd T = T_in;
  auto at = [&](double w) {
    MatrixXcd g = response_(w);
    transform_frequency_response(g, T, Tinv);
    return g;
  };
  StabilityRadiusOptions o = options_;
  o.certify = certify;
  const std::optional<BoundaryTriple> s =
      certify ? transformed_system(T, Tinv) : std::optional<BoundaryTriple>();
  return real_stability_radius_on_grid(grid_, transformed_grid(T, Tinv), at, o, s ? &*s : nullptr);
}

ComplexStabilityRadius StabilityRadiiOfTransform::complex(
    const Eigen::Ref<const MatrixXd>& T_in) const {
  const MatrixXd Tinv = checked_inverse(T_in, nc_, "StabilityRadiiOfTransform::complex");
  if (!stable_) {
    ComplexStabilityRadius out;
    out.certified = true;
    return out;
  }
  const MatrixXd T = T_in;
  auto at = [&](double w) {
    MatrixXcd g = response_(w);
    transform_frequency_response(g, T, Tinv);
    return g;
  };
  const std::optional<BoundaryTriple> s = transformed_system(T, Tinv);
  return complex_stability_radius_on_grid(grid_, transformed_grid(T, Tinv), at, options_,
                                          s ? &*s : nullptr);
}

namespace {

// Continuous-time level-set iteration for a stable (A, B, C, D).
HinfNorm hinf_continuous(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, const MatrixXd& D,
                         double tol) {
  const Index n = A.rows(), m = B.cols(), p = C.rows();
  const StateSpace sys(A, B, C, D);
  auto sv = [&](double w) { return sigma_max_small(sys.evaluate(cd(0.0, w))); };
  HinfNorm out;
  // Initial lower bound: w = 0, w = infinity (D), and the pole with the smallest damping.
  out.norm = sigma_max_small(D.cast<cd>());
  out.frequency = std::numeric_limits<double>::infinity();
  const double g0 = sv(0.0);
  if (g0 >= out.norm) out.norm = g0, out.frequency = 0.0;
  const Eigen::VectorXcd ev =
      n ? Eigen::EigenSolver<MatrixXd>(A).eigenvalues() : Eigen::VectorXcd();
  double worst_ratio = -1.0, wp = 0.0;
  for (Index k = 0; k < ev.size(); ++k) {
    const double r = std::abs(ev[k]);
    if (r == 0.0) continue;
    const double ratio = std::abs(ev[k].imag() / ev[k].real()) / r;
    if (ratio > worst_ratio) worst_ratio = ratio, wp = std::abs(ev[k]);
  }
  if (wp > 0.0) {
    const double g = sv(wp);
    if (g > out.norm) out.norm = g, out.frequency = wp;
  }
  // A coarse log sweep over the range of the pole moduli. Without it a peak above sigma_max(D)
  // can be missed when the start is gamma = sigma_max(D) (e.g. a sensitivity S = I - ...): there
  // D^T D - gamma^2 I is singular to within the tolerance, H(gamma) is dominated by its inverse
  // and its imaginary-axis eigenvalues are lost, so the iteration would stop at once.
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (Index k = 0; k < ev.size(); ++k) {
    const double r = std::abs(ev[k]);
    if (r > 0.0) lo = std::min(lo, r), hi = std::max(hi, r);
  }
  if (hi > 0.0) {
    constexpr int kSweep = 64;
    const double a = std::log(1e-2 * lo), b = std::log(1e2 * hi);
    for (int i = 0; i < kSweep; ++i) {
      const double w = std::exp(a + (b - a) * i / (kSweep - 1));
      const double g = sv(w);
      if (g > out.norm) out.norm = g, out.frequency = w;
    }
  }
  if (n == 0 || out.norm == 0.0) {
    if (out.norm == 0.0) out.frequency = 0.0;
    return out;
  }
  for (int iter = 0; iter < 100; ++iter) {
    const double gamma = (1.0 + 2.0 * tol) * out.norm;
    // H(gamma) with R = D^T D - gamma^2 I, S = D D^T - gamma^2 I.
    const MatrixXd R = D.transpose() * D - gamma * gamma * MatrixXd::Identity(m, m);
    const MatrixXd S = D * D.transpose() - gamma * gamma * MatrixXd::Identity(p, p);
    const Eigen::PartialPivLU<MatrixXd> Rl(R), Sl(S);
    MatrixXd H(2 * n, 2 * n);
    H << A - B * Rl.solve(D.transpose() * C), -gamma * B * Rl.solve(B.transpose()),
        gamma * C.transpose() * Sl.solve(C),
        -A.transpose() + C.transpose() * D * Rl.solve(B.transpose());
    const Eigen::VectorXcd hev = lapack_eigenvalues(H, "hinf_norm: Hamiltonian eigenvalues");
    std::vector<double> ws;
    const double scale = std::max(1.0, H.norm());
    for (Index k = 0; k < hev.size(); ++k) {
      if (std::abs(hev[k].real()) <= 1e-8 * scale && hev[k].imag() >= 0.0)
        ws.push_back(hev[k].imag());
    }
    if (ws.empty()) break;  // gamma is above the norm: out.norm is within tol
    std::sort(ws.begin(), ws.end());
    bool improved = false;
    // Midpoints of consecutive crossing frequencies (and the single crossing itself).
    std::vector<double> probes;
    if (ws.size() == 1) probes.push_back(ws[0]);
    for (std::size_t i = 0; i + 1 < ws.size(); ++i) probes.push_back(0.5 * (ws[i] + ws[i + 1]));
    for (double w : probes) {
      const double g = sv(w);
      if (g > out.norm) out.norm = g, out.frequency = w, improved = true;
    }
    if (!improved) break;
  }
  return out;
}

}  // namespace

HinfNorm hinf_norm(const StateSpace& sys, double tolerance) {
  if (!sys.is_stable()) {
    throw InvalidArgument("hinf_norm: system is not asymptotically stable");
  }
  if (!(tolerance > 0.0)) throw InvalidArgument("hinf_norm: tolerance must be positive");
  if (!sys.is_discrete()) return hinf_continuous(sys.A(), sys.B(), sys.C(), sys.D(), tolerance);
  // z = (1 + s)/(1 - s): A_c = (A - I)(A + I)^-1, B_c = sqrt2 (A + I)^-1 B,
  // C_c = sqrt2 C (A + I)^-1, D_c = D - C (A + I)^-1 B; |z| = 1 <-> s = j tan(theta/2).
  const Index n = sys.order();
  const MatrixXd I = MatrixXd::Identity(n, n);
  const Eigen::PartialPivLU<MatrixXd> lu(sys.A() + I);
  const MatrixXd Ainv = n ? MatrixXd(lu.inverse()) : MatrixXd(0, 0);
  const double r2 = std::sqrt(2.0);
  HinfNorm c = hinf_continuous((sys.A() - I) * Ainv, r2 * Ainv * sys.B(), r2 * sys.C() * Ainv,
                               sys.D() - sys.C() * Ainv * sys.B(), tolerance);
  const double theta = std::isinf(c.frequency) ? std::acos(-1.0) : 2.0 * std::atan(c.frequency);
  c.frequency = theta / sys.sample_time();
  return c;
}

ComplexStabilityRadius complex_stability_radius(const ClosedLoop& loop) {
  ComplexStabilityRadius out;
  out.certified = true;  // 0 for a loop that is not clear of the boundary, else the level sets
  const StateSpace g(loop.A_cl(), loop.M1, loop.M2, MatrixXd::Zero(loop.M2.rows(), loop.M1.cols()),
                     loop.sample_time);
  if (!clear_of_boundary(loop)) return out;
  HinfNorm h;
  try {
    h = hinf_norm(g);
  } catch (const std::exception& e) {  // NumericalError, or InvalidArgument from is_stable()
    // A loop proved stable whose pole lies within rounding of the boundary (2^-40 from s = 0):
    // G(s) is numerically singular there, and the norm is undefined in double precision.
    out.radius = std::numeric_limits<double>::quiet_NaN();
    out.certified = false;
    out.not_certified_reason =
        std::string("the H-infinity norm of the loop could not be computed: ") + e.what();
    return out;
  }
  out.radius = h.norm > 0.0 ? 1.0 / h.norm : std::numeric_limits<double>::infinity();
  out.frequency = h.frequency;
  out.certified_tolerance = 2e-10;  // hinf_norm's default: at most 2 x 1e-10 below the supremum
  return out;
}

}  // namespace keel
