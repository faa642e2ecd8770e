#include "synthesis/peak_certificate.hpp"
#include "base/numbers.hpp"
#include "synthesis/svd.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <lapacke.h>
#include <boost/math/tools/minima.hpp>

#include "base/error.hpp"
#include "synthesis/eigen.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel {

namespace {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;

// The pencil (M, E) whose finite real eigenvalues are the values of the boundary variable at
// which `level` is a singular value of P(gamma, .) (docs/fragility.md, "The certificate").
// With realrep(X + jY) = [X, -Y; Y, X], J = realrep(j I_n), Ah = diag(A, A),
// Bh = diag(B, gamma B), Ch = diag(C, C / gamma), P(gamma, w) = Ch realrep((s - A)^-1) Bh, and
// for unknowns q = [x; z; u; v] (P v = level u, P^T u = level v):
//   continuous, variable nu = w:        realrep(jnu - A) = nu J - Ah,
//     M = [Ah 0 0 Bh; 0 Ah^T Ch^T 0; Ch 0 -l I 0; 0 Bh^T 0 -l I],  E = diag(J, -J, 0, 0);
//   discrete, variable t = tan(wh / 2): realrep(exp(jwh)) = (I + tJ)(I - tJ)^-1,
//     M = [I-Ah 0 0 -Bh; 0 I-Ah^T -Ch^T 0; Ch 0 -l I 0; 0 Bh^T 0 -l I],
//     E = [-(I+Ah)J 0 0 0; 0 J(I+Ah^T) J Ch^T 0; Ch J 0 0 0; 0 0 0 0].
struct Pencil {
  MatrixXd M, E;
};

Pencil level_set_pencil(const BoundaryTriple& s, double gamma, double level) {
  const Index n = s.A.rows(), m = s.B.cols(), p = s.C.rows();
  const Index n2 = 2 * n, m2 = 2 * m, p2 = 2 * p, d = 2 * n2 + p2 + m2;
  MatrixXd Ah = MatrixXd::Zero(n2, n2), Bh = MatrixXd::Zero(n2, m2), Ch = MatrixXd::Zero(p2, n2),
           J = MatrixXd::Zero(n2, n2);
  Ah.topLeftCorner(n, n) = s.A;
  Ah.bottomRightCorner(n, n) = s.A;
  Bh.topLeftCorner(n, m) = s.B;
  Bh.bottomRightCorner(n, m) = gamma * s.B;
  Ch.topLeftCorner(p, n) = s.C;
  Ch.bottomRightCorner(p, n) = s.C / gamma;
  J.topRightCorner(n, n) = -MatrixXd::Identity(n, n);
  J.bottomLeftCorner(n, n) = MatrixXd::Identity(n, n);
  Pencil out{MatrixXd::Zero(d, d), MatrixXd::Zero(d, d)};
  MatrixXd& M = out.M;
  MatrixXd& E = out.E;
  // Block offsets of x, z, u, v.
  const Index ox = 0, oz = n2, ou = 2 * n2, ov = 2 * n2 + p2;
  M.block(ou, ox, p2, n2) = Ch;
  M.block(ou, ou, p2, p2) = -level * MatrixXd::Identity(p2, p2);
  M.block(ov, oz, m2, n2) = Bh.transpose();
  M.block(ov, ov, m2, m2) = -level * MatrixXd::Identity(m2, m2);
  if (s.sample_time > 0.0) {
    const MatrixXd I = MatrixXd::Identity(n2, n2);
    M.block(ox, ox, n2, n2) = I - Ah;
    M.block(ox, ov, n2, m2) = -Bh;
    M.block(oz, oz, n2, n2) = I - Ah.transpose();
    M.block(oz, ou, n2, p2) = -Ch.transpose();
    E.block(ox, ox, n2, n2) = -(I + Ah) * J;
    E.block(oz, oz, n2, n2) = J * (I + Ah.transpose());
    E.block(oz, ou, n2, p2) = J * Ch.transpose();
    E.block(ou, ox, p2, n2) = Ch * J;
  } else {
    M.block(ox, ox, n2, n2) = Ah;
    M.block(ox, ov, n2, m2) = Bh;
    M.block(oz, oz, n2, n2) = Ah.transpose();
    M.block(oz, ou, n2, p2) = Ch.transpose();
    E.block(ox, ox, n2, n2) = J;
    E.block(oz, oz, n2, n2) = -J;
  }
  return out;
}

// Finite generalized eigenvalues of (M, E) by LAPACK's QZ with balancing (dggevx).
std::vector<cd> generalized_eigenvalues(Pencil pencil) {
  const lapack_int d = static_cast<lapack_int>(pencil.M.rows());
  std::vector<double> ar(d), ai(d), be(d), ls(d), rs(d);
  lapack_int ilo = 0, ihi = 0;
  double abnrm = 0.0, bbnrm = 0.0;
  const lapack_int info =
      LAPACKE_dggevx(LAPACK_COL_MAJOR, 'B', 'N', 'N', 'N', d, pencil.M.data(), d, pencil.E.data(),
                     d, ar.data(), ai.data(), be.data(), nullptr, 1, nullptr, 1, &ilo, &ihi,
                     ls.data(), rs.data(), &abnrm, &bbnrm, nullptr, nullptr);
  if (info != 0) {
    throw NumericalError(
        "peak certificate: the QZ algorithm failed on the level-set pencil (info " +
        std::to_string(info) + ")");
  }
  std::vector<cd> out;
  for (lapack_int k = 0; k < d; ++k) {
    const cd alpha(ar[k], ai[k]);
    if (!(std::abs(be[k]) > 1e3 * std::numeric_limits<double>::epsilon() * std::abs(alpha)))
      continue;  // infinite (E is singular by construction)
    out.push_back(alpha / be[k]);
  }
  return out;
}

// The boundary frequency of the pencil variable: w = nu (continuous), w = 2 atan(t) / h.
double frequency_of(double variable, double h) {
  return h > 0.0 ? 2.0 * std::atan(variable) / h : variable;
}

MatrixXd gamma_matrix(const MatrixXcd& G, double g) {
  const Index p = G.rows(), m = G.cols();
  MatrixXd P(2 * p, 2 * m);
  P << G.real(), -g * G.imag(), G.imag() / g, G.real();
  return P;
}

double sigma2(const MatrixXcd& G, double gamma) {
  if (G.size() == 0) return 0.0;
  const Eigen::VectorXd s = Eigen::JacobiSVD<MatrixXd>(gamma_matrix(G, gamma)).singularValues();
  return s.size() > 1 ? s(1) : 0.0;
}

struct PointValue {
  double value = 0.0;
  double gamma = 1.0;
};

PointValue peak_function(PeakKind kind, const MatrixXcd& G) {
  if (G.size() == 0) return {};
  if (kind == PeakKind::SigmaMax) return {singular_values(G)(0), 1.0};
  const RealMu rm = real_mu(G);
  return {rm.mu, rm.gamma};
}

struct Interval {
  double a = 0.0, b = 0.0;
};

double midpoint(const Interval& I) {
  return std::isinf(I.b) ? 2.0 * I.a + 1.0 : 0.5 * (I.a + I.b);
}

}  // namespace

Index level_set_pencil_dimension(const BoundaryTriple& s) {
  return 4 * s.A.rows() + 2 * s.C.rows() + 2 * s.B.cols();
}

std::vector<double> level_crossing_frequencies(const BoundaryTriple& s, double gamma,
                                               double level) {
  if (!(level > 0.0) || !(gamma > 0.0)) {
    throw InvalidArgument("level_crossing_frequencies: gamma and level must be positive");
  }
  const double h = s.sample_time;
  std::vector<double> out;
  for (const cd& l : generalized_eigenvalues(level_set_pencil(s, gamma, level))) {
    if (!std::isfinite(l.real()) || !std::isfinite(l.imag())) continue;
    if (std::abs(l.imag()) > 1e-3 * std::abs(l) + 1e-14) continue;
    out.push_back(frequency_of(std::abs(l.real()), h));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

PeakCertificate certify_boundary_peak(const BoundaryTriple& s, PeakKind kind,
                                      const std::function<MatrixXcd(double)>& response, double mu0,
                                      double w0, const PeakCertificateOptions& o) {
  const Index n = s.A.rows();
  if (s.A.cols() != n || s.B.rows() != n || s.C.cols() != n) {
    throw InvalidArgument("certify_boundary_peak: A, B, C sizes are inconsistent");
  }
  if (!(o.tolerance > 0.0) || o.max_level_sets < 1 || !(s.sample_time >= 0.0) || !response) {
    throw InvalidArgument(
        "certify_boundary_peak: tolerance and max_level_sets must be positive, the sample time "
        ">= 0 and a response given");
  }
  const double h = s.sample_time;
  const double w_max = h > 0.0 ? std::acos(-1.0) / h : kInf;
  PeakCertificate out;
  out.mu = std::max(0.0, mu0);
  out.frequency = w0;
  const Index dim = level_set_pencil_dimension(s);
  if (dim > o.max_pencil_dimension) {
    out.reason = "level-set pencil of dimension " + std::to_string(dim) + " above the limit " +
                 std::to_string(o.max_pencil_dimension);
    return out;
  }
  auto value_at = [&](double w) {
    ++out.evaluations;
    return peak_function(kind, response(w));
  };
  const PointValue v0 = value_at(w0);
  --out.evaluations;  // the caller's own peak
  if (v0.value >= out.mu) out.mu = v0.value;
  out.gamma = v0.gamma;
  if (!(out.mu > 0.0)) {
    // f vanishes at the caller's peak; only G = 0 everywhere is certified here.
    out.reason = "the peak value is zero";
    return out;
  }

  std::vector<Interval> uncovered{{0.0, w_max}};
  // Removes from `uncovered` every frequency where sigma_2(P(gamma, w)) <= level.
  auto cover = [&](double gamma, double level) {
    ++out.level_sets;
    std::vector<double> cuts = level_crossing_frequencies(s, gamma, level);
    cuts.insert(cuts.begin(), 0.0);
    cuts.push_back(w_max);
    std::vector<Interval> next;
    for (const Interval& u : uncovered) {
      // Pieces of u between consecutive crossings: the number of singular values of P above
      // the level is constant on each, so one value decides the piece.
      double a = u.a;
      auto first = std::upper_bound(cuts.begin(), cuts.end(), u.a);
      for (auto it = first;; ++it) {
        const double b = it == cuts.end() ? u.b : std::min(*it, u.b);
        if (b > a) {
          bool above = false;
          if (std::isinf(b)) {
            above = false;  // continuous: G(w) -> 0 as w -> inf, and no crossing beyond a
          } else {
            above = sigma2(response(0.5 * (a + b)), gamma) > level;
          }
          if (above) {
            if (!next.empty() && next.back().b == a) {
              next.back().b = b;
            } else {
              next.push_back({a, b});
            }
          }
        }
        if (it == cuts.end() || *it >= u.b) break;
        a = *it;
      }
    }
    uncovered = std::move(next);
  };

  // The covering runs at the requested tolerance for the first tenth of the budget, then (what
  // is covered stays covered at a higher level) at 1e3 times it up to half of the budget, then
  // at 1e6 times it: where the minimizing gamma is a crossing of two singular values (a V in
  // gamma), a level set at a fixed gamma covers a width proportional to the margin below the
  // level, so the count grows as 1 / sqrt(tolerance), and a looser certificate is better than
  // none. `tolerance` is the one reached.
  double tol = o.tolerance;
  int escalations = 0;
  const int stages[2] = {std::max(1, o.max_level_sets / 10), std::max(1, o.max_level_sets / 2)};
  cover(out.gamma, out.mu * (1.0 + tol));
  while (!uncovered.empty()) {
    if (out.level_sets >= o.max_level_sets) {
      out.reason = "the level sets left " + std::to_string(uncovered.size()) +
                   " frequency interval(s) uncovered after " + std::to_string(out.level_sets) +
                   " pencils (first [" + std::to_string(uncovered.front().a) + ", " +
                   std::to_string(uncovered.front().b) + "] rad/s)";
      out.tolerance = tol;
      return out;
    }
    if (escalations < 2 && out.level_sets >= stages[escalations]) {
      tol *= 1e3;
      ++escalations;
    }
    // Each uncovered interval: f at its midpoint; one above the current peak starts a local
    // maximization (Brent) inside the interval, which raises the level.
    struct Candidate {
      Interval interval;
      double w;
      PointValue v;
    };
    std::vector<Candidate> candidates;
    std::vector<Interval> kept;
    for (const Interval& u : uncovered) {
      const double w = midpoint(u);
      const PointValue v = value_at(w);
      const double level = out.mu * (1.0 + tol);
      // An interval at the resolution of double precision in w (relative width 1e-12: two
      // crossings of different level sets at the same frequency) is represented by its midpoint:
      // a value above the peak becomes the peak, and the interval is covered.
      if (!std::isinf(u.b) && u.b - u.a <= 1e-12 * std::max(u.b, 1e-300)) {
        if (v.value > level) {
          out.mu = v.value;
          out.frequency = w;
          out.gamma = v.gamma;
        }
        continue;
      }
      kept.push_back(u);
      candidates.push_back({u, w, v});
    }
    uncovered = std::move(kept);
    if (uncovered.empty()) break;
    std::sort(candidates.begin(), candidates.end(),
              [](const Candidate& x, const Candidate& y) { return x.v.value > y.v.value; });
    for (Candidate& c : candidates) {
      if (c.v.value > out.mu) {
        const double hi = std::isinf(c.interval.b) ? 4.0 * c.w + 1.0 : c.interval.b;
        boost::uintmax_t iters = 200;
        const auto [wr, neg] = boost::math::tools::brent_find_minima(
            [&](double x) { return -value_at(x).value; }, c.interval.a, hi, 52, iters);
        PointValue best = c.v;
        double wbest = c.w;
        if (-neg > best.value) {
          best = value_at(wr);
          wbest = wr;
        }
        if (best.value > out.mu) {
          out.mu = best.value;
          out.frequency = wbest;
          out.gamma = best.gamma;
          c.v = best;
          c.w = wbest;
        }
      }
    }
    // Level sets at the gamma of each candidate, highest first, while its point is uncovered.
    for (const Candidate& c : candidates) {
      const bool still = std::any_of(uncovered.begin(), uncovered.end(),
                                     [&](const Interval& u) { return u.a <= c.w && c.w <= u.b; });
      if (!still) continue;
      if (out.level_sets >= o.max_level_sets) break;
      cover(c.v.gamma, out.mu * (1.0 + tol));
      if (uncovered.empty()) break;
    }
  }
  out.certified = true;
  out.tolerance = tol;
  out.reason.clear();
  return out;
}

}  // namespace keel
