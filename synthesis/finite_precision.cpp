#include "synthesis/finite_precision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "base/error.hpp"
#include "synthesis/closed_loop.hpp"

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

// Worst-case |accumulator| of the rows of [M1 M2] applied to signals s1 (format f1) and s2 (f2),
// with products shifted by r1, r2 (> 0 right, < 0 left), plus one unit per term for rounding.
long double worst_case(const MatrixXi64& M1, const FixedPointFormat& f1, int r1,
                       const MatrixXi64& M2, const FixedPointFormat& f2, int r2) {
  long double worst = 0.0L;
  const long double s1 = std::ldexp(1.0L, f1.word_length - 1);
  const long double s2 = std::ldexp(1.0L, f2.word_length - 1);
  const Eigen::Index rows = std::max(M1.rows(), M2.rows());
  for (Eigen::Index i = 0; i < rows; ++i) {
    long double sum = 0.0L;
    for (Eigen::Index j = 0; j < M1.cols(); ++j) {
      if (M1(i, j) != 0)
        sum += std::ldexp(std::abs(static_cast<long double>(M1(i, j))) * s1, -r1) + 1;
    }
    for (Eigen::Index j = 0; j < M2.cols(); ++j) {
      if (M2(i, j) != 0)
        sum += std::ldexp(std::abs(static_cast<long double>(M2(i, j))) * s2, -r2) + 1;
    }
    worst = std::max(worst, sum);
  }
  return worst;
}

bool has_nonzero(const MatrixXi64& M) {
  return M.size() > 0 && (M.array() != 0).any();
}

// Accumulator fractional bits for one equation (rows of [M1 M2]): returns F_acc and the worst
// case in bits; throws if nothing fits.
std::pair<int, double> accumulator_bits(const MatrixXi64& M1, int P1, const FixedPointFormat& f1,
                                        const MatrixXi64& M2, int P2, const FixedPointFormat& f2,
                                        int F_target, const SignalFormats& s, const char* what) {
  const long double limit = std::ldexp(1.0L, s.accumulator_bits - 1) - 1.0L;
  auto fits = [&](int Facc, long double& worst) {
    const int r1 = P1 - Facc, r2 = P2 - Facc;
    if ((has_nonzero(M1) && r1 < -62) || (has_nonzero(M2) && r2 < -62)) return false;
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
  if (has_nonzero(M1)) Facc = std::max(Facc, P1);
  if (has_nonzero(M2)) Facc = std::max(Facc, P2);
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
                          ", expected -62..62");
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
  validate_format(s.y, "signal format y");
  validate_format(s.x, "signal format x");
  validate_format(s.u, "signal format u");
  if (s.accumulator_bits != 64 && s.accumulator_bits != 32) {
    throw InvalidArgument("accumulator_bits: " + std::to_string(s.accumulator_bits) +
                          ", expected 32 or 64");
  }
  if (s.accumulator_bits == 32) {  // products are formed in the accumulator type
    const int wy = s.y.word_length, wx = s.x.word_length;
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
  const int Fx = s.x.fractional_bits, Fy = s.y.fractional_bits, Fu = s.u.fractional_bits;
  FixedPointArithmetic ar;
  const auto [fs, ws] =
      accumulator_bits(q.A, FA + Fx, s.x, q.B, FB + Fy, s.y, Fx, s, "state update");
  const auto [fo, wo] =
      accumulator_bits(q.C, FC + Fx, s.x, q.D, FD + Fy, s.y, Fu, s, "output equation");
  ar.acc_fractional_bits_state = fs;
  ar.acc_fractional_bits_output = fo;
  ar.product_shift = {FA + Fx - fs, FB + Fy - fs, FC + Fx - fo, FD + Fy - fo};
  ar.state_shift = fs - Fx;
  ar.output_shift = fo - Fu;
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
}

VectorXi64 FixedPointController::step_integer(const VectorXi64& y) {
  if (y.size() != q_.B.cols()) {
    throw InvalidArgument("FixedPointController::step: y has " + std::to_string(y.size()) +
                          " entries, expected " + std::to_string(q_.B.cols()));
  }
  const Rounding rd = s_.rounding;
  auto row = [&](const MatrixXi64& M1, int r1, const MatrixXi64& M2, int r2, Eigen::Index i) {
    std::int64_t acc = 0;
    for (Eigen::Index j = 0; j < M1.cols(); ++j)
      if (M1(i, j) != 0) acc += shift_round(M1(i, j) * x_[j], r1, rd);
    for (Eigen::Index j = 0; j < M2.cols(); ++j)
      if (M2(i, j) != 0) acc += shift_round(M2(i, j) * y[j], r2, rd);
    return acc;
  };
  auto finish = [&](std::int64_t acc, int shift, const FixedPointFormat& f) {
    const std::int64_t v = shift_round(acc, shift, rd);
    const std::int64_t c = saturate(v, f);
    if (c != v) ++saturations_;
    return c;
  };
  VectorXi64 u(q_.C.rows());
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    u[i] = finish(row(q_.C, ar_.product_shift[kGroupC], q_.D, ar_.product_shift[kGroupD], i),
                  ar_.output_shift, s_.u);
  }
  VectorXi64 xn(x_.size());
  for (Eigen::Index i = 0; i < xn.size(); ++i) {
    xn[i] = finish(row(q_.A, ar_.product_shift[kGroupA], q_.B, ar_.product_shift[kGroupB], i),
                   ar_.state_shift, s_.x);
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
    u[i] = std::ldexp(static_cast<double>(ui[i]), -s_.u.fractional_bits);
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
  out.stable = out.eigenvalues.allFinite() && out.spectral_radius < 1.0;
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
