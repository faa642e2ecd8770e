#include "synthesis/finite_precision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "base/error.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/stability_verdict.hpp"

namespace keel {

namespace {

void require_discrete(const StateSpace& sys, const char* what) {
  if (!sys.is_discrete()) {
    throw InvalidArgument(std::string(what).append(": expected a discrete realization (h > 0)"));
  }
}

// Round a finite double that is already scaled by 2^F to an integer-valued double.
double round_scaled(double t, Rounding rounding) {
  const double f = std::floor(t);
  if (rounding == Rounding::Truncate) return f;
  return (t - f >= 0.5) ? f + 1.0 : f;  // t - f is exact for |t| < 2^52
}

MatrixXi64 quantize_matrix(const Eigen::MatrixXd& M, const FixedPointFormat& f, Rounding rounding,
                           int& saturated) {
  MatrixXi64 Q(M.rows(), M.cols());
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    for (Eigen::Index j = 0; j < M.cols(); ++j) {
      const double t = round_scaled(std::ldexp(M(i, j), f.fractional_bits), rounding);
      if (t > static_cast<double>(f.max_integer()) || t < static_cast<double>(f.min_integer())) {
        ++saturated;
      }
      Q(i, j) = quantize_value(M(i, j), f, rounding);
    }
  }
  return Q;
}

Eigen::MatrixXd dequantize(const MatrixXi64& Q, const FixedPointFormat& f) {
  Eigen::MatrixXd M(Q.rows(), Q.cols());
  for (Eigen::Index i = 0; i < Q.rows(); ++i)
    for (Eigen::Index j = 0; j < Q.cols(); ++j)
      M(i, j) = std::ldexp(static_cast<double>(Q(i, j)), -f.fractional_bits);
  return M;
}

// Worst-case |accumulator| of the rows of [M1 M2] applied to signals s1 (format f1[j] for
// column j) and s2 (f2[j]), with products shifted by r1[j], r2[j] (> 0 right, < 0 left), plus
// one unit per term for rounding.
long double worst_case(const MatrixXi64& M1, const std::vector<FixedPointFormat>& f1,
                       const std::vector<int>& r1, const MatrixXi64& M2,
                       const std::vector<FixedPointFormat>& f2, const std::vector<int>& r2) {
  long double worst = 0.0L;
  const Eigen::Index rows = std::max(M1.rows(), M2.rows());
  for (Eigen::Index i = 0; i < rows; ++i) {
    long double sum = 0.0L;
    for (Eigen::Index j = 0; j < M1.cols(); ++j) {
      if (M1(i, j) != 0) {
        const long double s1 = std::ldexp(1.0L, f1[j].word_length - 1);
        sum += std::ldexp(std::abs(static_cast<long double>(M1(i, j))) * s1, -r1[j]) + 1;
      }
    }
    for (Eigen::Index j = 0; j < M2.cols(); ++j) {
      if (M2(i, j) != 0) {
        const long double s2 = std::ldexp(1.0L, f2[j].word_length - 1);
        sum += std::ldexp(std::abs(static_cast<long double>(M2(i, j))) * s2, -r2[j]) + 1;
      }
    }
    worst = std::max(worst, sum);
  }
  return worst;
}

// Product fractional bits F_group + F_signal_j of every column.
std::vector<int> product_bits(int F_group, const std::vector<FixedPointFormat>& f) {
  std::vector<int> P(f.size());
  for (std::size_t j = 0; j < f.size(); ++j) P[j] = F_group + f[j].fractional_bits;
  return P;
}

std::vector<int> shifts(const std::vector<int>& P, int Facc) {
  std::vector<int> r(P.size());
  for (std::size_t j = 0; j < P.size(); ++j) r[j] = P[j] - Facc;
  return r;
}

// Accumulator fractional bits for one equation (rows of [M1 M2], column j of M1 with product
// fractional bits P1[j] and signal format f1[j], likewise M2): returns F_acc and the worst case in
// bits; throws if nothing fits. F_target: the largest fractional bits of the results.
std::pair<int, double> accumulator_bits(const MatrixXi64& M1, const std::vector<int>& P1,
                                        const std::vector<FixedPointFormat>& f1,
                                        const MatrixXi64& M2, const std::vector<int>& P2,
                                        const std::vector<FixedPointFormat>& f2, int F_target,
                                        const SignalFormats& s, const char* what) {
  const long double limit = std::ldexp(1.0L, s.accumulator_bits - 1) - 1.0L;
  auto fits = [&](int Facc, long double& worst) {
    const std::vector<int> r1 = shifts(P1, Facc), r2 = shifts(P2, Facc);
    for (Eigen::Index j = 0; j < M1.cols(); ++j)
      if (r1[j] < -62 && (M1.col(j).array() != 0).any()) return false;
    for (Eigen::Index j = 0; j < M2.cols(); ++j)
      if (r2[j] < -62 && (M2.col(j).array() != 0).any()) return false;
    worst = worst_case(M1, f1, r1, M2, f2, r2);
    return worst <= limit;
  };
  long double worst = 0.0L;
  if (s.accumulator_fractional_bits != SignalFormats::kAutomatic) {
    const int Facc = s.accumulator_fractional_bits;
    if (Facc < F_target) {
      throw InvalidArgument(std::string(what).append(": accumulator fractional bits ") +
                            std::to_string(Facc) + " below the result's " +
                            std::to_string(F_target));
    }
    if (!fits(Facc, worst)) {
      throw InvalidArgument(std::string(what).append(": the worst-case sum does not fit a ") +
                            std::to_string(s.accumulator_bits) + "-bit accumulator with " +
                            std::to_string(Facc) + " fractional bits");
    }
    return {Facc, static_cast<double>(std::log2(std::max(worst, 1.0L)))};
  }
  int Facc = F_target;
  for (Eigen::Index j = 0; j < M1.cols(); ++j)
    if ((M1.col(j).array() != 0).any()) Facc = std::max(Facc, P1[j]);
  for (Eigen::Index j = 0; j < M2.cols(); ++j)
    if ((M2.col(j).array() != 0).any()) Facc = std::max(Facc, P2[j]);
  for (; Facc >= F_target; --Facc) {
    if (fits(Facc, worst)) return {Facc, static_cast<double>(std::log2(std::max(worst, 1.0L)))};
  }
  throw InvalidArgument(std::string(what).append(": the worst-case sum does not fit a ") +
                        std::to_string(s.accumulator_bits) +
                        "-bit accumulator even at the result's fractional bits; use fewer "
                        "integer bits in the signal formats or a wider accumulator");
}

// Exact result s + e rounded to p mantissa bits, where s = fl53(exact) and e the exact error.
double round_exact(double s, double e, int p) {
  const double r = round_mantissa(s, p);
  if (e == 0.0 || r == s || p >= 52) return r;
  // s is a tie at p bits only if it has exactly p + 1 significant bits.
  if (round_mantissa(s, p + 1) != s) return r;
  const double d = s - r;  // +-half ulp, exact
  const double other = s + d;
  if (e > 0.0) return r > s ? r : other;
  return r < s ? r : other;
}

}  // namespace

double FixedPointFormat::resolution() const {
  return std::ldexp(1.0, -fractional_bits);
}
double FixedPointFormat::max_value() const {
  return std::ldexp(static_cast<double>(max_integer()), -fractional_bits);
}

void validate_format(const FixedPointFormat& f, const std::string& what) {
  if (f.word_length < 2 || f.word_length > 32) {
    throw InvalidArgument(what + ": word length " + std::to_string(f.word_length) +
                          ", expected 2..32 bits");
  }
  if (std::abs(f.fractional_bits) > 62) {
    throw InvalidArgument(what + ": fractional bits " + std::to_string(f.fractional_bits) +
                          ", expected -62..62 (the values it holds are too " +
                          (f.fractional_bits < 0 ? "large" : "small") + " for " +
                          std::to_string(f.word_length) + "-bit fixed point)");
  }
}

std::int64_t quantize_value(double v, const FixedPointFormat& f, Rounding rounding) {
  if (!std::isfinite(v)) throw InvalidArgument("quantize_value: non-finite value");
  const double t = round_scaled(std::ldexp(v, f.fractional_bits), rounding);
  if (t >= static_cast<double>(f.max_integer())) return f.max_integer();
  if (t <= static_cast<double>(f.min_integer())) return f.min_integer();
  return static_cast<std::int64_t>(t);
}

FixedPointFormat coefficient_format(const Eigen::Ref<const Eigen::MatrixXd>& group,
                                    int word_length) {
  FixedPointFormat f{word_length, word_length - 1};
  validate_format(f, "coefficient_format");
  if (!group.allFinite()) throw InvalidArgument("coefficient_format: non-finite coefficient");
  const double m = group.size() ? group.cwiseAbs().maxCoeff() : 0.0;
  if (m == 0.0) return f;
  int e2 = 0;
  const double frac = std::frexp(m, &e2);   // m = frac 2^e2, frac in [0.5, 1)
  const int e = frac == 0.5 ? e2 - 1 : e2;  // ceil(log2 m)
  f.fractional_bits = std::clamp(word_length - 1 - e, -62, 62);
  const double hi = group.maxCoeff(), lo = group.minCoeff();
  while (f.fractional_bits > -62) {
    const double qh = round_scaled(std::ldexp(hi, f.fractional_bits), Rounding::Nearest);
    const double ql = round_scaled(std::ldexp(lo, f.fractional_bits), Rounding::Nearest);
    if (qh <= static_cast<double>(f.max_integer()) && ql >= static_cast<double>(f.min_integer()))
      break;
    --f.fractional_bits;
  }
  return f;
}

CoefficientFormats coefficient_formats(const StateSpace& k, int word_length) {
  return {coefficient_format(k.A(), word_length), coefficient_format(k.B(), word_length),
          coefficient_format(k.C(), word_length), coefficient_format(k.D(), word_length)};
}

QuantizedRealization quantize_realization(const StateSpace& k, const CoefficientFormats& formats,
                                          Rounding rounding) {
  require_discrete(k, "quantize_realization");
  const char* names[4] = {"A_c format", "B_c format", "C_c format", "D_c format"};
  for (int g = 0; g < 4; ++g) validate_format(formats[g], names[g]);
  int saturated = 0;
  MatrixXi64 A = quantize_matrix(k.A(), formats[kGroupA], rounding, saturated);
  MatrixXi64 B = quantize_matrix(k.B(), formats[kGroupB], rounding, saturated);
  MatrixXi64 C = quantize_matrix(k.C(), formats[kGroupC], rounding, saturated);
  MatrixXi64 D = quantize_matrix(k.D(), formats[kGroupD], rounding, saturated);
  StateSpace values(dequantize(A, formats[kGroupA]), dequantize(B, formats[kGroupB]),
                    dequantize(C, formats[kGroupC]), dequantize(D, formats[kGroupD]),
                    k.sample_time());
  return QuantizedRealization{formats,      rounding,     std::move(A),      std::move(B),
                              std::move(C), std::move(D), std::move(values), saturated};
}

FixedPointArithmetic resolve_arithmetic(const QuantizedRealization& q, const SignalFormats& s) {
  const Eigen::Index n = q.A.rows(), m = q.C.rows(), p = q.B.cols();
  validate_format(s.y, "signal format y");
  if (!s.x_each.empty() && static_cast<Eigen::Index>(s.x_each.size()) != n) {
    throw InvalidArgument("signal formats x_each: " + std::to_string(s.x_each.size()) +
                          " entries, expected " + std::to_string(n) + " (one per state)");
  }
  if (!s.u_each.empty() && static_cast<Eigen::Index>(s.u_each.size()) != m) {
    throw InvalidArgument("signal formats u_each: " + std::to_string(s.u_each.size()) +
                          " entries, expected " + std::to_string(m) + " (one per output)");
  }
  if (s.x_each.empty()) validate_format(s.x, "signal format x");
  if (s.u_each.empty()) validate_format(s.u, "signal format u");
  for (const FixedPointFormat& f : s.x_each) validate_format(f, "signal format x_each");
  for (const FixedPointFormat& f : s.u_each) validate_format(f, "signal format u_each");
  if (s.accumulator_bits != 64 && s.accumulator_bits != 32) {
    throw InvalidArgument("accumulator_bits: " + std::to_string(s.accumulator_bits) +
                          ", expected 32 or 64");
  }
  std::vector<FixedPointFormat> fx(static_cast<std::size_t>(n)),
      fy(static_cast<std::size_t>(p), s.y);
  for (Eigen::Index j = 0; j < n; ++j) fx[j] = s.x_format(j);
  if (s.accumulator_bits == 32) {  // products are formed in the accumulator type
    int wx = s.x_each.empty() ? s.x.word_length : 0;
    for (const FixedPointFormat& f : fx) wx = std::max(wx, f.word_length);
    const int wy = s.y.word_length;
    for (int g = 0; g < 4; ++g) {
      const int ws = (g == kGroupA || g == kGroupC) ? wx : wy;
      if (q.formats[g].word_length + ws - 1 > 31) {
        throw InvalidArgument(
            "accumulator_bits 32: coefficient and signal word lengths must sum to <= 32");
      }
    }
  }
  const int FA = q.formats[kGroupA].fractional_bits, FB = q.formats[kGroupB].fractional_bits;
  const int FC = q.formats[kGroupC].fractional_bits, FD = q.formats[kGroupD].fractional_bits;
  int Fx_max = s.x_each.empty() ? s.x.fractional_bits : std::numeric_limits<int>::min();
  for (const FixedPointFormat& f : s.x_each) Fx_max = std::max(Fx_max, f.fractional_bits);
  int Fu_max = s.u_each.empty() ? s.u.fractional_bits : std::numeric_limits<int>::min();
  for (const FixedPointFormat& f : s.u_each) Fu_max = std::max(Fu_max, f.fractional_bits);
  const std::vector<int> PA = product_bits(FA, fx), PB = product_bits(FB, fy);
  const std::vector<int> PC = product_bits(FC, fx), PD = product_bits(FD, fy);
  FixedPointArithmetic ar;
  const auto [fs, ws] = accumulator_bits(q.A, PA, fx, q.B, PB, fy, Fx_max, s, "state update");
  const auto [fo, wo] = accumulator_bits(q.C, PC, fx, q.D, PD, fy, Fu_max, s, "output equation");
  ar.acc_fractional_bits_state = fs;
  ar.acc_fractional_bits_output = fo;
  ar.column_shift = {shifts(PA, fs), shifts(PB, fs), shifts(PC, fo), shifts(PD, fo)};
  ar.state_shifts.resize(static_cast<std::size_t>(n));
  ar.output_shifts.resize(static_cast<std::size_t>(m));
  for (Eigen::Index i = 0; i < n; ++i) ar.state_shifts[i] = fs - s.x_format(i).fractional_bits;
  for (Eigen::Index i = 0; i < m; ++i) ar.output_shifts[i] = fo - s.u_format(i).fractional_bits;
  // Column-0 / row-0 values (every column's and row's when the formats are uniform).
  const int Fx0 = s.x_format(0).fractional_bits, Fy = s.y.fractional_bits;
  ar.product_shift = {FA + Fx0 - fs, FB + Fy - fs, FC + Fx0 - fo, FD + Fy - fo};
  ar.state_shift = fs - Fx0;
  ar.output_shift = fo - s.u_format(0).fractional_bits;
  ar.worst_case_bits = std::max(ws, wo);
  return ar;
}

std::int64_t shift_round(std::int64_t v, int r, Rounding rounding) {
  if (r <= 0) return v * (std::int64_t{1} << (-r));
  if (r >= 63) return (rounding == Rounding::Truncate && v < 0) ? -1 : 0;
  if (rounding == Rounding::Nearest) v += std::int64_t{1} << (r - 1);
  return v >> r;  // arithmetic shift = floor (C++20)
}

std::int64_t saturate(std::int64_t v, const FixedPointFormat& f) {
  return std::clamp(v, f.min_integer(), f.max_integer());
}

FixedPointController::FixedPointController(QuantizedRealization realization, SignalFormats signals)
    : q_(std::move(realization)), s_(signals), ar_(resolve_arithmetic(q_, s_)) {
  reset();
}

void FixedPointController::reset() {
  x_ = VectorXi64::Zero(q_.A.rows());
  saturations_ = 0;
  state_saturations_.assign(static_cast<std::size_t>(q_.A.rows()), 0);
  output_saturations_.assign(static_cast<std::size_t>(q_.C.rows()), 0);
}

VectorXi64 FixedPointController::step_integer(const VectorXi64& y) {
  if (y.size() != q_.B.cols()) {
    throw InvalidArgument("FixedPointController::step: y has " + std::to_string(y.size()) +
                          " entries, expected " + std::to_string(q_.B.cols()));
  }
  const Rounding rd = s_.rounding;
  auto row = [&](const MatrixXi64& M1, const std::vector<int>& r1, const MatrixXi64& M2,
                 const std::vector<int>& r2, Eigen::Index i) {
    std::int64_t acc = 0;
    for (Eigen::Index j = 0; j < M1.cols(); ++j)
      if (M1(i, j) != 0) acc += shift_round(M1(i, j) * x_[j], r1[j], rd);
    for (Eigen::Index j = 0; j < M2.cols(); ++j)
      if (M2(i, j) != 0) acc += shift_round(M2(i, j) * y[j], r2[j], rd);
    return acc;
  };
  auto finish = [&](std::int64_t acc, int shift, const FixedPointFormat& f, long& count) {
    const std::int64_t v = shift_round(acc, shift, rd);
    const std::int64_t c = saturate(v, f);
    if (c != v) {
      ++saturations_;
      ++count;
    }
    return c;
  };
  const auto& cs = ar_.column_shift;
  VectorXi64 u(q_.C.rows());
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    u[i] = finish(row(q_.C, cs[kGroupC], q_.D, cs[kGroupD], i), ar_.output_shifts[i],
                  s_.u_format(i), output_saturations_[i]);
  }
  VectorXi64 xn(x_.size());
  for (Eigen::Index i = 0; i < xn.size(); ++i) {
    xn[i] = finish(row(q_.A, cs[kGroupA], q_.B, cs[kGroupB], i), ar_.state_shifts[i],
                   s_.x_format(i), state_saturations_[i]);
  }
  x_ = xn;
  return u;
}

Eigen::VectorXd FixedPointController::step(const Eigen::VectorXd& y) {
  VectorXi64 yi(y.size());
  for (Eigen::Index j = 0; j < y.size(); ++j) yi[j] = quantize_value(y[j], s_.y, s_.rounding);
  const VectorXi64 ui = step_integer(yi);
  Eigen::VectorXd u(ui.size());
  for (Eigen::Index i = 0; i < u.size(); ++i)
    u[i] = std::ldexp(static_cast<double>(ui[i]), -s_.u_format(i).fractional_bits);
  return u;
}

double round_mantissa(double v, int p) {
  if (p < 1 || p > 52) {
    throw InvalidArgument("mantissa bits " + std::to_string(p) + ", expected 1..52");
  }
  if (v == 0.0 || !std::isfinite(v)) return v;
  int e = 0;
  const double m = std::frexp(v, &e);                     // |m| in [0.5, 1)
  const double r = std::nearbyint(std::ldexp(m, p + 1));  // default mode: ties to even
  return std::ldexp(r, e - p - 1);
}

StateSpace round_realization_mantissa(const StateSpace& k, int p) {
  auto rd = [p](const Eigen::MatrixXd& M) {
    return M.unaryExpr([p](double v) { return round_mantissa(v, p); }).eval();
  };
  return StateSpace(rd(k.A()), rd(k.B()), rd(k.C()), rd(k.D()), k.sample_time());
}

FloatingPointController::FloatingPointController(const StateSpace& controller, int mantissa_bits)
    : values_(round_realization_mantissa(controller, mantissa_bits)), p_(mantissa_bits) {
  require_discrete(controller, "FloatingPointController");
  reset();
}

void FloatingPointController::reset() {
  x_ = Eigen::VectorXd::Zero(values_.order());
}

double FloatingPointController::mul(double a, double b) const {
  const double s = a * b;
  return round_exact(s, std::fma(a, b, -s), p_);
}

double FloatingPointController::add(double a, double b) const {
  const double s = a + b;
  const double bb = s - a;
  const double e = (a - (s - bb)) + (b - bb);  // TwoSum: a + b = s + e exactly
  return round_exact(s, e, p_);
}

Eigen::VectorXd FloatingPointController::step(const Eigen::VectorXd& y_in) {
  if (y_in.size() != values_.inputs()) {
    throw InvalidArgument("FloatingPointController::step: y has " + std::to_string(y_in.size()) +
                          " entries, expected " + std::to_string(values_.inputs()));
  }
  Eigen::VectorXd y(y_in.size());
  for (Eigen::Index j = 0; j < y.size(); ++j) y[j] = round_mantissa(y_in[j], p_);
  auto row = [&](const Eigen::MatrixXd& M1, const Eigen::MatrixXd& M2, Eigen::Index i) {
    double acc = 0.0;
    bool first = true;
    auto term = [&](double a, double s) {
      if (a == 0.0) return;
      const double t = mul(a, s);
      acc = first ? t : add(acc, t);
      first = false;
    };
    for (Eigen::Index j = 0; j < M1.cols(); ++j) term(M1(i, j), x_[j]);
    for (Eigen::Index j = 0; j < M2.cols(); ++j) term(M2(i, j), y[j]);
    return acc;
  };
  Eigen::VectorXd u(values_.outputs());
  for (Eigen::Index i = 0; i < u.size(); ++i) u[i] = row(values_.C(), values_.D(), i);
  Eigen::VectorXd xn(x_.size());
  for (Eigen::Index i = 0; i < xn.size(); ++i) xn[i] = row(values_.A(), values_.B(), i);
  x_ = xn;
  return u;
}

Eigen::VectorXd state_bounds(const StateSpace& k, const ScalingOptions& o) {
  require_discrete(k, "state_bounds");
  if (o.horizon < 1) throw InvalidArgument("ScalingOptions::horizon must be >= 1");
  const Eigen::Index n = k.order();
  if (o.rule == StateScaling::None) return Eigen::VectorXd::Ones(n);
  Eigen::VectorXd acc = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd M = k.B();  // A^k B
  for (int step = 0; step < o.horizon; ++step) {
    if (o.rule == StateScaling::L2)
      acc += M.rowwise().squaredNorm();
    else
      acc += M.cwiseAbs().rowwise().sum();
    M = k.A() * M;
  }
  return o.rule == StateScaling::L2 ? Eigen::VectorXd(acc.cwiseSqrt()) : acc;
}

StateSpace scale_states(const StateSpace& k, const ScalingOptions& o) {
  if (o.rule == StateScaling::None) return k;
  Eigen::VectorXd s = state_bounds(k, o);
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (!(s[i] > 0.0) || !std::isfinite(s[i])) s[i] = 1.0;
  const Eigen::VectorXd si = s.cwiseInverse();
  return StateSpace(si.asDiagonal() * k.A() * s.asDiagonal(), si.asDiagonal() * k.B(),
                    k.C() * s.asDiagonal(), k.D(), k.sample_time());
}

SignalFormats signal_formats(const StateSpace& k, int W, double y_max, int guard, int horizon) {
  require_discrete(k, "signal_formats");
  if (!(y_max > 0.0) || !std::isfinite(y_max)) {
    throw InvalidArgument("signal_formats: y_max must be positive and finite");
  }
  auto fmt = [W](double bound, int g) {
    FixedPointFormat f =
        coefficient_format(Eigen::MatrixXd::Constant(1, 1, std::max(bound, 1e-300)), W);
    f.fractional_bits -= g;
    return f;
  };
  ScalingOptions o;
  o.rule = StateScaling::LInfinity;
  o.horizon = horizon;
  const Eigen::VectorXd xb = state_bounds(k, o);
  Eigen::VectorXd ub = k.D().cwiseAbs().rowwise().sum();
  Eigen::MatrixXd M = k.B();
  for (int step = 0; step < horizon; ++step) {
    ub += (k.C() * M).cwiseAbs().rowwise().sum();
    M = k.A() * M;
  }
  SignalFormats s;
  s.y = fmt(y_max, 0);
  s.x = fmt(y_max * (xb.size() ? xb.maxCoeff() : 1.0), guard);
  s.u = fmt(y_max * (ub.size() ? ub.maxCoeff() : 1.0), guard);
  return s;
}

QuantizedLoop quantized_loop(const StateSpace& plant, const StateSpace& controller_values) {
  const ClosedLoop cl = form_closed_loop(plant, controller_values);
  QuantizedLoop out;
  out.eigenvalues = Eigen::EigenSolver<Eigen::MatrixXd>(cl.A_cl(), false).eigenvalues();
  out.spectral_radius = out.eigenvalues.size() ? out.eigenvalues.cwiseAbs().maxCoeff() : 0.0;
  out.stability = stability_verdict(cl);
  out.stable = out.stability.verdict == StabilityVerdict::Stable;
  return out;
}

namespace {

template <class Stable>
WordLengthSearch search_lengths(int min, int max, Stable&& stable) {
  if (min > max) throw InvalidArgument("word-length search: min > max");
  WordLengthSearch s;
  s.min = min;
  s.max = max;
  for (int W = min; W <= max; ++W) {
    bool ok = false;
    try {
      ok = stable(W);
    } catch (const NumericalError&) {
      ok = false;
    }
    s.stable.push_back(ok);
    if (ok && s.first_stable < 0) s.first_stable = W;
  }
  for (int W = max; W >= min && s.stable[W - min]; --W) s.min_stable = W;
  return s;
}

}  // namespace

WordLengthSearch fixed_point_word_length(const StateSpace& plant, const StateSpace& k, int min,
                                         int max, Rounding rounding) {
  return search_lengths(min, max, [&](int W) {
    return quantized_loop(plant,
                          quantize_realization(k, coefficient_formats(k, W), rounding).values)
        .stable;
  });
}

WordLengthSearch mantissa_length(const StateSpace& plant, const StateSpace& k, int min, int max) {
  return search_lengths(min, max, [&](int p) {
    return quantized_loop(plant, round_realization_mantissa(k, p)).stable;
  });
}

WordLengthSearch common_fractional_bits(const StateSpace& plant, const StateSpace& k, int min,
                                        int max) {
  require_discrete(k, "common_fractional_bits");
  return search_lengths(min, max, [&](int F) {
    auto rd = [F](const Eigen::MatrixXd& M) {
      return M
          .unaryExpr([F](double v) {
            return std::ldexp(round_scaled(std::ldexp(v, F), Rounding::Nearest), -F);
          })
          .eval();
    };
    const StateSpace q(rd(k.A()), rd(k.B()), rd(k.C()), rd(k.D()), k.sample_time());
    return quantized_loop(plant, q).stable;
  });
}

}  // namespace keel
