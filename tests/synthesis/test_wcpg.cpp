// WCPG enclosures (synthesis/wcpg.hpp) against closed forms and a 10^6-step long-double brute
// force, and certified fixed-point formats against the bit-exact simulator (worst-case and
// random inputs at the bound, formats one bit narrower) and the generated C.
#include "synthesis/wcpg.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "codegen_util.hpp"
#include "loop_util.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/codegen.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/transfer_function.hpp"
#include "test_util.hpp"

// Helpers live in a named namespace: the tests of this folder share unity units.
namespace keel {
namespace wcpg_test {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr long kBruteSteps = 1'000'000;
constexpr double kUld = 0x1p-64;  // long double (x87 extended) unit roundoff

// sum_{k < kBruteSteps} |C A^k B| + |D| by plain iteration in long double, and `tiny`, a bound
// on its own rounding: recursive summation of N non-negative terms is off by at most
// N u S (Higham (4.4)); the N matrix products perturb A^k B by at most k (n + 1) u kappa |..|
// relative to first order, kappa the condition number of the eigenvector matrix (the error of
// one product, amplified by at most kappa through the later powers), summed over k:
// tiny = (N + (n + 1) N kappa) u S, with a factor 4 of safety. (A first-order estimate: the
// brute force is the test's independent check, the enclosure is what is rigorous.)
struct Brute {
  MatrixXd sum;
  MatrixXd tiny;
};

Brute brute_force(const StateSpace& sys) {
  using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  const Index n = sys.order();
  const MatL A = sys.A().cast<long double>(), C = sys.C().cast<long double>();
  MatL V = sys.B().cast<long double>();
  MatL S = sys.D().cast<long double>().cwiseAbs();
  for (long k = 0; k < kBruteSteps; ++k) {
    S += (C * V).cwiseAbs();
    V = A * V;
  }
  double kappa = 1.0;
  if (n > 0) {
    Eigen::EigenSolver<MatrixXd> es(sys.A());
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(es.eigenvectors());
    kappa = svd.singularValues()(0) / svd.singularValues()(n - 1);
  }
  Brute b{S.cast<double>(), MatrixXd()};
  const double N = static_cast<double>(kBruteSteps);
  b.tiny = 4.0 * (N + static_cast<double>(n + 1) * N * kappa) * kUld * b.sum.array() + 1e-300;
  return b;
}

// Enclosure check against the brute force: brute in [lower - tiny, upper + tiny], and width
// below epsilon relative (or the entry negligible, see WcpgOptions).
void check_against_brute(const StateSpace& sys, const std::string& name, double eps = 1e-6) {
  WcpgOptions o;
  o.epsilon = eps;
  const auto t0 = std::chrono::steady_clock::now();
  const WcpgResult r = wcpg(sys, o);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.established()) << name << ": " << r.reason;
  const Brute b = brute_force(sys);
  double widest = 0.0, worst_tiny = 0.0;
  const double big = r.lower.maxCoeff();
  for (Index i = 0; i < r.lower.rows(); ++i) {
    for (Index j = 0; j < r.lower.cols(); ++j) {
      EXPECT_LE(r.lower(i, j), r.upper(i, j)) << name;
      EXPECT_GE(b.sum(i, j), r.lower(i, j) - b.tiny(i, j)) << name << " (" << i << "," << j << ")";
      EXPECT_LE(b.sum(i, j), r.upper(i, j) + b.tiny(i, j)) << name << " (" << i << "," << j << ")";
      const double w = r.upper(i, j) - r.lower(i, j);
      if (r.upper(i, j) > eps * big) {
        EXPECT_LE(w, eps * r.lower(i, j)) << name;
        widest = std::max(widest, w / r.lower(i, j));
      }
      worst_tiny = std::max(worst_tiny, b.tiny(i, j) / std::max(b.sum(i, j), 1e-300));
    }
  }
  std::printf(
      "[wcpg] %-22s n=%ld %ldx%ld rho=%.6f basis=%s N=%ld rel.width=%.3g (eps %.0e) "
      "brute tiny/sum=%.2g time=%.3f s\n",
      name.c_str(), static_cast<long>(sys.order()), static_cast<long>(sys.outputs()),
      static_cast<long>(sys.inputs()), r.spectral_radius, r.basis.c_str(), r.terms, widest, eps,
      worst_tiny, secs);
}

StateSpace first_order(double a, double b, double c) {
  return StateSpace(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                    MatrixXd::Constant(1, 1, c), MatrixXd::Zero(1, 1), 0.01);
}

TEST(Wcpg, FirstOrderClosedForm) {
  constexpr double u = 0x1p-53;
  for (const double a : {0.5, -0.5, 0.9, -0.999, 0.999, 0.0, 0.99999}) {
    const double b = 3.0, c = -0.7;
    const WcpgResult r = wcpg(first_order(a, b, c));
    ASSERT_TRUE(r.established()) << a << ": " << r.reason;
    // |c b| / (1 - |a|): 1 - |a| is exact (Sterbenz), the product and the quotient are each off
    // by at most u relative in double.
    const double closed = std::abs(c * b) / (1.0 - std::abs(a));
    EXPECT_LE(r.lower(0, 0), closed * (1 + 3 * u)) << a;
    EXPECT_GE(r.upper(0, 0), closed * (1 - 3 * u)) << a;
    EXPECT_LE(r.upper(0, 0) - r.lower(0, 0), 1e-8 * r.lower(0, 0)) << a;
  }
}

TEST(Wcpg, ExactSmallExamples) {
  // Diagonal, positive terms: W = 1/(1 - 1/2) + 1/(1 - 1/4) = 2 + 4/3 = 10/3 (+ |D| = 1/2).
  const StateSpace diag((MatrixXd(2, 2) << 0.5, 0, 0, 0.25).finished(), MatrixXd::Ones(2, 1),
                        MatrixXd::Ones(1, 2), MatrixXd::Constant(1, 1, -0.5), 1.0);
  const WcpgResult r = wcpg(diag);
  ASSERT_TRUE(r.established()) << r.reason;
  EXPECT_LE(r.lower(0, 0), 10.0 / 3.0 + 0.5);
  EXPECT_GE(r.upper(0, 0), 10.0 / 3.0 + 0.5);
  // A pure delay chain (nilpotent A): W = sum of |C A^k B| over 3 terms = 1 + 2 + 4, and the
  // static gain alone.
  MatrixXd Ash = MatrixXd::Zero(3, 3);
  Ash(1, 0) = 1;
  Ash(2, 1) = 1;
  const StateSpace chain(Ash, (MatrixXd(3, 1) << 1, 0, 0).finished(),
                         (MatrixXd(1, 3) << 1, -2, 4).finished(), MatrixXd::Zero(1, 1), 1.0);
  const WcpgResult rc = wcpg(chain);
  ASSERT_TRUE(rc.established()) << rc.reason;
  EXPECT_LE(rc.lower(0, 0), 7.0);
  EXPECT_GE(rc.upper(0, 0), 7.0);
  // A Jordan block (not diagonalizable: the original basis takes over): C A^k B = a^k + k a^(k-1)
  // > 0, W = 1 / (1 - a) + 1 / (1 - a)^2 = 8 + 64 for a = 7/8.
  const StateSpace jordan((MatrixXd(2, 2) << 0.875, 1, 0, 0.875).finished(), MatrixXd::Ones(2, 1),
                          (MatrixXd(1, 2) << 1, 0).finished(), MatrixXd::Zero(1, 1), 1.0);
  const WcpgResult rj = wcpg(jordan);
  ASSERT_TRUE(rj.established()) << rj.reason;
  EXPECT_EQ(rj.basis, "original");
  EXPECT_LE(rj.lower(0, 0), 72.0);
  EXPECT_GE(rj.upper(0, 0), 72.0);
  EXPECT_LE(rj.upper(0, 0) - rj.lower(0, 0), 1e-8 * 72.0);
  const WcpgResult rg = wcpg(StateSpace::gain((MatrixXd(2, 1) << -2, 3).finished(), 1.0));
  ASSERT_TRUE(rg.established());
  EXPECT_EQ(rg.lower(1, 0), 3.0);
  EXPECT_EQ(rg.upper(0, 0), 2.0);
}

TEST(Wcpg, ContainsBruteForceSisoAndNearUnitRadius) {
  check_against_brute(first_order(0.999, 1.0, 1.0), "first-order 0.999");
  // Lightly damped pair at radius 0.999.
  const double rho = 0.999, th = 0.3;
  const MatrixXd R =
      rho * (MatrixXd(2, 2) << std::cos(th), -std::sin(th), std::sin(th), std::cos(th)).finished();
  check_against_brute(
      StateSpace(R, (MatrixXd(2, 1) << 1, 0.5).finished(), (MatrixXd(1, 2) << 0.3, -1).finished(),
                 MatrixXd::Constant(1, 1, 0.1), 0.01),
      "pair 0.999");
  // Poles 0.999 and 0.5 in a random basis.
  std::mt19937 rng(3);
  const MatrixXd T = test::random_matrix(rng, 2, 2) + 2 * MatrixXd::Identity(2, 2);
  const MatrixXd Ad = T * (MatrixXd(2, 2) << 0.999, 0, 0, 0.5).finished() * T.inverse();
  check_against_brute(StateSpace(Ad, MatrixXd::Ones(2, 1), (MatrixXd(1, 2) << 1, -1).finished(),
                                 MatrixXd::Zero(1, 1), 0.01),
                      "0.999+0.5 similar");
  const StateSpace siso = discretize(test::random_system(rng, 4, 1, 1, true, true), 0.1);
  check_against_brute(siso, "random siso n=4");
}

TEST(Wcpg, ContainsBruteForceMimo) {
  std::mt19937 rng(11);
  check_against_brute(discretize(test::random_system(rng, 4, 2, 3, true, true), 0.05),
                      "random mimo 4 3x2");
  check_against_brute(discretize(test::random_system(rng, 6, 3, 2, true, false), 0.2),
                      "random mimo 6 2x3");
  check_against_brute(
      discretize(test::random_system(rng, 3, 2, 2, true, true), 0.05, Discretization::Tustin),
      "random mimo tustin", 1e-9);
}

StateSpace uh60_tustin() {
  return discretize(test::uh60_companion_controller(), 0.01, Discretization::Tustin);
}

// The UH-60 controller k (s + b)^2 / (s (s + 50)^2) with its integrator made a lag at
// 0.05 rad/s, k (s + b)^2 / ((s + 0.05) (s + 50)^2), companion form, Tustin at h = 0.01 s:
// a Schur-stable controller with a pole at about 0.9995 (the controller itself has a pole at
// z = 1, so its WCPG is infinite).
StateSpace uh60_leaky_tustin() {
  const double b = 2.0, k = 2500.0 / (b * b);
  const TransferFunction tf({k, 2.0 * b * k, b * b * k}, {1.0, 100.05, 2505.0, 125.0});
  return discretize(controllable_companion(tf), 0.01, Discretization::Tustin);
}

// The UH-60 closed loop (plant ZOH, companion controller Tustin, h = 0.01 s): from a disturbance
// at the plant input to the plant outputs and the controller states.
StateSpace uh60_closed_loop() {
  const StateSpace P = discretize(models::uh60_plant(), 0.01);
  const StateSpace K = uh60_tustin();
  const ClosedLoop cl = form_closed_loop(P, K);
  const Index np = P.order(), nc = K.order(), n = np + nc;
  MatrixXd B = MatrixXd::Zero(n, P.inputs());
  B.topRows(np) = P.B();
  MatrixXd C = MatrixXd::Zero(P.outputs() + nc, n);
  C.topLeftCorner(P.outputs(), np) = P.C();
  C.bottomRightCorner(nc, nc).setIdentity();
  return StateSpace(cl.A_cl(), B, C, MatrixXd::Zero(C.rows(), B.cols()), 0.01);
}

TEST(Wcpg, ContainsBruteForceUh60) {
  // Spectral radius 0.99965 with an ill-conditioned eigenvector basis (and a strongly non-normal
  // Schur form): binary64 gets to about 3e-5 relative, so 1e-4 is asked; 1e-6 is refused.
  check_against_brute(uh60_closed_loop(), "uh60 closed loop", 1e-4);
  WcpgOptions fine;
  fine.epsilon = 1e-6;
  const WcpgResult refused = wcpg(uh60_closed_loop(), fine);
  EXPECT_EQ(refused.status, WcpgStatus::NotEstablished);
  std::printf("[wcpg] uh60 closed loop at 1e-6: %s\n", refused.reason.c_str());
  EXPECT_TRUE((refused.lower.array() <= refused.upper.array()).all());
  check_against_brute(uh60_leaky_tustin(), "uh60 leaky controller");
  // The controller itself integrates: no finite WCPG is claimed for any of its forms.
  for (const StateSpace& k :
       {uh60_tustin(), discretize(balanced_realization(test::uh60_companion_controller()).system,
                                  0.01, Discretization::Tustin)}) {
    const WcpgResult r = wcpg(k);
    EXPECT_FALSE(r.established()) << r.reason;
    EXPECT_TRUE(std::isinf(r.upper.maxCoeff())) << r.reason;
    std::printf("[wcpg] uh60 controller (integrator): %s\n", r.reason.c_str());
  }
}

TEST(Wcpg, AbsoluteToleranceAndHonestFailure) {
  WcpgOptions o;
  o.relative = false;
  o.epsilon = 1e-9;
  const WcpgResult r = wcpg(first_order(0.9, 1, 1), o);
  ASSERT_TRUE(r.established());
  EXPECT_LE(r.upper(0, 0) - r.lower(0, 0), 1e-9);
  // Too few terms allowed: the bounds hold but the width is not established.
  o.max_terms = 10;
  const WcpgResult few = wcpg(first_order(0.999, 1, 1), o);
  EXPECT_EQ(few.status, WcpgStatus::NotEstablished);
  EXPECT_EQ(few.reason.rfind("not established", 0), 0u) << few.reason;
  EXPECT_LE(few.lower(0, 0), 1000.0 * (1 + 1e-12));
  EXPECT_GE(few.upper(0, 0), 1000.0 * (1 - 1e-12));
  // Unstable and marginally stable: undefined, with the reason.
  for (const double a : {1.0, -1.5}) {
    const WcpgResult u = wcpg(first_order(a, 1, 1));
    EXPECT_EQ(u.status, WcpgStatus::Undefined);
    EXPECT_NE(u.reason.find("not Schur stable"), std::string::npos) << u.reason;
    EXPECT_TRUE(std::isinf(u.upper(0, 0)));
  }
}

TEST(Wcpg, RejectsBadInput) {
  const StateSpace sys = first_order(0.5, 1, 1);
  WcpgOptions o;
  o.epsilon = 0.0;
  EXPECT_THROW(wcpg(sys, o), InvalidArgument);
  o.epsilon = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(wcpg(sys, o), InvalidArgument);
  o = WcpgOptions{};
  o.max_terms = 0;
  EXPECT_THROW(wcpg(sys, o), InvalidArgument);
  const StateSpace continuous(MatrixXd::Constant(1, 1, -1), MatrixXd::Ones(1, 1),
                              MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1));
  EXPECT_THROW(wcpg(continuous), InvalidArgument);
  // Certified formats.
  const StateSpace k = uh60_tustin();
  const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, 16));
  CertifiedFormatOptions co;
  co.y_bound = 0.0;
  EXPECT_THROW(certified_signal_formats(q, co), InvalidArgument);
  co.y_bound = -1.0;
  EXPECT_THROW(certified_signal_formats(q, co), InvalidArgument);
  co.y_bound = 1.0;
  co.word_length = 40;
  EXPECT_THROW(certified_signal_formats(q, co), InvalidArgument);
  co.word_length = 16;
  QuantizedRealization wrong = q;
  wrong.A = MatrixXi64::Zero(1, 1);
  EXPECT_THROW(certified_signal_formats(wrong, co), InvalidArgument);
  const StateSpace unstable = first_order(1.5, 1, 1);
  EXPECT_THROW(certified_signal_formats(
                   quantize_realization(unstable, coefficient_formats(unstable, 16)), co),
               InvalidArgument);
  // Per-signal formats of the wrong size.
  SignalFormats s = signal_formats(k, 16, 1.0);
  s.x_each.assign(static_cast<std::size_t>(k.order() + 1), s.x);
  EXPECT_THROW(FixedPointController(q, s), InvalidArgument);
}

// ---------------------------------------------------------------- certified formats

// The worst-case input for `target` at time T = steps - 1: y_j[t] = Y sign(h_j[lag(t)]), the
// sign of the time-reversed impulse response. For a state, x[T] sums A^(T-1-t) B y[t]; for an
// output, u[T] sums D y[T] and C A^(T-1-t) B y[t].
std::vector<VectorXd> worst_case_input(const StateSpace& K, Index target, long steps, double Y) {
  const Index n = K.order(), p = K.inputs();
  // h_state[k] = (A^k B)_target; h_out[0] = D, h_out[k] = (C A^(k-1) B).
  std::vector<VectorXd> h(static_cast<std::size_t>(steps), VectorXd::Zero(p));
  MatrixXd V = K.B();
  for (long k = 0; k < steps; ++k) {
    if (target < n) {
      h[k] = V.row(target).transpose();
    } else if (k == 0) {
      h[k] = K.D().row(target - n).transpose();
    } else {
      h[k] = (K.C() * V).row(target - n).transpose();
    }
    if (target < n || k >= 1) V = K.A() * V;
  }
  std::vector<VectorXd> y(static_cast<std::size_t>(steps), VectorXd::Zero(p));
  const long T = steps - 1;
  for (long t = 0; t <= T; ++t) {
    const long lag = target < n ? T - 1 - t : T - t;  // index into h
    if (lag < 0) continue;
    for (Index j = 0; j < p; ++j) y[t][j] = h[lag][j] >= 0 ? Y : -Y;
  }
  return y;
}

struct RunStats {
  long saturations = 0;
  std::vector<long> state, output;  // saturations per signal
  VectorXd peak;                    // max |value| per signal (states, then outputs), in units
};

RunStats run(const QuantizedRealization& q, const SignalFormats& s,
             const std::vector<VectorXd>& y) {
  FixedPointController sim(q, s);
  const Index n = q.A.rows(), m = q.C.rows();
  RunStats st;
  st.peak = VectorXd::Zero(n + m);
  for (const VectorXd& yk : y) {
    const VectorXd u = sim.step(yk);
    for (Index i = 0; i < n; ++i) {
      const double v =
          std::ldexp(static_cast<double>(sim.state()[i]), -s.x_format(i).fractional_bits);
      st.peak[i] = std::max(st.peak[i], std::abs(v));
    }
    for (Index i = 0; i < m; ++i) st.peak[n + i] = std::max(st.peak[n + i], std::abs(u[i]));
  }
  st.saturations = sim.saturations();
  st.state = sim.state_saturations();
  st.output = sim.output_saturations();
  return st;
}

// Certified formats never saturate on worst-case and random inputs at the bound; for each
// signal, the formats with that signal one bit narrower (MSB - 1) are also run on its worst
// case. Returns the number of signals whose narrower format overflowed.
int check_certified(const StateSpace& K, int W, double Y, Rounding rounding,
                    const std::string& name, long steps = 100'000) {
  const QuantizedRealization q = quantize_realization(K, coefficient_formats(K, W), rounding);
  CertifiedFormatOptions o;
  o.word_length = W;
  o.y_bound = Y;
  o.rounding = rounding;
  const auto t0 = std::chrono::steady_clock::now();
  const CertifiedFormats cf = certified_signal_formats(q, o);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Index n = K.order(), m = K.outputs();
  std::printf("[certified] %s W=%d Y=%g: %d iterations, %.3f s, WCPG %s N=%ld; state MSB:",
              name.c_str(), W, Y, cf.iterations, secs, cf.wcpg.basis.c_str(), cf.wcpg.terms);
  for (int v : cf.state_msb) std::printf(" %d", v);
  std::printf("; output MSB:");
  for (int v : cf.output_msb) std::printf(" %d", v);
  std::printf("; accumulator MSB:");
  for (int v : cf.state_accumulator_msb) std::printf(" %d", v);
  std::printf(" |");
  for (int v : cf.output_accumulator_msb) std::printf(" %d", v);
  std::printf("\n");
  // Bounds are consistent with the formats: bound <= max value, and the LSB is MSB - W + 1.
  for (Index i = 0; i < n; ++i) {
    EXPECT_LE(cf.state_bound[i], cf.signals.x_format(i).max_value());
    EXPECT_EQ(cf.state_msb[i], W - 1 - cf.signals.x_format(i).fractional_bits);
  }
  for (Index i = 0; i < m; ++i) EXPECT_LE(cf.output_bound[i], cf.signals.u_format(i).max_value());

  int narrower_overflows = 0;
  for (Index target = 0; target < n + m; ++target) {
    const std::vector<VectorXd> y = worst_case_input(q.values, target, steps, Y);
    const RunStats ok = run(q, cf.signals, y);
    EXPECT_EQ(ok.saturations, 0) << name << " worst case of signal " << target;
    const double bound = target < n ? cf.state_bound[target] : cf.output_bound[target - n];
    // The simulated peak stays within the certified bound (every signal, every run).
    for (Index i = 0; i < n + m; ++i) {
      EXPECT_LE(ok.peak[i], i < n ? cf.state_bound[i] : cf.output_bound[i - n]) << name << " " << i;
    }
    SignalFormats narrow = cf.signals;
    FixedPointFormat& f = target < n ? narrow.x_each[target] : narrow.u_each[target - n];
    ++f.fractional_bits;  // MSB one lower, LSB one lower
    long hit = 0;
    try {
      const RunStats bad = run(q, narrow, y);
      hit = target < n ? bad.state[target] : bad.output[target - n];
    } catch (const InvalidArgument&) {
      hit = -1;  // the narrower formats do not even fit the accumulator
    }
    if (hit > 0) ++narrower_overflows;
    std::printf(
        "[certified] %s signal %ld (%s %ld): worst-case peak / certified bound %.4f, %ld "
        "saturations; one bit narrower: %ld saturations of that signal\n",
        name.c_str(), static_cast<long>(target), target < n ? "x" : "u",
        static_cast<long>(target < n ? target : target - n), ok.peak[target] / bound,
        ok.saturations, hit);
  }
  // Random inputs at the bound (random signs of +-Y, and uniform in [-Y, Y]).
  std::mt19937 rng(2025);
  std::bernoulli_distribution coin(0.5);
  std::uniform_real_distribution<double> ud(-Y, Y);
  for (const bool signs : {true, false}) {
    std::vector<VectorXd> y(static_cast<std::size_t>(steps), VectorXd(K.inputs()));
    for (VectorXd& v : y)
      for (Index j = 0; j < v.size(); ++j) v[j] = signs ? (coin(rng) ? Y : -Y) : ud(rng);
    EXPECT_EQ(run(q, cf.signals, y).saturations, 0) << name << " random input";
  }
  return narrower_overflows;
}

TEST(CertifiedFormats, Uh60NeverSaturatesAndOneBitLessOverflows) {
  const int hits =
      check_certified(uh60_leaky_tustin(), 16, 1.0, Rounding::Nearest, "uh60 leaky companion");
  EXPECT_GE(hits, 1);
  // The controller with its integrator: no format can be certified.
  const StateSpace k = uh60_tustin();
  CertifiedFormatOptions o;
  try {
    certified_signal_formats(quantize_realization(k, coefficient_formats(k, 16)), o);
    ADD_FAILURE() << "formats certified for a controller with an integrator";
  } catch (const InvalidArgument& e) {
    std::printf("[certified] uh60 controller (integrator): %s\n", e.what());
  }
}

TEST(CertifiedFormats, MimoAndTruncation) {
  std::mt19937 rng(99);
  const StateSpace k =
      discretize(test::random_system(rng, 4, 2, 3, true, true), 0.05, Discretization::Tustin);
  EXPECT_GE(check_certified(k, 16, 0.5, Rounding::Nearest, "mimo 4 3x2"), 1);
  EXPECT_GE(check_certified(k, 12, 2.0, Rounding::Truncate, "mimo 4 3x2 trunc", 30'000), 1);
}

TEST(CertifiedFormats, UniformFormatsStillWork) {
  // The single-format API is unchanged: uniform formats give the same simulation whether they
  // are given as x/u or spelled out per signal.
  const StateSpace k = uh60_tustin();
  const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, 20));
  const SignalFormats s = signal_formats(k, 20, 0.5);
  SignalFormats each = s;
  each.x_each.assign(static_cast<std::size_t>(k.order()), s.x);
  each.u_each.assign(static_cast<std::size_t>(k.outputs()), s.u);
  FixedPointController a(q, s), b(q, each);
  EXPECT_EQ(a.arithmetic().acc_fractional_bits_state, b.arithmetic().acc_fractional_bits_state);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ud(-0.5, 0.5);
  for (int i = 0; i < 2000; ++i) {
    const VectorXd y = VectorXd::Constant(1, ud(rng));
    ASSERT_EQ(a.step(y), b.step(y));
    ASSERT_EQ(a.state(), b.state());
  }
}

TEST(CertifiedFormats, GeneratedCIsBitExactWithSimulator) {
  using namespace codegen_test;
  if (!have_cc()) GTEST_SKIP() << "no system C compiler (cc)";
  std::mt19937 rng(99);
  const std::vector<std::pair<StateSpace, std::string>> cases = {
      {uh60_leaky_tustin(), "uh60leaky"},
      {discretize(test::random_system(rng, 4, 2, 3, true, true), 0.05, Discretization::Tustin),
       "mimo"}};
  for (const auto& [K, name] : cases) {
    const QuantizedRealization q = quantize_realization(K, coefficient_formats(K, 16));
    CertifiedFormatOptions o;
    o.word_length = 16;
    o.y_bound = 1.0;
    const CertifiedFormats cf = certified_signal_formats(q, o);
    FixedPointController sim(q, cf.signals);
    const fs::path dir = fresh_dir("wcpg_" + name);
    write(dir / "controller.c", generate_fixed_point_c(sim, FixedPointCodeVariant::Int32, "ctl"));
    write(dir / "main.c", fixed_main("int32_t", K.inputs(), K.outputs()));
    // Worst-case input of output 0 followed by random inputs at the bound.
    const long steps = 20'000;
    std::vector<VectorXd> y = worst_case_input(q.values, K.order(), steps / 2, 1.0);
    std::uniform_real_distribution<double> ud(-1.0, 1.0);
    while (static_cast<long>(y.size()) < steps) {
      VectorXd v(K.inputs());
      for (Index j = 0; j < v.size(); ++j) v[j] = ud(rng);
      y.push_back(v);
    }
    std::ostringstream in;
    in << steps << "\n";
    std::vector<VectorXi64> yi;
    for (const VectorXd& v : y) {
      VectorXi64 q_in(v.size());
      for (Index j = 0; j < v.size(); ++j) {
        q_in[j] = quantize_value(v[j], cf.signals.y, cf.signals.rounding);
        in << q_in[j] << " ";
      }
      in << "\n";
      yi.push_back(q_in);
    }
    write(dir / "input.txt", in.str());
    ASSERT_TRUE(compile_and_run(dir)) << "compile or run failed, see " << (dir / "cc.log");
    std::ifstream out(dir / "output.txt");
    for (long k = 0; k < steps; ++k) {
      const VectorXi64 u = sim.step_integer(yi[k]);
      for (Index j = 0; j < u.size(); ++j) {
        long v = 0;
        ASSERT_TRUE(static_cast<bool>(out >> v)) << name << ": output ended at step " << k;
        ASSERT_EQ(v, u[j]) << name << " step " << k << " output " << j;
      }
    }
    EXPECT_EQ(sim.saturations(), 0);
    fs::remove_all(dir);
  }
}

}  // namespace wcpg_test
}  // namespace keel
