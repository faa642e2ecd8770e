#include "synthesis/stability_radius.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/roots.hpp>

#include "synthesis/error.hpp"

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

namespace {

// G at the boundary point for w, with A_cl, M1, M2 already in complex form (hot path of r_R).
MatrixXcd frequency_response(const MatrixXcd& minus_A, const MatrixXcd& M1, const MatrixXcd& M2,
                             double h, double w) {
  const cd s = h > 0.0 ? std::exp(cd(0.0, w * h)) : cd(0.0, w);
  MatrixXcd E = minus_A;
  E.diagonal().array() += s;
  return M2 * E.partialPivLu().solve(M1);
}

}  // namespace

MatrixXcd loop_frequency_response(const ClosedLoop& loop, double w) {
  return frequency_response(-loop.A_cl().cast<cd>(), loop.M1.cast<cd>(), loop.M2.cast<cd>(),
                            loop.sample_time, w);
}

RealStabilityRadius real_stability_radius(const ClosedLoop& loop,
                                          const StabilityRadiusOptions& options) {
  const MatrixXd A = loop.A_cl();
  const double h = loop.sample_time;
  const Eigen::VectorXcd ev =
      A.size() ? Eigen::EigenSolver<MatrixXd>(A).eigenvalues() : Eigen::VectorXcd(0);
  RealStabilityRadius out;
  for (Index k = 0; k < ev.size(); ++k) {
    if (!is_stable_eigenvalue(ev[k], h)) return out;  // radius 0: already unstable
  }
  if (options.grid_points < 10) {
    throw InvalidArgument("StabilityRadiusOptions.grid_points must be >= 10");
  }
  // Frequency grid over the boundary.
  std::vector<double> grid{0.0};
  const double pi = std::acos(-1.0);
  if (h > 0.0) {
    for (int i = 1; i <= options.grid_points; ++i) grid.push_back(pi / h * i / options.grid_points);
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
    for (int i = 0; i < options.grid_points; ++i)
      grid.push_back(lo * std::pow(hi / lo, static_cast<double>(i) / (options.grid_points - 1)));
    for (Index k = 0; k < ev.size(); ++k) {
      const double r = std::abs(ev[k]);
      if (r > 0.0 && -ev[k].real() / r < 0.5) grid.push_back(std::abs(ev[k].imag()));
    }
  }
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  const MatrixXcd minus_A = -A.cast<cd>(), M1 = loop.M1.cast<cd>(), M2 = loop.M2.cast<cd>();
  auto response = [&](double w) { return frequency_response(minus_A, M1, M2, h, w); };
  auto mu_at = [&](double w) { return real_mu(response(w)).mu; };
  std::vector<double> mu(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) mu[i] = mu_at(grid[i]);
  double best_mu = -1.0, best_w = 0.0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const bool left = i == 0 || mu[i] >= mu[i - 1];
    const bool right = i + 1 == grid.size() || mu[i] >= mu[i + 1];
    if (!(left && right)) continue;
    double w = grid[i], m = mu[i];
    if (i > 0 && i + 1 < grid.size()) {  // Brent refinement of the interior local maximum
      const auto [wr, negm] = boost::math::tools::brent_find_minima(
          [&](double x) { return -mu_at(x); }, grid[i - 1], grid[i + 1], 40);
      if (-negm > m) w = wr, m = -negm;
    }
    if (m > best_mu) best_mu = m, best_w = w;
  }
  if (!(best_mu > 0.0)) {
    out.radius = std::numeric_limits<double>::infinity();
    return out;
  }
  out.radius = 1.0 / best_mu;
  out.frequency = best_w;
  // Destabilizing perturbation (Qiu et al. 1995): with M(gamma) v = mu u for sigma_2,
  // w = v1 + j gamma v2 satisfies G w = mu (u1 + j gamma u2), so the real Delta with
  // Delta [u1, gamma u2] = [v1, gamma v2] / mu gives Delta G w = w: det(I - Delta G) = 0.
  const MatrixXcd G = response(best_w);
  const RealMu rm = real_mu(G);
  out.gamma = rm.gamma;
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

namespace {

double sigma_max(const MatrixXcd& G) {
  return G.size() ? Eigen::JacobiSVD<MatrixXcd>(G).singularValues()(0) : 0.0;
}

// Continuous-time level-set iteration for a stable (A, B, C, D).
HinfNorm hinf_continuous(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, const MatrixXd& D,
                         double tol) {
  const Index n = A.rows(), m = B.cols(), p = C.rows();
  const StateSpace sys(A, B, C, D);
  auto sv = [&](double w) { return sigma_max(sys.evaluate(cd(0.0, w))); };
  HinfNorm out;
  // Initial lower bound: w = 0, w = infinity (D), and the pole with the smallest damping.
  out.norm = sigma_max(D.cast<cd>());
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
    const Eigen::VectorXcd hev = Eigen::EigenSolver<MatrixXd>(H, false).eigenvalues();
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
  const StateSpace g(loop.A_cl(), loop.M1, loop.M2, MatrixXd::Zero(loop.M2.rows(), loop.M1.cols()),
                     loop.sample_time);
  if (!g.is_stable()) return out;
  const HinfNorm h = hinf_norm(g);
  out.radius = h.norm > 0.0 ? 1.0 / h.norm : std::numeric_limits<double>::infinity();
  out.frequency = h.frequency;
  return out;
}

}  // namespace keel
