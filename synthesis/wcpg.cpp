#include "synthesis/wcpg.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "base/error.hpp"

namespace keel {

namespace wcpg_detail {

constexpr double kWcpgInf = std::numeric_limits<double>::infinity();
constexpr double kUnit = 0x1p-53;   // unit roundoff of binary64, round to nearest
constexpr double kEta = 0x1p-1074;  // smallest subnormal (underflow term)

// Outward rounding without changing the rounding mode: for any operation computed in round to
// nearest, the exact result lies within one ulp of the computed one, so one nextafter step
// outward encloses it (also for subnormal results).
double up(double v) {
  return std::nextafter(v, kWcpgInf);
}
double dn(double v) {
  return std::nextafter(v, -kWcpgInf);
}
double add_up(double a, double b) {
  return b == 0.0 ? a : (a == 0.0 ? b : up(a + b));  // adding 0 is exact
}
double add_dn(double a, double b) {
  return b == 0.0 ? a : (a == 0.0 ? b : dn(a + b));
}
double mul_up(double a, double b) {  // a, b >= 0
  return up(a * b);
}
double div_up(double a, double b) {  // a >= 0, b > 0
  return up(a / b);
}
// Upper bound of |re + i im|.
double mag_up(double re, double im) {
  if (im == 0.0) return std::abs(re);
  return up(
      std::sqrt(add_up(mul_up(std::abs(re), std::abs(re)), mul_up(std::abs(im), std::abs(im)))));
}
// gamma_n = n u / (1 - n u), rounded up (Higham, Accuracy and Stability, Lemma 3.1).
double gamma_up(long n) {
  const double nu = static_cast<double>(n) * kUnit;  // exact for n < 2^53
  return div_up(nu, dn(1.0 - nu));
}

// A complex matrix with an entrywise disc radius: the exact matrix M satisfies
// |M_ij - (re_ij + i im_ij)| <= rad_ij.
struct CIMat {
  Eigen::MatrixXd re, im, rad;
  Eigen::Index rows() const { return re.rows(); }
  Eigen::Index cols() const { return re.cols(); }
  static CIMat point(const Eigen::MatrixXd& m) {
    return {m, Eigen::MatrixXd::Zero(m.rows(), m.cols()),
            Eigen::MatrixXd::Zero(m.rows(), m.cols())};
  }
  static CIMat point(const Eigen::MatrixXcd& m) {
    return {m.real(), m.imag(), Eigen::MatrixXd::Zero(m.rows(), m.cols())};
  }
};

// Entrywise upper bounds of |center| (modulus) and of |re| + |im|.
void magnitudes(const CIMat& a, Eigen::MatrixXd& mag, Eigen::MatrixXd& l1) {
  mag.resize(a.rows(), a.cols());
  l1.resize(a.rows(), a.cols());
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      mag(i, j) = mag_up(a.re(i, j), a.im(i, j));
      l1(i, j) = a.im(i, j) == 0.0 ? std::abs(a.re(i, j))
                                   : add_up(std::abs(a.re(i, j)), std::abs(a.im(i, j)));
    }
  }
}

// Enclosure of the product of two enclosed matrices. The center is the plain floating-point
// product (each of its real and imaginary parts a recursive sum of 2k products, so its error is
// at most gamma_2k sum |a||b| + 2k eta per part, Higham (3.5) with underflow); the radius adds
// the propagation |a| rb + ra |b| + ra rb, all rounded up.
struct Multiplier {
  const CIMat& a;
  Eigen::MatrixXd amag, al1;
  double g;
  double tiny;
  explicit Multiplier(const CIMat& a_) : a(a_) {
    magnitudes(a, amag, al1);
    g = gamma_up(2 * std::max<Eigen::Index>(a.cols(), 1));
    tiny = static_cast<double>(8 * std::max<Eigen::Index>(a.cols(), 1)) * kEta;
  }
  CIMat times(const CIMat& b) const {
    const Eigen::Index n = a.rows(), k = a.cols(), m = b.cols();
    Eigen::MatrixXd bmag, bl1;
    magnitudes(b, bmag, bl1);
    const bool a_point = (a.rad.array() == 0.0).all();
    const bool b_real = (b.im.array() == 0.0).all(), a_real = (a.im.array() == 0.0).all();
    CIMat c{Eigen::MatrixXd(n, m), Eigen::MatrixXd(n, m), Eigen::MatrixXd(n, m)};
    for (Eigen::Index j = 0; j < m; ++j) {
      for (Eigen::Index i = 0; i < n; ++i) {
        double re = 0.0, im = 0.0, s1 = 0.0, prop = 0.0;
        for (Eigen::Index l = 0; l < k; ++l) {
          const double ar = a.re(i, l), ai = a.im(i, l), br = b.re(l, j), bi = b.im(l, j);
          if (a_real && b_real) {
            re += ar * br;
          } else {
            re += ar * br;
            re -= ai * bi;
            im += ar * bi;
            im += ai * br;
          }
          if (al1(i, l) != 0.0 && bl1(l, j) != 0.0) s1 = add_up(s1, mul_up(al1(i, l), bl1(l, j)));
          const double rb = b.rad(l, j);
          if (rb != 0.0) prop = add_up(prop, mul_up(amag(i, l), rb));
          if (!a_point && a.rad(i, l) != 0.0) {
            prop = add_up(prop, mul_up(a.rad(i, l), add_up(bmag(l, j), rb)));
          }
        }
        c.re(i, j) = re;
        c.im(i, j) = im;
        c.rad(i, j) = add_up(prop, add_up(mul_up(g, s1), tiny));
      }
    }
    return c;
  }
};

// Max row sum of entrywise upper bounds (the infinity norm, rounded up).
double inf_norm_up(const Eigen::MatrixXd& nonneg) {
  double best = 0.0;
  for (Eigen::Index i = 0; i < nonneg.rows(); ++i) {
    double s = 0.0;
    for (Eigen::Index j = 0; j < nonneg.cols(); ++j) s = add_up(s, nonneg(i, j));
    best = std::max(best, s);
  }
  return best;
}

// A system in an enclosed basis: the exact matrices A~ = V^-1 A V, B~ = V^-1 B, C~ = C V lie in
// the enclosures, and C~ A~^k B~ = C A^k B exactly.
struct Basis {
  CIMat A, B, C;
  std::string name;
};

// The basis V with X ~ V^-1, verified: ||I - X V||_inf < 1/2 (enclosed) proves V invertible
// and bounds every entry of V^-1 - X; then A~ = V^-1 A V, B~ = V^-1 B, C~ = C V are enclosed.
bool verified_basis(const StateSpace& sys, const Eigen::MatrixXcd& V, const Eigen::MatrixXcd& X,
                    const char* name, Basis& out, std::string& why) {
  const Eigen::Index n = sys.order();
  if (!V.allFinite() || !X.allFinite()) {
    why = "the basis matrix is singular";
    return false;
  }
  const CIMat Vp = CIMat::point(V), Xp = CIMat::point(X);
  const CIMat XV = Multiplier(Xp).times(Vp);
  Eigen::MatrixXd Rmag(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      const double d = (i == j ? 1.0 : 0.0) - XV.re(i, j);  // error <= u |d| <= ulp(|d|)
      Rmag(i, j) = add_up(mag_up(up(std::abs(d)), XV.im(i, j)), XV.rad(i, j));
    }
  }
  const double r = inf_norm_up(Rmag);
  if (!(r < 0.5)) {
    std::ostringstream os;
    os << "the basis could not be verified (||I - X V|| <= " << r << ")";
    why = os.str();
    return false;
  }
  Eigen::MatrixXd Xmag, Xl1;
  magnitudes(Xp, Xmag, Xl1);
  // V^-1 - X = (I - R)^-1 R X, so ||V^-1 - X||_inf <= ||R|| ||X|| / (1 - ||R||), which bounds
  // every entry.
  const double delta = div_up(mul_up(r, inf_norm_up(Xmag)), dn(1.0 - r));
  CIMat Vinv = Xp;
  Vinv.rad.setConstant(delta);
  const CIMat Ap = CIMat::point(sys.A());
  const Multiplier vinv(Vinv);
  out.A = vinv.times(Multiplier(Ap).times(Vp));
  out.B = vinv.times(CIMat::point(sys.B()));
  out.C = Multiplier(CIMat::point(sys.C())).times(Vp);
  out.name = name;
  return true;
}

// Complex eigenvectors: A~ nearly diagonal (the best tail for a well-conditioned basis).
bool eigen_basis(const StateSpace& sys, Basis& out, std::string& why) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(sys.A());
  if (es.info() != Eigen::Success) {
    why = "the eigendecomposition of A failed";
    return false;
  }
  const Eigen::MatrixXcd V = es.eigenvectors();
  const Eigen::MatrixXcd X = Eigen::PartialPivLU<Eigen::MatrixXcd>(V).inverse();
  return verified_basis(sys, V, X, "eigenvectors", out, why);
}

// Complex Schur vectors: A = U T U^*, U unitary (X = U^*), T upper triangular. |T| is
// triangular, so its spectral radius is max |eigenvalue| < 1 even when A is defective.
bool schur_basis(const StateSpace& sys, Basis& out, std::string& why) {
  Eigen::ComplexSchur<Eigen::MatrixXcd> cs(sys.A().cast<std::complex<double>>());
  if (cs.info() != Eigen::Success) {
    why = "the complex Schur decomposition of A failed";
    return false;
  }
  const Eigen::MatrixXcd U = cs.matrixU();
  return verified_basis(sys, U, U.adjoint(), "schur", out, why);
}

Basis original_basis(const StateSpace& sys) {
  return {CIMat::point(sys.A()), CIMat::point(sys.B()), CIMat::point(sys.C()), "original"};
}

// G = |A~| (upper bounds); finds w > 0 and theta < 1 with G w <= theta w (rigorously).
bool contraction(const CIMat& A, Eigen::MatrixXd& G, Eigen::VectorXd& w, double& theta,
                 std::string& why) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXd mag, l1;
  magnitudes(A, mag, l1);
  G.resize(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) G(i, j) = add_up(mag(i, j), A.rad(i, j));
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(G, false).eigenvalues();
  double rho = 0.0;
  for (Eigen::Index i = 0; i < ev.size(); ++i) rho = std::max(rho, std::abs(ev[i]));
  if (!(rho < 1.0)) {
    std::ostringstream os;
    os << "the entrywise magnitude of A in this basis has spectral radius " << rho << " >= 1";
    why = os.str();
    return false;
  }
  const double sigma = rho + 0.5 * (1.0 - rho);
  const Eigen::MatrixXd M = sigma * Eigen::MatrixXd::Identity(n, n) - G;
  w = M.fullPivLu().solve(Eigen::VectorXd::Ones(n));
  if (!w.allFinite() || !(w.array() > 0.0).all()) {
    why = "no positive vector w with G w < w was found";
    return false;
  }
  theta = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double s = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) s = add_up(s, mul_up(G(i, j), w[j]));
    theta = std::max(theta, div_up(s, w[i]));
  }
  if (!(theta < 1.0)) {
    std::ostringstream os;
    os << "the contraction check G w <= theta w gave theta = " << theta << " >= 1";
    why = os.str();
    return false;
  }
  return true;
}

bool converged(const Eigen::MatrixXd& lo, const Eigen::MatrixXd& hi, const WcpgOptions& o,
               double& worst) {
  worst = 0.0;
  const double big = lo.size() ? lo.maxCoeff() : 0.0;
  bool ok = true;
  for (Eigen::Index i = 0; i < lo.size(); ++i) {
    const double width = hi.data()[i] - lo.data()[i];
    if (!o.relative) {
      worst = std::max(worst, width);
      ok = ok && width <= o.epsilon;
      continue;
    }
    const double rel = lo.data()[i] > 0.0 ? width / lo.data()[i] : kWcpgInf;
    const bool negligible = hi.data()[i] <= o.epsilon * big;
    if (!negligible) worst = std::max(worst, rel);
    ok = ok && (rel <= o.epsilon || negligible);
  }
  return ok;
}

// True when some entry can no longer meet the goal (sets `entry`, column-major index).
bool floor_reached(const Eigen::MatrixXd& lo, const Eigen::MatrixXd& hi,
                   const Eigen::MatrixXd& upper, const WcpgOptions& o, Eigen::Index& entry) {
  const double big = upper.size() ? upper.maxCoeff() : 0.0;
  for (Eigen::Index i = 0; i < lo.size(); ++i) {
    const double width = hi.data()[i] - lo.data()[i];
    const bool hopeless =
        o.relative ? width > o.epsilon * upper.data()[i] && hi.data()[i] > o.epsilon * big
                   : width > o.epsilon;
    if (hopeless) {
      entry = i;
      return true;
    }
  }
  return false;
}

}  // namespace wcpg_detail

WcpgResult wcpg(const StateSpace& sys, const WcpgOptions& o) {
  using namespace wcpg_detail;
  if (!sys.is_discrete()) throw InvalidArgument("wcpg: system: expected a discrete system (h > 0)");
  if (!(o.epsilon > 0.0) || !std::isfinite(o.epsilon)) {
    throw InvalidArgument("wcpg: epsilon must be positive and finite");
  }
  if (o.max_terms < 1) throw InvalidArgument("wcpg: max_terms must be >= 1");
  const Eigen::Index n = sys.order(), m = sys.inputs(), p = sys.outputs();
  WcpgResult res;
  const Eigen::MatrixXd absD = sys.D().cwiseAbs();
  res.lower = absD;
  res.upper = Eigen::MatrixXd::Constant(p, m, kWcpgInf);
  if (n == 0) {
    res.upper = absD;
    res.status = WcpgStatus::Established;
    res.basis = "original";
    return res;
  }
  const Eigen::VectorXcd ev = sys.poles();
  for (Eigen::Index i = 0; i < ev.size(); ++i)
    res.spectral_radius = std::max(res.spectral_radius, std::abs(ev[i]));
  if (!(res.spectral_radius < 1.0)) {
    std::ostringstream os;
    os << "undefined: A is not Schur stable (spectral radius " << res.spectral_radius
       << " >= 1), the worst-case peak gain of this realization is infinite or undefined";
    res.reason = os.str();
    res.status = WcpgStatus::Undefined;
    return res;
  }
  // Of the bases whose |A~| contracts, the one expected to give the narrowest enclosure.
  Basis basis;
  Eigen::MatrixXd G;
  Eigen::VectorXd w;
  double theta = kWcpgInf, best_score = kWcpgInf;
  std::string why_all;
  for (int which = 0; which < 3; ++which) {
    Basis b;
    std::string why;
    bool ok = true;
    if (which == 0) ok = eigen_basis(sys, b, why);
    if (which == 1) ok = schur_basis(sys, b, why);
    if (which == 2) b = original_basis(sys);
    Eigen::MatrixXd Gb;
    Eigen::VectorXd wb;
    double tb = 0.0;
    ok = ok && contraction(b.A, Gb, wb, tb, why);
    if (!ok) {
      why_all += (why_all.empty() ? "" : "; ") +
                 std::string(which == 0   ? "eigenvector basis: "
                             : which == 1 ? "Schur basis: "
                                          : "original basis: ") +
                 why;
      continue;
    }
    // Heuristic score (not part of the guarantee): the radius the iteration adds per step
    // (the enclosure radius of A~ plus its rounding), amplified by the condition of w and twice
    // by 1 / (1 - theta) (propagation, then summation).
    const double per_step =
        b.A.rad.maxCoeff() + 4.0 * static_cast<double>(n) * kUnit * Gb.maxCoeff();
    const double score = per_step * (wb.maxCoeff() / wb.minCoeff()) / ((1.0 - tb) * (1.0 - tb));
    if (score < best_score) {
      best_score = score;
      basis = std::move(b);
      G = std::move(Gb);
      w = std::move(wb);
      theta = tb;
    }
  }
  if (!(theta < 1.0)) {
    const std::string hint =
        res.spectral_radius > 1.0 - 1e-6
            ? " (the spectral radius is within 1e-6 of 1: A may be marginally stable)"
            : "";
    res.status = WcpgStatus::NotEstablished;
    res.reason = "not established" + hint + ": " + why_all;
    return res;
  }
  res.basis = basis.name;
  res.contraction = theta;
  const double one_minus_theta = dn(1.0 - theta);
  // |C~| w, rounded up (the tail's row factor).
  Eigen::MatrixXd cmag, cl1;
  magnitudes(basis.C, cmag, cl1);
  Eigen::VectorXd cw(p);
  for (Eigen::Index i = 0; i < p; ++i) {
    double s = 0.0;
    for (Eigen::Index l = 0; l < n; ++l)
      s = add_up(s, mul_up(add_up(cmag(i, l), basis.C.rad(i, l)), w[l]));
    cw[i] = s;
  }
  const Multiplier stepA(basis.A), outC(basis.C);
  Eigen::MatrixXd lo = Eigen::MatrixXd::Zero(p, m), hi = Eigen::MatrixXd::Zero(p, m);
  Eigen::MatrixXd lower(p, m), upper(p, m);
  CIMat Z = basis.B;
  double worst = kWcpgInf;
  long k = 0;
  const long check_every = 8;
  Eigen::Index floor_entry = -1;
  while (true) {
    const CIMat T = outC.times(Z);  // encloses C A^k B (real)
    for (Eigen::Index j = 0; j < m; ++j) {
      for (Eigen::Index i = 0; i < p; ++i) {
        const double c = std::abs(T.re(i, j)), r = T.rad(i, j);
        lo(i, j) = add_dn(lo(i, j), std::max(0.0, dn(c - r)));
        hi(i, j) = add_up(hi(i, j), add_up(c, r));
      }
    }
    Z = stepA.times(Z);
    ++k;
    if (k % check_every != 0 && k < o.max_terms) continue;
    // Tail: sum_{k' >= k} |C~ A~^(k'-k) Z_k| <= |C~| sum_j G^j |Z_k| <= |C~| w alpha / (1 - theta)
    // with alpha_j = max_l |Z_k|_lj / w_l.
    bool finite = true;
    for (Eigen::Index j = 0; j < m; ++j) {
      double alpha = 0.0;
      for (Eigen::Index l = 0; l < n; ++l) {
        alpha = std::max(alpha, div_up(add_up(mag_up(Z.re(l, j), Z.im(l, j)), Z.rad(l, j)), w[l]));
      }
      for (Eigen::Index i = 0; i < p; ++i) {
        const double tail = div_up(mul_up(cw[i], alpha), one_minus_theta);
        upper(i, j) = add_up(add_up(absD(i, j), hi(i, j)), tail);
        lower(i, j) = add_dn(absD(i, j), lo(i, j));
        finite = finite && std::isfinite(upper(i, j));
      }
    }
    const bool done = finite && converged(lower, upper, o, worst);
    if (done || k >= o.max_terms || !finite) break;
    // hi - lo (the rounding part of the width) never decreases and the final lower end is at
    // most the current upper one: once it exceeds the goal, no N can meet it.
    if (floor_reached(lo, hi, upper, o, floor_entry)) break;
  }
  res.terms = k;
  if (floor_entry >= 0 && !converged(lower, upper, o, worst)) {
    std::ostringstream os;
    os << "not established: after " << k << " terms the rounding errors alone widen entry ("
       << floor_entry % p << ", " << floor_entry / p << ") beyond the request " << o.epsilon
       << (o.relative ? " (relative)" : " (absolute)")
       << "; binary64 is not precise enough for this realization (ill-conditioned basis and "
          "spectral radius near 1)";
    res.reason = os.str();
    res.status = WcpgStatus::NotEstablished;
    res.lower = lower;
    res.upper = upper;
    return res;
  }
  res.lower = lower;
  res.upper = upper;
  if (converged(lower, upper, o, worst)) {
    res.status = WcpgStatus::Established;
  } else {
    std::ostringstream os;
    os << "not established: after " << k << " terms the widest enclosure is " << worst
       << (o.relative ? " (relative)" : " (absolute)") << ", requested " << o.epsilon;
    res.reason = os.str();
    res.status = WcpgStatus::NotEstablished;
  }
  return res;
}

}  // namespace keel

namespace keel {

namespace wcpg_detail {

// The largest F such that bound <= max_value of the format (W bits, F fractional bits); F = W - 1
// for a zero bound. Clamped to the valid range -62..62.
int fractional_bits_for(double bound, int W) {
  if (!(bound > 0.0)) return W - 1;
  const double top = static_cast<double>((std::int64_t{1} << (W - 1)) - 1);
  int e = 0;
  std::frexp(bound, &e);  // bound < 2^e
  int F = std::clamp(W - 1 - e, -62, 62);
  while (F > -62 && std::ldexp(top, -F) < bound) --F;
  while (F < 62 && std::ldexp(top, -(F + 1)) >= bound) ++F;
  return F;
}

// MSB m with |v| <= bound < 2^m (the exponent of frexp); -1000 for a zero bound.
int msb_of(double bound) {
  if (!(bound > 0.0)) return -1000;
  int e = 0;
  std::frexp(bound, &e);
  return e;
}

}  // namespace wcpg_detail

CertifiedFormats certified_signal_formats(const QuantizedRealization& q,
                                          const CertifiedFormatOptions& o) {
  using namespace wcpg_detail;
  const int W = o.word_length;
  if (W < 2 || W > 32) {
    throw InvalidArgument("certified_signal_formats: word_length " + std::to_string(W) +
                          ", expected 2..32");
  }
  if (!(o.y_bound > 0.0) || !std::isfinite(o.y_bound)) {
    throw InvalidArgument("certified_signal_formats: y_bound must be positive and finite");
  }
  if (o.max_iterations < 1) {
    throw InvalidArgument("certified_signal_formats: max_iterations must be >= 1");
  }
  const StateSpace& K = q.values;
  const Eigen::Index n = K.order(), p = K.inputs(), m = K.outputs();
  if (q.A.rows() != n || q.A.cols() != n || q.B.rows() != n || q.B.cols() != p || q.C.rows() != m ||
      q.C.cols() != n || q.D.rows() != m || q.D.cols() != p) {
    throw InvalidArgument("certified_signal_formats: realization: integer and value sizes differ");
  }
  CertifiedFormats out;
  SignalFormats& s = out.signals;
  s.rounding = o.rounding;
  s.accumulator_bits = o.accumulator_bits;
  s.y.word_length = W;
  s.y.fractional_bits =
      o.y_fractional_bits == SignalFormats::kAutomatic
          ? coefficient_format(Eigen::MatrixXd::Constant(1, 1, o.y_bound), W).fractional_bits
          : o.y_fractional_bits;
  validate_format(s.y, "certified_signal_formats: y format");
  const double half = o.rounding == Rounding::Nearest ? 0.5 : 1.0;  // rounding error in LSBs
  const double y_lsb = std::ldexp(1.0, -s.y.fractional_bits);
  const double y_full = std::ldexp(1.0, W - 1 - s.y.fractional_bits);  // |min_integer| * lsb
  out.y_bound_quantized = std::min(add_up(o.y_bound, half * y_lsb), y_full);

  // The system from (yq, ex, eu) to (x, u).
  Eigen::MatrixXd Bb = Eigen::MatrixXd::Zero(n, p + n + m);
  Bb.leftCols(p) = K.B();
  Bb.middleCols(p, n).setIdentity();
  Eigen::MatrixXd Cb(n + m, n);
  Cb.topRows(n).setIdentity();
  Cb.bottomRows(m) = K.C();
  Eigen::MatrixXd Db = Eigen::MatrixXd::Zero(n + m, p + n + m);
  Db.bottomLeftCorner(m, p) = K.D();
  Db.bottomRightCorner(m, m).setIdentity();
  const StateSpace err_sys(K.A(), Bb, Cb, Db, K.sample_time());
  out.wcpg = wcpg(err_sys, o.wcpg);
  if (out.wcpg.status == WcpgStatus::Undefined || !out.wcpg.upper.allFinite()) {
    throw InvalidArgument("certified_signal_formats: realization: WCPG " +
                          (out.wcpg.reason.empty() ? std::string("not finite") : out.wcpg.reason));
  }
  const Eigen::MatrixXd& Wup = out.wcpg.upper;  // guaranteed even when the width goal was missed

  // bound = Wup [Ybar 1_p; ex; eu], rounded up.
  auto bounds = [&](const Eigen::VectorXd& ex, const Eigen::VectorXd& eu) {
    Eigen::VectorXd v(p + n + m);
    v << Eigen::VectorXd::Constant(p, out.y_bound_quantized), ex, eu;
    Eigen::VectorXd b(n + m);
    for (Eigen::Index i = 0; i < n + m; ++i) {
      double acc = 0.0;
      for (Eigen::Index j = 0; j < v.size(); ++j)
        if (Wup(i, j) != 0.0 && v[j] != 0.0) acc = add_up(acc, mul_up(Wup(i, j), v[j]));
      b[i] = acc;
    }
    return b;
  };
  Eigen::VectorXd b = bounds(Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(m));
  std::vector<int> F(static_cast<std::size_t>(n + m));
  for (Eigen::Index i = 0; i < n + m; ++i) F[i] = fractional_bits_for(b[i], W);

  auto row_error = [&](const MatrixXi64& M1, const std::vector<int>& r1, const MatrixXi64& M2,
                       const std::vector<int>& r2, Eigen::Index i, int Facc, int shift, int Fres) {
    double e = 0.0;
    const double acc_lsb = std::ldexp(half, -Facc);
    for (Eigen::Index j = 0; j < M1.cols(); ++j)
      if (M1(i, j) != 0 && r1[j] > 0) e = add_up(e, acc_lsb);
    for (Eigen::Index j = 0; j < M2.cols(); ++j)
      if (M2(i, j) != 0 && r2[j] > 0) e = add_up(e, acc_lsb);
    if (shift > 0) e = add_up(e, std::ldexp(half, -Fres));
    return e;
  };
  FixedPointArithmetic ar;
  Eigen::VectorXd ex(n), eu(m);
  bool fixed_point = false;
  for (int it = 1; it <= o.max_iterations && !fixed_point; ++it) {
    out.iterations = it;
    s.x_each.assign(static_cast<std::size_t>(n), FixedPointFormat{W, 0});
    s.u_each.assign(static_cast<std::size_t>(m), FixedPointFormat{W, 0});
    for (Eigen::Index i = 0; i < n; ++i) s.x_each[i].fractional_bits = F[i];
    for (Eigen::Index i = 0; i < m; ++i) s.u_each[i].fractional_bits = F[n + i];
    s.x = n > 0 ? s.x_each[0] : FixedPointFormat{W, W - 1};
    s.u = m > 0 ? s.u_each[0] : FixedPointFormat{W, W - 1};
    ar = resolve_arithmetic(q, s);
    const auto& cs = ar.column_shift;
    for (Eigen::Index i = 0; i < n; ++i) {
      ex[i] = row_error(q.A, cs[kGroupA], q.B, cs[kGroupB], i, ar.acc_fractional_bits_state,
                        ar.state_shifts[i], F[i]);
    }
    for (Eigen::Index i = 0; i < m; ++i) {
      eu[i] = row_error(q.C, cs[kGroupC], q.D, cs[kGroupD], i, ar.acc_fractional_bits_output,
                        ar.output_shifts[i], F[n + i]);
    }
    b = bounds(ex, eu);
    fixed_point = true;
    for (Eigen::Index i = 0; i < n + m; ++i) {
      const double top = static_cast<double>((std::int64_t{1} << (W - 1)) - 1);
      if (std::ldexp(top, -F[i]) < b[i]) {
        if (F[i] <= -62) {
          throw InvalidArgument("certified_signal_formats: word_length: no format of " +
                                std::to_string(W) + " bits holds signal " + std::to_string(i));
        }
        --F[i];
        fixed_point = false;
      }
    }
  }
  if (!fixed_point) {
    throw InvalidArgument(
        "certified_signal_formats: max_iterations: the MSB/LSB iteration did "
        "not reach a fixed point in " +
        std::to_string(o.max_iterations) + " iterations");
  }
  out.state_bound = b.head(n);
  out.output_bound = b.tail(m);
  out.state_error = ex;
  out.output_error = eu;
  out.state_msb.resize(static_cast<std::size_t>(n));
  out.output_msb.resize(static_cast<std::size_t>(m));
  for (Eigen::Index i = 0; i < n; ++i) out.state_msb[i] = W - 1 - F[i];
  for (Eigen::Index i = 0; i < m; ++i) out.output_msb[i] = W - 1 - F[n + i];
  // Intermediate sums: every rounded term is at most |a| |s| + the rounding of its shift.
  auto acc_msb = [&](const Eigen::MatrixXd& M1, const MatrixXi64& Q1, const std::vector<int>& r1,
                     const Eigen::MatrixXd& M2, const MatrixXi64& Q2, const std::vector<int>& r2,
                     Eigen::Index i, int Facc, const char* what) {
    double sum = 0.0;
    const double acc_lsb = std::ldexp(half, -Facc);
    for (Eigen::Index j = 0; j < M1.cols(); ++j) {
      if (Q1(i, j) == 0) continue;
      sum = add_up(sum, mul_up(std::abs(M1(i, j)), out.state_bound[j]));
      if (r1[j] > 0) sum = add_up(sum, acc_lsb);
    }
    for (Eigen::Index j = 0; j < M2.cols(); ++j) {
      if (Q2(i, j) == 0) continue;
      sum = add_up(sum, mul_up(std::abs(M2(i, j)), out.y_bound_quantized));
      if (r2[j] > 0) sum = add_up(sum, acc_lsb);
    }
    const int msb = msb_of(sum);
    if (msb > o.accumulator_bits - 1 - Facc) {  // excluded by resolve_arithmetic's check
      throw NumericalError(std::string("certified_signal_formats: ") + what +
                           " accumulator bound exceeds the accumulator");
    }
    return msb;
  };
  const auto& cs = ar.column_shift;
  for (Eigen::Index i = 0; i < n; ++i) {
    out.state_accumulator_msb.push_back(acc_msb(K.A(), q.A, cs[kGroupA], K.B(), q.B, cs[kGroupB], i,
                                                ar.acc_fractional_bits_state, "state"));
  }
  for (Eigen::Index i = 0; i < m; ++i) {
    out.output_accumulator_msb.push_back(acc_msb(K.C(), q.C, cs[kGroupC], K.D(), q.D, cs[kGroupD],
                                                 i, ar.acc_fractional_bits_output, "output"));
  }
  return out;
}

}  // namespace keel
