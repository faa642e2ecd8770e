// Finite-precision controllers: the bit-exact fixed-point simulator against an independent exact
// rational recomputation of the same recurrence (boost::multiprecision), quantization error
// bounds, reduced-mantissa rounding against float and nextafter, and convergence of the
// quantized closed-loop eigenvalues.
#include <gtest/gtest.h>

#include <boost/multiprecision/cpp_int.hpp>
#include <cmath>
#include <random>

#include "base/error.hpp"
#include "models/uh60.hpp"
#include "rational_util.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using boost::multiprecision::cpp_int;
using boost::multiprecision::cpp_rational;
using Eigen::Index;

constexpr double kSampleTime = 0.01;

StateSpace uh60_discrete_controller() {
  return discretize(controllable_companion(models::uh60_pitch_controller()), kSampleTime,
                    Discretization::Tustin);
}

StateSpace uh60_discrete_plant() {
  return discretize(models::uh60_plant(), kSampleTime);
}

// ---- independent exact reference ----------------------------------------------------------

using test::pow2;

cpp_int floor_rational(const cpp_rational& v) {
  const cpp_int n = boost::multiprecision::numerator(v), d = boost::multiprecision::denominator(v);
  cpp_int q = n / d;  // truncates toward zero; d > 0
  if (q * d != n && n < 0) q -= 1;
  return q;
}

// v quantized to a multiple of 2^-F: floor(v 2^F + 1/2) or floor(v 2^F), as an integer.
cpp_int to_grid(const cpp_rational& v, int F, Rounding r) {
  cpp_rational t = v * pow2(F);
  if (r == Rounding::Nearest) t += cpp_rational(1, 2);
  return floor_rational(t);
}

cpp_int clamp_to(const cpp_int& v, const FixedPointFormat& f) {
  const cpp_int hi = f.max_integer(), lo = f.min_integer();
  return v > hi ? hi : (v < lo ? lo : v);
}

// The recurrence in exact rationals: every product a * s is exact, brought to the accumulator
// grid 2^-F_acc with the rounding rule, summed exactly, brought to the result grid and clamped.
struct ExactReference {
  const QuantizedRealization& q;
  SignalFormats s;
  int facc_x, facc_u;
  std::vector<cpp_int> x;

  ExactReference(const QuantizedRealization& q_, const SignalFormats& s_, int fx, int fu)
      : q(q_), s(s_), facc_x(fx), facc_u(fu), x(q_.A.rows(), 0) {}

  cpp_int row(const MatrixXi64& M1, int F1, int Fs1, const std::vector<cpp_int>& s1,
              const MatrixXi64& M2, int F2, int Fs2, const std::vector<cpp_int>& s2, Index i,
              int Facc, int Fres, const FixedPointFormat& res) const {
    cpp_int acc = 0;
    for (Index j = 0; j < M1.cols(); ++j) {
      if (M1(i, j) == 0) continue;
      const cpp_rational p = cpp_rational(cpp_int(M1(i, j)) * s1[j]) * pow2(-(F1 + Fs1));
      acc += to_grid(p, Facc, s.rounding);
    }
    for (Index j = 0; j < M2.cols(); ++j) {
      if (M2(i, j) == 0) continue;
      const cpp_rational p = cpp_rational(cpp_int(M2(i, j)) * s2[j]) * pow2(-(F2 + Fs2));
      acc += to_grid(p, Facc, s.rounding);
    }
    return clamp_to(to_grid(cpp_rational(acc) * pow2(-Facc), Fres, s.rounding), res);
  }

  std::vector<cpp_int> step(const std::vector<cpp_int>& y) {
    const auto& f = q.formats;
    std::vector<cpp_int> u(q.C.rows()), xn(x.size());
    for (Index i = 0; i < q.C.rows(); ++i) {
      u[i] = row(q.C, f[kGroupC].fractional_bits, s.x.fractional_bits, x, q.D,
                 f[kGroupD].fractional_bits, s.y.fractional_bits, y, i, facc_u, s.u.fractional_bits,
                 s.u);
    }
    for (Index i = 0; i < q.A.rows(); ++i) {
      xn[i] = row(q.A, f[kGroupA].fractional_bits, s.x.fractional_bits, x, q.B,
                  f[kGroupB].fractional_bits, s.y.fractional_bits, y, i, facc_x,
                  s.x.fractional_bits, s.x);
    }
    x = xn;
    return u;
  }
};

// Runs simulator and reference on `steps` seeded inputs (uniform in +-amplitude, in y units);
// returns the number of saturations seen by the simulator.
long compare_with_reference(const QuantizedRealization& q, const SignalFormats& s, int steps,
                            double amplitude, unsigned seed) {
  FixedPointController sim(q, s);
  const FixedPointArithmetic& ar = sim.arithmetic();
  ExactReference ref(q, s, ar.acc_fractional_bits_state, ar.acc_fractional_bits_output);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ud(-amplitude, amplitude);
  const Index p = q.B.cols();
  for (int k = 0; k < steps; ++k) {
    VectorXi64 y(p);
    std::vector<cpp_int> yr(p);
    for (Index j = 0; j < p; ++j) {
      y[j] = quantize_value(ud(rng), s.y, s.rounding);
      yr[j] = y[j];
    }
    const VectorXi64 u = sim.step_integer(y);
    const std::vector<cpp_int> ur = ref.step(yr);
    for (Index i = 0; i < u.size(); ++i) {
      EXPECT_EQ(cpp_int(u[i]), ur[i]) << "output " << i << " at step " << k;
      if (cpp_int(u[i]) != ur[i]) return -1;
    }
    for (Index i = 0; i < sim.state().size(); ++i) {
      EXPECT_EQ(cpp_int(sim.state()[i]), ref.x[i]) << "state " << i << " at step " << k;
      if (cpp_int(sim.state()[i]) != ref.x[i]) return -1;
    }
  }
  return sim.saturations();
}

TEST(FixedPointSimulator, Uh60MatchesExactRationalRecurrenceRounding) {
  const StateSpace k = uh60_discrete_controller();
  for (const int W : {12, 16, 24, 32}) {
    const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, W));
    const SignalFormats s = signal_formats(k, W, 0.5);
    EXPECT_EQ(compare_with_reference(q, s, 1500, 0.5, 1u + W), 0) << "W = " << W;
  }
}

TEST(FixedPointSimulator, MatchesReferenceWithTruncation) {
  const StateSpace k = uh60_discrete_controller();
  const QuantizedRealization q =
      quantize_realization(k, coefficient_formats(k, 16), Rounding::Truncate);
  SignalFormats s = signal_formats(k, 16, 0.5);
  s.rounding = Rounding::Truncate;
  EXPECT_EQ(compare_with_reference(q, s, 1500, 0.5, 7u), 0);
}

TEST(FixedPointSimulator, MatchesReferenceUnderSaturation) {
  const StateSpace k = uh60_discrete_controller();
  const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, 16));
  // Signal formats far too narrow for the input: states and outputs saturate.
  SignalFormats s;
  s.y = {16, 12};
  s.x = {10, 6};
  s.u = {8, 4};
  for (const Rounding r : {Rounding::Nearest, Rounding::Truncate}) {
    s.rounding = r;
    const long sat = compare_with_reference(q, s, 1000, 4.0, 11u);
    EXPECT_GT(sat, 0) << "expected saturations";
  }
}

TEST(FixedPointSimulator, RandomMimoRealizationsAndAccumulators) {
  std::mt19937 rng(2024);
  std::uniform_int_distribution<int> wd(6, 16), fd(-3, 14);
  for (int trial = 0; trial < 12; ++trial) {
    const StateSpace c = test::random_system(rng, 3, 2, 2, true, true);
    const StateSpace k = discretize(c, 0.05, Discretization::Tustin);
    CoefficientFormats f;
    for (auto& g : f) g = {wd(rng), fd(rng)};  // arbitrary formats, coefficients may saturate
    const Rounding r = trial % 2 ? Rounding::Truncate : Rounding::Nearest;
    const QuantizedRealization q = quantize_realization(k, f, r);
    SignalFormats s;
    s.y = {wd(rng), fd(rng)};
    s.x = {wd(rng), fd(rng)};
    s.u = {wd(rng), fd(rng)};
    s.rounding = r;
    s.accumulator_bits = (trial % 3 == 0) ? 32 : 64;
    try {
      EXPECT_GE(compare_with_reference(q, s, 400, 3.0, 100u + trial), 0) << "trial " << trial;
    } catch (const InvalidArgument& e) {
      // A 32-bit accumulator may not hold the worst case; that is reported, never overflowed.
      EXPECT_EQ(s.accumulator_bits, 32) << e.what();
    }
  }
}

TEST(FixedPointSimulator, RealInterfaceQuantizesInputAndScalesOutput) {
  const StateSpace k = uh60_discrete_controller();
  const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, 32));
  const SignalFormats s = signal_formats(k, 32, 0.5);
  FixedPointController a(q, s), b(q, s);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ud(-0.4, 0.4);
  for (int i = 0; i < 200; ++i) {
    const double y = ud(rng);
    VectorXi64 yi(1);
    yi[0] = quantize_value(y, s.y, s.rounding);
    const Eigen::VectorXd u = a.step(Eigen::VectorXd::Constant(1, y));
    const VectorXi64 ui = b.step_integer(yi);
    EXPECT_EQ(u[0], std::ldexp(static_cast<double>(ui[0]), -s.u.fractional_bits));
  }
  a.reset();
  EXPECT_EQ(a.state().cwiseAbs().sum(), 0);
}

TEST(FixedPointSimulator, CloseToDoublePrecisionAtLongWords) {
  const StateSpace k = uh60_discrete_controller();
  const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, 32));
  const SignalFormats s = signal_formats(k, 32, 0.5);
  FixedPointController fx(q, s);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(k.order());
  double max_err = 0.0, max_u = 0.0;
  for (int i = 0; i < 500; ++i) {
    const double y = 0.3 * std::sin(0.05 * i);
    const Eigen::VectorXd yv = Eigen::VectorXd::Constant(1, y);
    const Eigen::VectorXd u = k.C() * x + k.D() * yv;
    x = k.A() * x + k.B() * yv;
    max_err = std::max(max_err, std::abs(fx.step(yv)[0] - u[0]));
    max_u = std::max(max_u, std::abs(u[0]));
  }
  EXPECT_LT(max_err, 1e-4 * max_u);
}

TEST(FixedPointSimulator, RejectsAccumulatorThatCannotHoldTheWorstCase) {
  const StateSpace k = uh60_discrete_controller();
  const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, 16));
  SignalFormats s = signal_formats(k, 16, 0.5);
  s.accumulator_bits = 32;
  s.accumulator_fractional_bits = 60;
  EXPECT_THROW(FixedPointController(q, s), InvalidArgument);
}

// ---- quantization --------------------------------------------------------------------------

TEST(Quantization, ErrorBoundsRoundingAndTruncation) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ud(-3.0, 3.0);
  for (int F = -2; F <= 30; F += 4) {
    const FixedPointFormat f{32, F};
    for (int i = 0; i < 500; ++i) {
      const double c = ud(rng);
      if (std::abs(c) >= f.max_value()) continue;
      const double qn =
          std::ldexp(static_cast<double>(quantize_value(c, f, Rounding::Nearest)), -F);
      const double qt =
          std::ldexp(static_cast<double>(quantize_value(c, f, Rounding::Truncate)), -F);
      EXPECT_LE(std::abs(qn - c), std::ldexp(1.0, -(F + 1))) << c << " F " << F;
      EXPECT_GE(c - qt, 0.0);
      EXPECT_LT(c - qt, std::ldexp(1.0, -F));
    }
  }
  // Saturation at both ends.
  const FixedPointFormat f{8, 4};
  EXPECT_EQ(quantize_value(100.0, f, Rounding::Nearest), 127);
  EXPECT_EQ(quantize_value(-100.0, f, Rounding::Truncate), -128);
  // Ties go up (floor(v + 1/2)); truncation goes down.
  EXPECT_EQ(quantize_value(-0.5 / 16, f, Rounding::Nearest), 0);
  EXPECT_EQ(quantize_value(-0.5 / 16, f, Rounding::Truncate), -1);
}

TEST(Quantization, CoefficientFormatUsesTheWholeWord) {
  const StateSpace k = uh60_discrete_controller();
  for (const int W : {8, 12, 16, 24, 32}) {
    const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, W));
    EXPECT_EQ(q.saturated, 0);
    const MatrixXi64* groups[4] = {&q.A, &q.B, &q.C, &q.D};
    const Eigen::MatrixXd* vals[4] = {&k.A(), &k.B(), &k.C(), &k.D()};
    for (int g = 0; g < 4; ++g) {
      const std::int64_t m = groups[g]->cwiseAbs().maxCoeff();
      if (vals[g]->cwiseAbs().maxCoeff() == 0.0) continue;
      // One more fractional bit would overflow: the largest entry uses the top half of the range.
      EXPECT_GE(2 * m, q.formats[g].max_integer()) << "W " << W << " group " << g;
      EXPECT_LE(m, q.formats[g].max_integer() + 1);
      const Eigen::MatrixXd* qv[4] = {&q.values.A(), &q.values.B(), &q.values.C(), &q.values.D()};
      for (Index i = 0; i < groups[g]->size(); ++i) {
        EXPECT_EQ((*qv[g])(i),
                  std::ldexp(static_cast<double>((*groups[g])(i)), -q.formats[g].fractional_bits));
      }
      EXPECT_LE((*qv[g] - *vals[g]).cwiseAbs().maxCoeff(), q.formats[g].resolution() / 2);
    }
  }
}

// ---- reduced mantissa ----------------------------------------------------------------------

TEST(ReducedMantissa, TwentyThreeBitsIsFloat) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> ud(-1.0, 1.0);
  std::uniform_int_distribution<int> ed(-30, 30);
  for (int i = 0; i < 20000; ++i) {
    const int e = ed(rng);  // drawn in sequence (argument order is unspecified)
    const double v = std::ldexp(ud(rng), e);
    EXPECT_EQ(round_mantissa(v, 23), static_cast<double>(static_cast<float>(v))) << v;
  }
  EXPECT_EQ(round_mantissa(0.1, 52), 0.1);
}

TEST(ReducedMantissa, NearestNeighbourAtPBitsAndTiesToEven) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> ud(0.5, 1000.0);
  for (const int p : {8, 10, 16, 23, 31, 40, 51}) {
    for (int i = 0; i < 2000; ++i) {
      const double v = (i % 2 ? -1.0 : 1.0) * ud(rng);
      const double r = round_mantissa(v, p);
      // The p-bit grid spacing around v: the ulp of a double scaled down by 2^(52 - p).
      int e = 0;
      std::frexp(v, &e);
      const double ulp = std::ldexp(1.0, e - 1 - p);
      EXPECT_LE(std::abs(r - v), ulp / 2 * (1 + 1e-15)) << "p " << p << " v " << v;
      EXPECT_EQ(round_mantissa(r, p), r);  // r is on the grid
      // No p-bit number is closer: step by one grid spacing from r, via nextafter at double
      // spacing scaled: r +- ulp must be at least as far from v.
      const double up = r + ulp, down = r - ulp;
      EXPECT_GE(std::abs(up - v), std::abs(r - v));
      EXPECT_GE(std::abs(down - v), std::abs(r - v));
      // p = 52: identity; neighbours of a double by nextafter stay themselves.
      const double n = std::nextafter(v, 2 * v);
      EXPECT_EQ(round_mantissa(n, 52), n);
    }
    // Ties: 1 + 2^-(p+1) is halfway between 1 and 1 + 2^-p -> even (1); 1 + 3 2^-(p+1) -> 1 +
    // 2^-(p-1).
    EXPECT_EQ(round_mantissa(1.0 + std::ldexp(1.0, -(p + 1)), p), 1.0);
    EXPECT_EQ(round_mantissa(1.0 + 3 * std::ldexp(1.0, -(p + 1)), p),
              1.0 + std::ldexp(1.0, -(p - 1)));
    // The next double above the tie rounds up: nextafter decides.
    EXPECT_EQ(round_mantissa(std::nextafter(1.0 + std::ldexp(1.0, -(p + 1)), 2.0), p),
              1.0 + std::ldexp(1.0, -p));
  }
  EXPECT_THROW(round_mantissa(1.0, 0), InvalidArgument);
  EXPECT_THROW(round_mantissa(1.0, 53), InvalidArgument);
}

TEST(FloatingPointController, FiftyTwoBitsIsDoubleAndTwentyThreeIsFloat) {
  const StateSpace k = uh60_discrete_controller();
  FloatingPointController d(k, 52), f(k, 23);
  Eigen::VectorXd xd = Eigen::VectorXd::Zero(k.order());
  Eigen::VectorXf xf = Eigen::VectorXf::Zero(k.order());
  const Eigen::MatrixXf Af = k.A().cast<float>(), Bf = k.B().cast<float>();
  const Eigen::MatrixXf Cf = k.C().cast<float>(), Df = k.D().cast<float>();
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> ud(-0.5, 0.5);
  auto row_d = [](const Eigen::MatrixXd& M1, const Eigen::VectorXd& s1, const Eigen::MatrixXd& M2,
                  double y, Index i) {
    double acc = 0.0;
    bool first = true;
    for (Index j = 0; j <= M1.cols(); ++j) {
      const double a = j < M1.cols() ? M1(i, j) : M2(i, 0), s = j < M1.cols() ? s1[j] : y;
      if (a == 0.0) continue;
      acc = first ? a * s : acc + a * s;
      first = false;
    }
    return acc;
  };
  auto row_f = [](const Eigen::MatrixXf& M1, const Eigen::VectorXf& s1, const Eigen::MatrixXf& M2,
                  float y, Index i) {
    float acc = 0.0f;
    bool first = true;
    for (Index j = 0; j <= M1.cols(); ++j) {
      const float a = j < M1.cols() ? M1(i, j) : M2(i, 0), s = j < M1.cols() ? s1[j] : y;
      if (a == 0.0f) continue;
      const float prod = a * s;
      acc = first ? prod : acc + prod;
      first = false;
    }
    return acc;
  };
  for (int step = 0; step < 1000; ++step) {
    const double y = ud(rng);
    const double ud_ = d.step(Eigen::VectorXd::Constant(1, y))[0];
    const double uf = f.step(Eigen::VectorXd::Constant(1, y))[0];
    const double u_ref = row_d(k.C(), xd, k.D(), y, 0);
    const float yf = static_cast<float>(y);
    const float uf_ref = row_f(Cf, xf, Df, yf, 0);
    Eigen::VectorXd xdn(xd.size());
    Eigen::VectorXf xfn(xf.size());
    for (Index i = 0; i < xd.size(); ++i) {
      xdn[i] = row_d(k.A(), xd, k.B(), y, i);
      xfn[i] = row_f(Af, xf, Bf, yf, i);
    }
    xd = xdn;
    xf = xfn;
    ASSERT_EQ(ud_, u_ref) << "step " << step;
    ASSERT_EQ(uf, static_cast<double>(uf_ref)) << "step " << step;
  }
}

// ---- closed loop after quantization ----------------------------------------------------------

double eigenvalue_distance(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  double worst = 0.0;
  for (Index i = 0; i < a.size(); ++i) worst = std::max(worst, (b.array() - a[i]).abs().minCoeff());
  return worst;
}

TEST(QuantizedLoop, MoreBitsConvergeToExactEigenvalues) {
  const StateSpace plant = uh60_discrete_plant(), k = uh60_discrete_controller();
  const QuantizedLoop exact = quantized_loop(plant, k);
  ASSERT_TRUE(exact.stable);
  double prev_fixed = 1e300, prev_float = 1e300;
  for (const int W : {16, 20, 24, 28, 32}) {
    const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, W));
    const double e =
        eigenvalue_distance(exact.eigenvalues, quantized_loop(plant, q.values).eigenvalues);
    EXPECT_LT(e, prev_fixed * 1.01) << "W " << W;
    prev_fixed = e;
    const double ef = eigenvalue_distance(
        exact.eigenvalues, quantized_loop(plant, round_realization_mantissa(k, W)).eigenvalues);
    EXPECT_LT(ef, prev_float * 1.01) << "p " << W;
    prev_float = ef;
  }
  EXPECT_LT(prev_fixed, 1e-4);
  EXPECT_LT(prev_float, 1e-4);
  EXPECT_LT(
      eigenvalue_distance(exact.eigenvalues,
                          quantized_loop(plant, round_realization_mantissa(k, 52)).eigenvalues),
      1e-12);
}

TEST(QuantizedLoop, WordLengthSearchIsConsistent) {
  const StateSpace plant = uh60_discrete_plant(), k = uh60_discrete_controller();
  const WordLengthSearch s = fixed_point_word_length(plant, k);
  ASSERT_GE(s.min_stable, 2);
  EXPECT_LE(s.first_stable, s.min_stable);
  for (int W = s.min_stable; W <= 32; ++W) EXPECT_TRUE(s.at(W)) << W;
  if (s.min_stable > 2) {
    EXPECT_FALSE(s.at(s.min_stable - 1));
  }
  const WordLengthSearch m = mantissa_length(plant, k);
  ASSERT_GE(m.min_stable, 1);
  EXPECT_TRUE(m.at(52));
  const WordLengthSearch c = common_fractional_bits(plant, k);
  EXPECT_GE(c.min_stable, 0);
}

TEST(StateScaling, LInfinityBoundsHoldAndL2MatchesGramian) {
  std::mt19937 rng(31);
  const StateSpace k =
      discretize(test::random_system(rng, 3, 1, 1, true, true), 0.1, Discretization::Tustin);
  ScalingOptions o;
  o.rule = StateScaling::LInfinity;
  o.horizon = 4000;
  const StateSpace s = scale_states(k, o);
  // Scaled l-infinity bounds are 1.
  EXPECT_LT((state_bounds(s, o) - Eigen::VectorXd::Ones(3)).cwiseAbs().maxCoeff(), 1e-9);
  // |y| <= 1 (worst-case sign sequence for state 0) keeps the scaled states within 1.
  Eigen::VectorXd x = Eigen::VectorXd::Zero(3);
  std::uniform_real_distribution<double> ud(-1.0, 1.0);
  for (int i = 0; i < 3000; ++i) {
    x = s.A() * x + s.B() * ud(rng);
    EXPECT_LE(x.cwiseAbs().maxCoeff(), 1.0 + 1e-9);
  }
  o.rule = StateScaling::L2;
  const StateSpace s2 = scale_states(k, o);
  EXPECT_LT((state_bounds(s2, o) - Eigen::VectorXd::Ones(3)).cwiseAbs().maxCoeff(), 1e-9);
  // Transfer function unchanged.
  EXPECT_LT(std::abs(s2.evaluate({0.3, 0.4})(0, 0) - k.evaluate({0.3, 0.4})(0, 0)), 1e-10);
}

}  // namespace
}  // namespace keel
