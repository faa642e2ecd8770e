// Exact stability certificates in GMP rational arithmetic (docs/exact-stability.md): exact
// Hessenberg reduction and characteristic polynomial, Schur-Cohn/Jury and Routh tests, and the
// rigorous Bauer-Fike enclosure with exactly computed residuals and directed rounding.
#include "synthesis/exact_stability.hpp"
#include "base/numbers.hpp"

#include <gmpxx.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "base/error.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Q = mpq_class;

constexpr double kMax = std::numeric_limits<double>::max();

/// Dense row-major matrix of rationals.
class QMatrix {
 public:
  QMatrix(Index rows, Index cols)
      : rows_(rows), cols_(cols), a_(static_cast<std::size_t>(rows * cols)) {}
  Q& operator()(Index i, Index j) { return a_[static_cast<std::size_t>(i * cols_ + j)]; }
  const Q& operator()(Index i, Index j) const {
    return a_[static_cast<std::size_t>(i * cols_ + j)];
  }
  Index rows() const { return rows_; }
  Index cols() const { return cols_; }

 private:
  Index rows_, cols_;
  std::vector<Q> a_;
};

/// The exact rational value of a finite double (mpq_set_d is exact; it would raise SIGFPE on a
/// non-finite one, hence the check).
Q exact(double x) {
  if (!std::isfinite(x)) {
    throw NumericalError("exact_stability: internal error: non-finite double taken as rational");
  }
  Q q;
  mpq_set_d(q.get_mpq_t(), x);
  return q;
}

QMatrix exact(const MatrixXd& A) {
  QMatrix M(A.rows(), A.cols());
  for (Index i = 0; i < A.rows(); ++i)
    for (Index j = 0; j < A.cols(); ++j) M(i, j) = exact(A(i, j));
  return M;
}

int bit_size(const Q& q) {
  return static_cast<int>(mpz_sizeinbase(q.get_num_mpz_t(), 2) +
                          mpz_sizeinbase(q.get_den_mpz_t(), 2));
}

/// floor(log2 |q|) up to one: sizeinbase(num) - sizeinbase(den), q != 0.
long log2_estimate(const Q& q) {
  return static_cast<long>(mpz_sizeinbase(q.get_num_mpz_t(), 2)) -
         static_cast<long>(mpz_sizeinbase(q.get_den_mpz_t(), 2));
}

/// The largest double <= q (-inf when q < -DBL_MAX). The first guess (mpq_get_d, which
/// truncates) is corrected by exact comparisons, so the result does not rely on how the library
/// rounds.
double round_down(const Q& q) {
  const int s = sgn(q);
  if (s == 0) return 0.0;
  const long e = log2_estimate(q);
  if (e > 1026) return s > 0 ? kMax : -kInf;
  if (e < -1080) return s > 0 ? 0.0 : -std::numeric_limits<double>::denorm_min();
  double t = mpq_get_d(q.get_mpq_t());
  if (std::isinf(t)) t = s > 0 ? kMax : -kMax;
  while (exact(t) > q) {
    if (t == -kMax) return -kInf;
    t = std::nextafter(t, -kInf);
  }
  for (;;) {
    const double n = std::nextafter(t, kInf);
    if (std::isinf(n) || exact(n) > q) break;
    t = n;
  }
  return t;
}

/// The smallest double >= q (+inf when q > DBL_MAX).
double round_up(const Q& q) {
  return -round_down(-q);
}

/// The double nearest to q, ties to even (overflow to +-inf as in IEEE 754 round-to-nearest).
double round_nearest(const Q& q) {
  const double lo = round_down(q), hi = round_up(q);
  if (lo == hi) return lo;
  // Values beyond the finite range stand for +-2^1024 in the comparison.
  const auto value = [](double x) {
    if (std::isfinite(x)) return exact(x);
    Q big = 1;
    mpz_mul_2exp(big.get_num_mpz_t(), big.get_num_mpz_t(), 1024);
    return x > 0 ? Q(big) : Q(-big);
  };
  const Q below = q - value(lo), above = value(hi) - q;
  if (below < above) return lo;
  if (above < below) return hi;
  // Tie: the one with an even last mantissa bit (the infinities count as even).
  if (!std::isfinite(lo)) return lo;
  if (!std::isfinite(hi)) return hi;
  return (std::bit_cast<std::uint64_t>(lo) & 1U) == 0 ? lo : hi;
}

/// The smallest double s >= 0 with s^2 >= q (q >= 0): an upper bound on sqrt(q); +inf when
/// sqrt(q) > DBL_MAX. The first guess is sqrt of q scaled by an even power of two into [1/4, 4]
/// (so that it is accurate also for huge or tiny q), then corrected by exact comparisons.
double sqrt_up(const Q& q) {
  if (sgn(q) <= 0) return 0.0;
  const long k = log2_estimate(q) / 2;
  if (k > 1025) return kInf;  // sqrt(q) > 2^(k - 1) > DBL_MAX
  Q scaled = q;
  if (k > 0)
    mpq_div_2exp(scaled.get_mpq_t(), scaled.get_mpq_t(), static_cast<unsigned long>(2 * k));
  if (k < 0)
    mpq_mul_2exp(scaled.get_mpq_t(), scaled.get_mpq_t(), static_cast<unsigned long>(-2 * k));
  double s = std::ldexp(std::sqrt(mpq_get_d(scaled.get_mpq_t())), static_cast<int>(k));
  if (std::isinf(s)) s = kMax;
  const auto square = [](double x) { return Q(exact(x) * exact(x)); };
  while (square(s) < q) {
    if (s == kMax) return kInf;
    s = std::nextafter(s, kInf);
  }
  while (s > 0) {
    const double p = std::nextafter(s, 0.0);
    if (square(p) < q) break;
    s = p;
  }
  return s;
}

// ----- characteristic polynomial ---------------------------------------------------------------

/// Reduces H to upper Hessenberg form in place by exact elementary similarity transformations
/// (Wilkinson 1965, ch. 6): for each column k, a nonzero pivot below the subdiagonal (the one of
/// smallest bit size, to keep the numbers small) is brought to row k+1 by swapping rows and the
/// matching columns, then row j -= m row k+1 and column k+1 += m column j for every j > k+1.
void reduce_to_hessenberg(QMatrix& H) {
  const Index n = H.rows();
  for (Index k = 0; k + 2 < n; ++k) {
    Index pivot = -1;
    int pivot_bits = 0;
    for (Index i = k + 1; i < n; ++i) {
      if (sgn(H(i, k)) == 0) continue;
      const int b = bit_size(H(i, k));
      if (pivot < 0 || b < pivot_bits) pivot = i, pivot_bits = b;
    }
    if (pivot < 0) continue;  // column already reduced
    const Index r = k + 1;
    if (pivot != r) {
      for (Index j = 0; j < n; ++j) std::swap(H(pivot, j), H(r, j));
      for (Index i = 0; i < n; ++i) std::swap(H(i, pivot), H(i, r));
    }
    for (Index j = r + 1; j < n; ++j) {
      if (sgn(H(j, k)) == 0) continue;
      const Q m = H(j, k) / H(r, k);
      // Row j -= m row r (columns < k of both rows are zero already).
      H(j, k) = 0;
      for (Index c = k + 1; c < n; ++c) {
        if (sgn(H(r, c)) != 0) H(j, c) -= m * H(r, c);
      }
      // Column r += m column j (the inverse transformation from the right).
      for (Index i = 0; i < n; ++i) {
        if (sgn(H(i, j)) != 0) H(i, r) += m * H(i, j);
      }
    }
  }
}

/// det(zI - H) of an upper Hessenberg H, highest power first, by the recurrence
///   p_0 = 1,  p_k = (z - h_kk) p_{k-1} - sum_{i<k} h_ik (prod_{j=i+1..k} h_{j,j-1}) p_{i-1}
/// (1-based; expansion of det(zI - H_k) along its last column).
std::vector<Q> hessenberg_characteristic_polynomial(const QMatrix& H) {
  const Index n = H.rows();
  // p[k] holds p_k lowest power first (size k + 1).
  std::vector<std::vector<Q>> p(static_cast<std::size_t>(n + 1));
  p[0] = {Q(1)};
  for (Index k = 1; k <= n; ++k) {
    const std::vector<Q>& prev = p[static_cast<std::size_t>(k - 1)];
    std::vector<Q> cur(static_cast<std::size_t>(k + 1));
    const Q& hkk = H(k - 1, k - 1);
    for (std::size_t d = 0; d < prev.size(); ++d) {
      cur[d + 1] += prev[d];
      cur[d] -= hkk * prev[d];
    }
    Q t = 1;
    for (Index i = k - 1; i >= 1; --i) {
      t *= H(i, i - 1);  // h_{i+1,i} in 1-based indices
      if (sgn(t) == 0) break;
      const Q& hik = H(i - 1, k - 1);
      if (sgn(hik) == 0) continue;
      const Q f = hik * t;
      const std::vector<Q>& pi = p[static_cast<std::size_t>(i - 1)];
      for (std::size_t d = 0; d < pi.size(); ++d) cur[d] -= f * pi[d];
    }
    p[static_cast<std::size_t>(k)] = std::move(cur);
  }
  std::vector<Q> c(p[static_cast<std::size_t>(n)].rbegin(), p[static_cast<std::size_t>(n)].rend());
  return c;
}

std::vector<Q> characteristic_polynomial(QMatrix A) {
  reduce_to_hessenberg(A);
  return hessenberg_characteristic_polynomial(A);
}

// ----- root location ---------------------------------------------------------------------------

/// Schur-Cohn/Jury recursion on c (highest power first, c[0] != 0): all roots in |z| < 1 iff at
/// every step |a_0| < |a_n| for p_k and p_{k-1}(z) = (a_n p_k(z) - a_0 p_k^*(z)) / z, with
/// p^*(z) = z^n p(1/z) (real coefficients). p_{k-1} is made monic to keep the numbers small.
bool schur_cohn(const std::vector<Q>& c) {
  std::vector<Q> a(c.rbegin(), c.rend());  // lowest power first
  while (a.size() > 1) {
    const std::size_t n = a.size() - 1;
    if (abs(a[0]) >= abs(a[n])) return false;
    std::vector<Q> b(n);
    for (std::size_t i = 1; i <= n; ++i) b[i - 1] = a[n] * a[i] - a[0] * a[n - i];
    const Q lead = b[n - 1];  // a_n^2 - a_0^2 > 0
    for (Q& x : b) x /= lead;
    a = std::move(b);
  }
  return true;
}

/// Routh array on c (highest power first, c[0] != 0): all roots in Re s < 0 iff the n + 1 entries
/// of the first column (c normalized to c[0] = 1) are all positive; a zero entry means a root on
/// the imaginary axis or a sign change, hence not stable.
bool routh_hurwitz(const std::vector<Q>& c_in) {
  const std::size_t n = c_in.size() - 1;
  if (n == 0) return true;
  std::vector<Q> c(c_in);
  for (std::size_t i = 1; i <= n; ++i) c[i] /= c_in[0];
  c[0] = 1;
  const std::size_t width = n / 2 + 2;
  std::vector<Q> prev(width), cur(width);
  for (std::size_t i = 0; 2 * i <= n; ++i) prev[i] = c[2 * i];
  for (std::size_t i = 0; 2 * i + 1 <= n; ++i) cur[i] = c[2 * i + 1];
  for (std::size_t row = 1; row <= n; ++row) {
    if (sgn(cur[0]) <= 0) return false;
    if (row == n) break;
    std::vector<Q> next(width);
    const Q ratio = prev[0] / cur[0];
    for (std::size_t i = 0; i + 1 < width; ++i) next[i] = prev[i + 1] - ratio * cur[i + 1];
    prev = std::move(cur);
    cur = std::move(next);
  }
  return true;
}

// ----- validation ------------------------------------------------------------------------------

void require_finite(const MatrixXd& M, const std::string& where, const std::string& name) {
  for (Index j = 0; j < M.cols(); ++j)
    for (Index i = 0; i < M.rows(); ++i)
      if (!std::isfinite(M(i, j))) {
        throw InvalidArgument(where + ": " + name + "(" + std::to_string(i) + ", " +
                              std::to_string(j) + ") is not finite");
      }
}

void validate_matrix(const MatrixXd& A, const std::string& where) {
  if (A.rows() != A.cols()) {
    throw InvalidArgument(where + ": A is " + std::to_string(A.rows()) + "x" +
                          std::to_string(A.cols()) + ", expected a square matrix");
  }
  require_finite(A, where, "A");
}

void validate_sample_time(double h, const std::string& where) {
  if (!std::isfinite(h) || h < 0) {
    throw InvalidArgument(where + ": sample_time is " + std::to_string(h) +
                          ", expected finite and >= 0");
  }
}

std::vector<Q> polynomial_from_doubles(const std::vector<double>& c, const std::string& where) {
  if (c.empty()) throw InvalidArgument(where + ": coefficients is empty");
  for (std::size_t i = 0; i < c.size(); ++i)
    if (!std::isfinite(c[i])) {
      throw InvalidArgument(where + ": coefficients[" + std::to_string(i) + "] is not finite");
    }
  if (c[0] == 0.0) throw InvalidArgument(where + ": coefficients[0] (leading) is zero");
  std::vector<Q> q;
  q.reserve(c.size());
  for (double x : c) q.push_back(exact(x));
  return q;
}

// ----- rigorous floating-point enclosure -------------------------------------------------------

struct CQ {
  Q re, im;
};

/// Fills the floating-point fields of cert (fp_distance, eigenvalue_error_bound,
/// margin_lower_bound, floating_point_decides); A_exact is the matrix certified, A_double the
/// double matrix given to the eigensolver. Returns +1 when the bound proves stability, -1 when it
/// proves instability, 0 when it does not decide.
int floating_point_enclosure(const QMatrix& A_exact, const MatrixXd& A_double, bool discrete,
                             StabilityCertificate& cert) {
  const Index n = A_exact.rows();
  cert.fp_distance = kInf;
  cert.eigenvalue_error_bound = kInf;
  cert.margin_lower_bound = -kInf;
  cert.floating_point_decides = false;
  if (n == 0) {
    cert.eigenvalue_error_bound = 0.0;
    cert.margin_lower_bound = kInf;
    cert.floating_point_decides = true;
    return 1;
  }
  Eigen::EigenSolver<MatrixXd> es(A_double, true);
  if (es.info() != Eigen::Success) {
    cert.fp_distance = std::numeric_limits<double>::quiet_NaN();
    return 0;
  }
  const Eigen::VectorXcd lambda = es.eigenvalues();
  const Eigen::MatrixXcd V = es.eigenvectors();
  for (Index k = 0; k < n; ++k) {
    const double d = discrete ? 1.0 - std::abs(lambda[k]) : -lambda[k].real();
    cert.fp_distance = std::min(cert.fp_distance, d);
  }
  if (!lambda.allFinite() || !V.allFinite()) return 0;

  std::vector<CQ> lam(static_cast<std::size_t>(n));
  for (Index k = 0; k < n; ++k) lam[k] = {exact(lambda[k].real()), exact(lambda[k].imag())};
  std::vector<CQ> v(static_cast<std::size_t>(n * n));  // row-major V
  const auto Vq = [&](Index i, Index j) -> CQ& { return v[static_cast<std::size_t>(i * n + j)]; };
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) Vq(i, j) = {exact(V(i, j).real()), exact(V(i, j).imag())};

  // ||R||_F^2 with R = A V - V Lambda, exactly.
  Q r2 = 0;
  for (Index k = 0; k < n; ++k) {
    const bool real_column = sgn(lam[k].im) == 0 && V.col(k).imag().isZero(0.0);
    for (Index i = 0; i < n; ++i) {
      Q re = 0, im = 0;
      for (Index j = 0; j < n; ++j) {
        const Q& a = A_exact(i, j);
        if (sgn(a) == 0) continue;
        re += a * Vq(j, k).re;
        if (!real_column) im += a * Vq(j, k).im;
      }
      re -= Vq(i, k).re * lam[k].re - Vq(i, k).im * lam[k].im;
      if (!real_column) im -= Vq(i, k).re * lam[k].im + Vq(i, k).im * lam[k].re;
      r2 += re * re + im * im;
    }
  }

  // ||V^-1||_2 <= ||X||_F / (1 - ||I - X V||_F) for the computed inverse X, when the latter < 1.
  const Eigen::MatrixXcd X = V.inverse();
  if (!X.allFinite()) return 0;
  std::vector<CQ> x(static_cast<std::size_t>(n * n));
  const auto Xq = [&](Index i, Index j) -> CQ& { return x[static_cast<std::size_t>(i * n + j)]; };
  Q x2 = 0;
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) {
      Xq(i, j) = {exact(X(i, j).real()), exact(X(i, j).imag())};
      x2 += Xq(i, j).re * Xq(i, j).re + Xq(i, j).im * Xq(i, j).im;
    }
  Q e2 = 0;
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) {
      Q re = i == j ? 1 : 0, im = 0;
      for (Index l = 0; l < n; ++l) {
        const CQ& a = Xq(i, l);
        const CQ& b = Vq(l, j);
        re -= a.re * b.re - a.im * b.im;
        im -= a.re * b.im + a.im * b.re;
      }
      e2 += re * re + im * im;
    }
  const double delta = sqrt_up(e2);
  if (!(delta < 1.0)) return 0;
  const double x_norm = sqrt_up(x2), r_norm = sqrt_up(r2);
  if (std::isinf(x_norm) || std::isinf(r_norm)) return 0;
  const double v_inv_norm = round_up(Q(exact(x_norm) / (Q(1) - exact(delta))));
  if (std::isinf(v_inv_norm)) return 0;
  const double r = round_up(Q(exact(v_inv_norm) * exact(r_norm)));
  cert.eigenvalue_error_bound = r;
  if (std::isinf(r)) return 0;
  const Q rq = exact(r);

  // Certified lower bound on d at each computed eigenvalue, and the disc test for instability.
  Q low_min;
  std::vector<bool> unstable_disc(static_cast<std::size_t>(n));
  for (Index k = 0; k < n; ++k) {
    Q low;
    if (discrete) {
      const Q mod2 = lam[k].re * lam[k].re + lam[k].im * lam[k].im;
      const double modulus = sqrt_up(mod2);
      if (std::isfinite(modulus)) {
        low = Q(1) - exact(modulus);
      } else {  // |lambda| < 2^1025 for a finite lambda
        low = 1;
        mpq_mul_2exp(low.get_mpq_t(), low.get_mpq_t(), 1025);
        low = Q(1) - low;
      }
      // The disc |z - lambda| <= r lies outside the closed unit disc iff |lambda| > 1 + r.
      const Q one_r = Q(1) + rq;
      unstable_disc[static_cast<std::size_t>(k)] = mod2 > Q(one_r * one_r);
    } else {
      low = -lam[k].re;
      unstable_disc[static_cast<std::size_t>(k)] = lam[k].re > rq;
    }
    if (k == 0 || low < low_min) low_min = low;
  }
  cert.margin_lower_bound = round_down(Q(low_min - rq));
  if (cert.margin_lower_bound > 0) {
    cert.floating_point_decides = true;
    return 1;
  }
  // Connected components of the union of the discs (|lambda_i - lambda_j| <= 2r, exactly). By
  // continuity of the eigenvalues of Lambda + t V^-1 R, t in [0, 1], a component holding m
  // centres holds m exact eigenvalues.
  std::vector<Index> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), Index{0});
  const auto find = [&](Index i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  const Q four_r2 = 4 * rq * rq;
  for (Index i = 0; i < n; ++i)
    for (Index j = i + 1; j < n; ++j) {
      const Q dr = lam[i].re - lam[j].re, di = lam[i].im - lam[j].im;
      if (Q(dr * dr + di * di) <= four_r2) parent[find(i)] = find(j);
    }
  std::vector<bool> component_unstable(static_cast<std::size_t>(n), true);
  for (Index k = 0; k < n; ++k)
    if (!unstable_disc[static_cast<std::size_t>(k)]) component_unstable[find(k)] = false;
  for (Index k = 0; k < n; ++k)
    if (find(k) == k && component_unstable[k]) {
      cert.floating_point_decides = true;
      return -1;
    }
  return 0;
}

StabilityCertificate certify(const QMatrix& A_exact, const MatrixXd& A_double, double h,
                             std::chrono::steady_clock::time_point start) {
  StabilityCertificate cert;
  const bool discrete = h > 0;
  cert.method = discrete ? "Schur-Cohn/Jury" : "Routh-Hurwitz";
  cert.degree = static_cast<int>(A_exact.rows());
  const std::vector<Q> c = characteristic_polynomial(A_exact);
  cert.characteristic_polynomial.reserve(c.size());
  for (const Q& q : c) {
    cert.characteristic_polynomial.push_back(round_nearest(q));
    cert.max_coefficient_bits = std::max(cert.max_coefficient_bits, bit_size(q));
  }
  cert.stable = discrete ? schur_cohn(c) : routh_hurwitz(c);
  const int fp = floating_point_enclosure(A_exact, A_double, discrete, cert);
  if ((fp > 0 && !cert.stable) || (fp < 0 && cert.stable)) {
    throw NumericalError(std::string("certify_stability: internal inconsistency: the exact ") +
                         cert.method + " test says " + (cert.stable ? "stable" : "not stable") +
                         " but the rigorous eigenvalue enclosure proves the opposite");
  }
  cert.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return cert;
}

}  // namespace

StabilityCertificate certify_stability(const MatrixXd& A, double sample_time) {
  const auto start = std::chrono::steady_clock::now();
  validate_matrix(A, "certify_stability");
  validate_sample_time(sample_time, "certify_stability");
  return certify(exact(A), A, sample_time, start);
}

namespace {

// A_cl = M0 + M1 (X M2), exactly, after checking the loop's shapes and entries.
QMatrix exact_closed_loop_matrix(const ClosedLoop& loop, const std::string& where) {
  const Index n = loop.M0.rows();
  const auto shape = [](const MatrixXd& M) {
    return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
  };
  if (loop.M0.cols() != n)
    throw InvalidArgument(where + ": M0 is " + shape(loop.M0) + ", expected square");
  if (loop.M1.rows() != n) {
    throw InvalidArgument(where + ": M1 is " + shape(loop.M1) + ", expected " + std::to_string(n) +
                          " rows (rows of M0)");
  }
  if (loop.X.rows() != loop.M1.cols()) {
    throw InvalidArgument(where + ": X is " + shape(loop.X) + ", expected " +
                          std::to_string(loop.M1.cols()) + " rows (columns of M1)");
  }
  if (loop.M2.rows() != loop.X.cols() || loop.M2.cols() != n) {
    throw InvalidArgument(where + ": M2 is " + shape(loop.M2) + ", expected " +
                          std::to_string(loop.X.cols()) + "x" + std::to_string(n) +
                          " (columns of X x rows of M0)");
  }
  require_finite(loop.M0, where, "M0");
  require_finite(loop.M1, where, "M1");
  require_finite(loop.X, where, "X");
  require_finite(loop.M2, where, "M2");
  validate_sample_time(loop.sample_time, where);

  const Index q = loop.X.rows();
  QMatrix XM2(q, n);
  for (Index i = 0; i < q; ++i)
    for (Index l = 0; l < loop.X.cols(); ++l) {
      if (loop.X(i, l) == 0.0) continue;
      const Q xil = exact(loop.X(i, l));
      for (Index j = 0; j < n; ++j)
        if (loop.M2(l, j) != 0.0) XM2(i, j) += xil * exact(loop.M2(l, j));
    }
  QMatrix A = exact(loop.M0);
  for (Index i = 0; i < n; ++i)
    for (Index l = 0; l < q; ++l) {
      if (loop.M1(i, l) == 0.0) continue;
      const Q m = exact(loop.M1(i, l));
      for (Index j = 0; j < n; ++j)
        if (sgn(XM2(l, j)) != 0) A(i, j) += m * XM2(l, j);
    }
  return A;
}

bool exact_test(const QMatrix& A, double h) {
  const std::vector<Q> c = characteristic_polynomial(A);
  return h > 0.0 ? schur_cohn(c) : routh_hurwitz(c);
}

}  // namespace

StabilityCertificate certify_closed_loop(const ClosedLoop& loop) {
  const auto start = std::chrono::steady_clock::now();
  return certify(exact_closed_loop_matrix(loop, "certify_closed_loop"), loop.A_cl(),
                 loop.sample_time, start);
}

bool exactly_stable(const Eigen::MatrixXd& A, double sample_time) {
  validate_matrix(A, "exactly_stable");
  validate_sample_time(sample_time, "exactly_stable");
  return exact_test(exact(A), sample_time);
}

bool exactly_stable(const ClosedLoop& loop) {
  return exact_test(exact_closed_loop_matrix(loop, "exactly_stable"), loop.sample_time);
}

std::vector<std::string> exact_characteristic_polynomial(const MatrixXd& A) {
  validate_matrix(A, "exact_characteristic_polynomial");
  std::vector<std::string> out;
  for (const Q& q : characteristic_polynomial(exact(A))) out.push_back(q.get_str());
  return out;
}

bool routh_hurwitz_stable(const std::vector<double>& coefficients) {
  return routh_hurwitz(polynomial_from_doubles(coefficients, "routh_hurwitz_stable"));
}

bool schur_cohn_stable(const std::vector<double>& coefficients) {
  return schur_cohn(polynomial_from_doubles(coefficients, "schur_cohn_stable"));
}

}  // namespace keel
