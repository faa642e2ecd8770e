// Exact stability verification: characteristic polynomials of matrices with known spectra and
// against an independent rational Faddeev-LeVerrier recomputation (boost::multiprecision), the
// Routh and Schur-Cohn/Jury tests on textbook polynomials and on the closed-form second- and
// third-order stability regions (boundary points included), agreement with floating point on
// random quantized loops far from the boundary, loops built to sit 2^-45 from the boundary where
// floating point cannot decide, invariants of the rigorous margin, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <boost/multiprecision/cpp_int.hpp>
#include <cmath>
#include <complex>
#include <iostream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "rational_util.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/exact_stability.hpp"
#include "synthesis/finite_precision.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using boost::multiprecision::cpp_int;
using boost::multiprecision::cpp_rational;
using Eigen::Index;
using Eigen::MatrixXd;
using Strings = std::vector<std::string>;

constexpr double kH = 0.05;  // sample time of the discrete cases (s)

// ---- independent exact reference ------------------------------------------------------------

using test::pow2;

// The exact value of a finite double: m 2^(e - 53) with the integer mantissa m.
cpp_rational exact_value(double x) {
  if (x == 0.0) return 0;
  int e = 0;
  const double m = std::frexp(x, &e);
  return cpp_rational(static_cast<long long>(std::ldexp(m, 53))) * pow2(e - 53);
}

std::string to_string(const cpp_rational& q) {
  const cpp_int n = boost::multiprecision::numerator(q), d = boost::multiprecision::denominator(q);
  return d == 1 ? n.str() : n.str() + "/" + d.str();
}

// det(zI - A) by Faddeev-LeVerrier in exact rationals (highest power first): M_0 = 0, c_n = 1,
// M_k = A M_{k-1} + c_{n-k+1} I, c_{n-k} = -tr(A M_k) / k.
Strings faddeev_leverrier(const MatrixXd& A_double) {
  const Index n = A_double.rows();
  using QM = std::vector<std::vector<cpp_rational>>;
  QM A(n, std::vector<cpp_rational>(n)), M(n, std::vector<cpp_rational>(n));
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) A[i][j] = exact_value(A_double(i, j));
  std::vector<cpp_rational> c{1};
  for (Index k = 1; k <= n; ++k) {
    QM next(n, std::vector<cpp_rational>(n));
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j < n; ++j) {
        cpp_rational s = i == j ? c.back() : cpp_rational(0);
        for (Index l = 0; l < n; ++l) s += A[i][l] * M[l][j];
        next[i][j] = s;
      }
    M = std::move(next);
    cpp_rational trace = 0;
    for (Index i = 0; i < n; ++i)
      for (Index l = 0; l < n; ++l) trace += A[i][l] * M[l][i];
    c.push_back(-trace / k);
  }
  Strings out;
  for (const cpp_rational& q : c) out.push_back(to_string(q));
  return out;
}

// ---- helpers --------------------------------------------------------------------------------

// Signed distance to the stability boundary (> 0 stable side).
double distance(std::complex<double> lambda, double h) {
  return h > 0 ? 1.0 - std::abs(lambda) : -lambda.real();
}

double computed_min_distance(const MatrixXd& A, double h) {
  const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(A).eigenvalues();
  double d = std::numeric_limits<double>::infinity();
  for (Index k = 0; k < ev.size(); ++k) d = std::min(d, distance(ev[k], h));
  return d;
}

double computed_min_abs_distance(const MatrixXd& A, double h) {
  const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(A).eigenvalues();
  double d = std::numeric_limits<double>::infinity();
  for (Index k = 0; k < ev.size(); ++k) d = std::min(d, std::abs(distance(ev[k], h)));
  return d;
}

// Condition number of the computed eigenvector matrix (2-norm).
double eigenvector_condition(const MatrixXd& A) {
  const Eigen::MatrixXcd V = Eigen::EigenSolver<MatrixXd>(A).eigenvectors();
  const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXcd>(V).singularValues();
  return s(0) / s(s.size() - 1);
}

// P U P^T for a random permutation P (exact: it only moves entries).
MatrixXd permuted(const MatrixXd& U, std::mt19937& rng) {
  std::vector<Index> p(U.rows());
  std::iota(p.begin(), p.end(), Index{0});
  std::shuffle(p.begin(), p.end(), rng);
  MatrixXd Z(U.rows(), U.cols());
  for (Index i = 0; i < U.rows(); ++i)
    for (Index j = 0; j < U.cols(); ++j) Z(p[i], p[j]) = U(i, j);
  return Z;
}

MatrixXd companion(const std::vector<double>& monic) {  // z^n + monic[1] z^(n-1) + ...
  const Index n = static_cast<Index>(monic.size()) - 1;
  MatrixXd C = MatrixXd::Zero(n, n);
  for (Index j = 0; j < n; ++j) C(0, j) = -monic[j + 1];
  for (Index i = 1; i < n; ++i) C(i, i - 1) = 1.0;
  return C;
}

// The loop with plant B_p = C_p = I (np states, np inputs and outputs) whose A_cl is exactly Z:
// A_cl = [A_p + D_c, C_c; B_c, A_c] with A_p = D_c = Z11 / 2 (halving is exact).
ClosedLoop loop_with_matrix(const MatrixXd& Z, Index np, double h) {
  const Index nc = Z.rows() - np;
  const MatrixXd I = MatrixXd::Identity(np, np);
  const MatrixXd half = 0.5 * Z.topLeftCorner(np, np);
  const StateSpace plant(half, I, I, MatrixXd::Zero(np, np), h);
  const StateSpace controller(Z.bottomRightCorner(nc, nc), Z.bottomLeftCorner(nc, np),
                              Z.topRightCorner(np, nc), half, h);
  return form_closed_loop(plant, controller);
}

// ---- (a) closed forms -----------------------------------------------------------------------

TEST(ExactStability, CharacteristicPolynomialsOfKnownMatrices) {
  // Diagonal: (z - 1/2)(z + 1/4)(z - 3) = z^3 - 13/4 z^2 + 5/8 z + 3/8.
  MatrixXd D = MatrixXd::Zero(3, 3);
  D.diagonal() << 0.5, -0.25, 3.0;
  EXPECT_EQ(exact_characteristic_polynomial(D), (Strings{"1", "-13/4", "5/8", "3/8"}));
  // Companion of z^3 + 2 z^2 - 5 z + 7 (already Hessenberg), and the same permuted (pivoting).
  const MatrixXd C = companion({1, 2, -5, 7});
  EXPECT_EQ(exact_characteristic_polynomial(C), (Strings{"1", "2", "-5", "7"}));
  std::mt19937 rng(3);
  EXPECT_EQ(exact_characteristic_polynomial(permuted(C, rng)), (Strings{"1", "2", "-5", "7"}));
  // Dense integer matrices, by trace / principal minors / determinant.
  MatrixXd T(3, 3);
  T << 2, 1, 0, 1, 3, 1, 0, 1, 4;  // trace 9, minors 5 + 8 + 11, det 18
  EXPECT_EQ(exact_characteristic_polynomial(T), (Strings{"1", "-9", "24", "-18"}));
  MatrixXd S(3, 3);
  S << 1, 2, 3, 0, 4, 5, 6, 0, 7;  // zero subdiagonal pivot: rows 1 and 2 swap
  EXPECT_EQ(exact_characteristic_polynomial(S), (Strings{"1", "-12", "21", "-16"}));
  // Block diagonal (zero subdiagonal in the Hessenberg form): (z^2 - 5z - 2)(z^2 + 3z + 2).
  MatrixXd B = MatrixXd::Zero(4, 4);
  B.topLeftCorner(2, 2) << 1, 2, 3, 4;
  B.bottomRightCorner(2, 2) << 0, 1, -2, -3;
  EXPECT_EQ(exact_characteristic_polynomial(B), (Strings{"1", "-2", "-15", "-16", "-4"}));
  // Non-dyadic doubles are taken exactly: fl(0.1) = 3602879701896397 / 2^55, fl(0.2) = 2 fl(0.1).
  ASSERT_EQ(std::ldexp(3602879701896397.0, -55), 0.1);
  MatrixXd U(2, 2);
  U << 0.1, 5.0, 0.0, 0.2;
  const std::string c1 = "-10808639105689191/36028797018963968";  // -3 fl(0.1)
  const cpp_int m = 3602879701896397;
  const std::string c0 = to_string(cpp_rational(m * m, cpp_int(1) << 109));  // 2 fl(0.1)^2
  EXPECT_EQ(exact_characteristic_polynomial(U), (Strings{"1", c1, c0}));
  // Empty matrix: p = 1.
  EXPECT_EQ(exact_characteristic_polynomial(MatrixXd(0, 0)), (Strings{"1"}));
  const StabilityCertificate e = certify_stability(MatrixXd(0, 0), kH);
  EXPECT_TRUE(e.stable);
  EXPECT_EQ(e.degree, 0);
  EXPECT_EQ(e.characteristic_polynomial, (std::vector<double>{1.0}));
}

TEST(ExactStability, DisplayedCoefficientsAreTheNearestDoubles) {
  // IEEE addition and multiplication round the exact result to nearest, so the displayed
  // coefficients of (z - a)(z - b) are exactly -(a + b) and a * b computed in double, including
  // overflow to inf and underflow to 0.
  for (const auto& [a, b] : std::vector<std::pair<double, double>>{
           {0.1, 0.2}, {1.0 / 3.0, 2.0 / 7.0}, {1e300, 1e300}, {1e-300, 3e-300}, {-1e308, 7.5}}) {
    MatrixXd D = MatrixXd::Zero(2, 2);
    D.diagonal() << a, b;
    const StabilityCertificate c = certify_stability(D, kH);
    EXPECT_EQ(c.characteristic_polynomial, (std::vector<double>{1.0, -(a + b), a * b}))
        << a << " " << b;
    EXPECT_EQ(c.stable, std::abs(a) < 1 && std::abs(b) < 1);
  }
  // Extreme scales: the computed eigenpairs of a diagonal matrix are (nearly) exact, so r is tiny
  // and the enclosure proves instability; no overflow in the bounds.
  MatrixXd D = MatrixXd::Zero(2, 2);
  D.diagonal() << 1e300, 1e-300;
  const StabilityCertificate c = certify_stability(D, kH);
  EXPECT_FALSE(c.stable);
  EXPECT_LT(c.eigenvalue_error_bound, 1e-200);
  EXPECT_TRUE(c.floating_point_decides);
  EXPECT_EQ(c.fp_distance, 1.0 - 1e300);
}

TEST(ExactStability, CharacteristicPolynomialMatchesFaddeevLeverrier) {
  // Random dense matrices of full-precision doubles (and a few with exact zeros), compared as
  // exact reduced fractions with an independent algorithm and library.
  std::mt19937 rng(11);
  std::bernoulli_distribution zero(0.3);
  for (int trial = 0; trial < 12; ++trial) {
    const Index n = 1 + trial % 6;
    MatrixXd A = test::random_matrix(rng, n, n);
    if (trial % 2 == 1)
      for (Index i = 0; i < n; ++i)
        for (Index j = 0; j < n; ++j)
          if (zero(rng)) A(i, j) = 0.0;
    EXPECT_EQ(exact_characteristic_polynomial(A), faddeev_leverrier(A)) << "trial " << trial;
  }
}

TEST(ExactStability, RouthHurwitzOnTextbookPolynomials) {
  // Ogata, Modern Control Engineering (Routh's stability criterion): s^4 + 2s^3 + 3s^2 + 4s + 5
  // has first column 1, 2, 1, -6, 5: two roots in the right half plane.
  EXPECT_FALSE(routh_hurwitz_stable({1, 2, 3, 4, 5}));
  EXPECT_TRUE(routh_hurwitz_stable({1, 6, 11, 6}));  // (s+1)(s+2)(s+3)
  EXPECT_FALSE(routh_hurwitz_stable({1, 3, 2, 0}));  // s (s+1)(s+2): root s = 0
  EXPECT_FALSE(routh_hurwitz_stable({1, 1, 1, 1}));  // (s+1)(s^2+1): roots +-j
  EXPECT_FALSE(routh_hurwitz_stable({1, 0, 1}));     // s^2 + 1
  EXPECT_FALSE(routh_hurwitz_stable({1, 0}));        // s
  EXPECT_FALSE(routh_hurwitz_stable({1, 1, 2, 8}));  // first column 1, 1, -6, 8
  EXPECT_TRUE(routh_hurwitz_stable({-2, -4, -2}));   // -2 (s+1)^2: sign of c[0] irrelevant
  EXPECT_TRUE(routh_hurwitz_stable({3}));            // degree 0
  // The same verdicts through matrices: s = 0, s = +-j on the boundary are not stable.
  EXPECT_FALSE(certify_stability(MatrixXd::Zero(1, 1), 0.0).stable);
  MatrixXd J(2, 2);
  J << 0, -1, 1, 0;
  EXPECT_FALSE(certify_stability(J, 0.0).stable);
  EXPECT_TRUE(certify_stability(companion({1, 6, 11, 6}), 0.0).stable);
  EXPECT_EQ(certify_stability(J, 0.0).method, "Routh-Hurwitz");
  // Closed-form Hurwitz regions on a grid of quarter-integers (exact in double), boundaries
  // included: s^2 + a1 s + a0 iff a1 > 0, a0 > 0; s^3 + a2 s^2 + a1 s + a0 iff a2 > 0, a0 > 0,
  // a2 a1 > a0.
  int stable3 = 0, total3 = 0;
  for (int i = -4; i <= 8; ++i)
    for (int j = -4; j <= 8; ++j) {
      const double a1 = i / 4.0, a0 = j / 4.0;
      EXPECT_EQ(routh_hurwitz_stable({1, a1, a0}), a1 > 0 && a0 > 0) << a1 << " " << a0;
      for (int k = -2; k <= 8; ++k) {
        const double a2 = k / 4.0;
        const bool expected = a2 > 0 && a0 > 0 && a2 * a1 > a0;
        EXPECT_EQ(routh_hurwitz_stable({1, a2, a1, a0}), expected) << a2 << " " << a1 << " " << a0;
        stable3 += expected, ++total3;
      }
    }
  EXPECT_GT(stable3, 100);
  EXPECT_GT(total3 - stable3, 100);
}

TEST(ExactStability, SchurCohnJuryOnTextbookPolynomials) {
  // Ogata, Discrete-Time Control Systems (Jury test): z^4 - 1.2 z^3 + 0.07 z^2 + 0.3 z - 0.08,
  // roots 0.5, 0.8, 0.4, -0.5 (the doubles move them by ~1e-16): stable.
  EXPECT_TRUE(schur_cohn_stable({1, -1.2, 0.07, 0.3, -0.08}));
  EXPECT_FALSE(schur_cohn_stable({1, -1.5, 0.5}));    // (z - 1)(z - 1/2): root z = 1
  EXPECT_FALSE(schur_cohn_stable({1, 0.75, -0.25}));  // (z + 1)(z - 1/4): root z = -1
  EXPECT_FALSE(schur_cohn_stable({1, 0, 1}));         // z^2 + 1: roots +-j
  EXPECT_TRUE(schur_cohn_stable({1, 0.5, 0.5}));      // |z|^2 = 1/2
  EXPECT_TRUE(schur_cohn_stable({2}));                // degree 0
  // (z - r)(z + 1/2) = z^2 + (1/2 - r) z - r/2 with r = 1 -+ 2^-50 (coefficients exact doubles).
  const double t = std::ldexp(1.0, -50);
  EXPECT_TRUE(schur_cohn_stable({1, -0.5 + t, -0.5 + t / 2}));
  EXPECT_FALSE(schur_cohn_stable({1, -0.5 - t, -0.5 - t / 2}));
  // Through matrices: z = 1, z = -1, z = +-j are not stable; the method is named.
  MatrixXd D = MatrixXd::Zero(2, 2);
  D.diagonal() << 1.0, 0.5;
  EXPECT_FALSE(certify_stability(D, kH).stable);
  D.diagonal() << -1.0, 0.5;
  EXPECT_FALSE(certify_stability(D, kH).stable);
  MatrixXd J(2, 2);
  J << 0, -1, 1, 0;
  EXPECT_FALSE(certify_stability(J, kH).stable);
  EXPECT_TRUE(certify_stability(0.5 * J, kH).stable);
  EXPECT_EQ(certify_stability(J, kH).method, "Schur-Cohn/Jury");
  // The second-order stability triangle (Jury 1964): z^2 + a1 z + a0 is Schur stable iff
  // |a0| < 1, 1 + a1 + a0 > 0 and 1 - a1 + a0 > 0; grid of eighths, boundaries included.
  int stable = 0, total = 0;
  for (int i = -20; i <= 20; ++i)
    for (int j = -10; j <= 10; ++j) {
      const double a1 = i / 8.0, a0 = j / 8.0;
      const bool expected = std::abs(a0) < 1 && 1 + a1 + a0 > 0 && 1 - a1 + a0 > 0;
      EXPECT_EQ(schur_cohn_stable({1, a1, a0}), expected) << a1 << " " << a0;
      stable += expected, ++total;
    }
  EXPECT_GT(stable, 100);
  EXPECT_GT(total - stable, 100);
}

// ---- (b) agreement far from the boundary ----------------------------------------------------

TEST(ExactStability, QuantizedRandomLoopsAgreeWithFloatingPointFarFromBoundary) {
  // Random stable plant/controller pairs (ZOH plant, Tustin controller, h = 0.2 s) whose
  // unquantized loop is stable with a small margin (1e-3 < 1 - max|z| < 0.02), controller
  // coefficients quantized to W bits with the finite-precision module's formats, closed loop
  // formed from the quantized values.
  constexpr double h = 0.2;
  constexpr int kPairs = 24;
  int stable = 0, unstable = 0, unstable_decided = 0, skipped = 0, skipped_stable = 0;
  int defective = 0, skipped_fp_stable = 0;
  double worst_r = 0.0;
  std::mt19937 rng(1000);
  for (int pair = 0, attempts = 0; pair < kPairs; ++attempts) {
    ASSERT_LT(attempts, 5000);
    const Index np = 2 + pair % 2, m = 1 + pair % 2, p = 1 + (pair / 2) % 2,
                nc = 2 + (pair / 4) % 2;
    const StateSpace plant = discretize(test::random_system(rng, np, m, p, true, false), h);
    const StateSpace controller =
        discretize(test::random_system(rng, nc, p, m, true, true), h, Discretization::Tustin);
    const ClosedLoop unquantized = form_closed_loop(plant, controller);
    if (!test::stable_with_margin(unquantized, 1e-3) ||
        test::stable_with_margin(unquantized, 0.02)) {
      continue;
    }
    ++pair;
    for (int W : {3, 4, 5, 6, 8, 10, 12, 16}) {
      const StateSpace q =
          quantize_realization(controller, coefficient_formats(controller, W)).values;
      const ClosedLoop loop = form_closed_loop(plant, q);
      const StabilityCertificate c = certify_closed_loop(loop);
      if (computed_min_abs_distance(loop.A_cl(), h) <= 1e-6) {
        ++skipped;
        skipped_stable += c.stable;
        skipped_fp_stable += computed_min_distance(loop.A_cl(), h) > 0;
        continue;
      }
      const bool fp_stable = computed_min_distance(loop.A_cl(), h) > 0;
      EXPECT_EQ(c.stable, fp_stable) << "pair " << pair << " W " << W;
      EXPECT_EQ(c.method, "Schur-Cohn/Jury");
      EXPECT_EQ(c.degree, np + nc);
      EXPECT_TRUE(std::isfinite(c.eigenvalue_error_bound));
      if (fp_stable) {
        ++stable;
        // Bauer-Fike certifies every stable loop whose eigenvector matrix is well conditioned. A
        // coarse grid (W = 3) can make an eigenvalue exactly defective (a Jordan block of the
        // quantized A_c): then r is large and only the exact test decides.
        if (eigenvector_condition(loop.A_cl()) < 1e8) {
          EXPECT_GT(c.margin_lower_bound, 0.0) << "pair " << pair << " W " << W;
          EXPECT_TRUE(c.floating_point_decides);
          worst_r = std::max(worst_r, c.eigenvalue_error_bound);
        } else {
          ++defective;
        }
      } else {
        ++unstable;
        unstable_decided += c.floating_point_decides;
        worst_r = std::max(worst_r, c.eigenvalue_error_bound);
      }
    }
  }
  std::cout << "[ quantized discrete loops ] " << stable + unstable << " kept (" << stable
            << " stable, " << unstable << " unstable, " << unstable_decided
            << " of them proved unstable by the enclosure; " << defective
            << " stable ones with a defective eigenvalue, not certified by the enclosure); "
            << skipped << " skipped within 1e-6 of the boundary (" << skipped_stable
            << " of them exactly stable, " << skipped_fp_stable
            << " computed stable); largest enclosure radius otherwise " << worst_r << "\n";
  RecordProperty("stable", stable);
  RecordProperty("unstable", unstable);
  RecordProperty("defective", defective);
  EXPECT_LE(defective, 2);
  EXPECT_GE(stable + unstable, 50);
  EXPECT_GE(stable, 10);
  EXPECT_GE(unstable, 10);
  EXPECT_EQ(unstable_decided, unstable);
}

TEST(ExactStability, RandomContinuousMatricesAgreeWithFloatingPointFarFromBoundary) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> shift(0.0, 1.6);
  int stable = 0, unstable = 0, skipped = 0;
  for (int trial = 0; trial < 70; ++trial) {
    const Index n = 2 + trial % 8;
    const MatrixXd A = test::random_matrix(rng, n, n) -
                       shift(rng) * std::sqrt(static_cast<double>(n)) * MatrixXd::Identity(n, n);
    if (computed_min_abs_distance(A, 0.0) <= 1e-6) {
      ++skipped;
      continue;
    }
    const bool fp_stable = computed_min_distance(A, 0.0) > 0;
    const StabilityCertificate c = certify_stability(A, 0.0);
    EXPECT_EQ(c.stable, fp_stable) << "trial " << trial;
    EXPECT_TRUE(c.floating_point_decides) << "trial " << trial;
    if (fp_stable) {
      ++stable;
      EXPECT_GT(c.margin_lower_bound, 0.0) << "trial " << trial;
    } else {
      ++unstable;
    }
  }
  std::cout << "[ continuous matrices ] " << stable << " stable, " << unstable << " unstable, "
            << skipped << " skipped\n";
  EXPECT_GE(stable + unstable, 50);
  EXPECT_GE(stable, 10);
  EXPECT_GE(unstable, 10);
}

// ---- (c) loops 2^-45 from the boundary ------------------------------------------------------

// Upper triangular (block triangular for a complex pair) U with a pole pair or a pole exactly
// 2^-45 inside (stable) or outside the boundary, other eigenvalues well inside, and a large random
// strictly upper part (very non-normal); returned as P U P^T.
MatrixXd near_boundary_matrix(std::mt19937& rng, Index n, bool discrete, bool complex_pair,
                              bool stable, double scale) {
  const double t = std::ldexp(1.0, -45);
  std::vector<double> values;  // other eigenvalues: distinct dyadics
  if (discrete) {
    for (int k = -13; k <= 13; ++k)
      if (k != 0) values.push_back(k / 16.0);
  } else {
    for (int k = 1; k <= 16; ++k) values.push_back(-k / 8.0);
  }
  std::shuffle(values.begin(), values.end(), rng);
  std::normal_distribution<double> nd(0.0, scale);
  MatrixXd U = MatrixXd::Zero(n, n);
  for (Index i = 0; i < n; ++i)
    for (Index j = i + 1; j < n; ++j) U(i, j) = nd(rng);
  for (Index i = 0; i < n; ++i) U(i, i) = values[i];
  const Index b = std::uniform_int_distribution<Index>(0, n - 2)(rng);
  if (complex_pair) {
    if (discrete) {
      // [[1/2, -1], [c, 1/2]]: z = 1/2 +- j sqrt(c), |z|^2 = 1/4 + c = 1 -+ 2^-44.
      U(b, b) = U(b + 1, b + 1) = 0.5;
      U(b, b + 1) = -1.0;
      U(b + 1, b) = 0.75 + (stable ? -2 * t : 2 * t);
    } else {
      // [[a, -1], [1, a]]: s = a +- j, a = -+ 2^-45.
      U(b, b) = U(b + 1, b + 1) = stable ? -t : t;
      U(b, b + 1) = -1.0;
      U(b + 1, b) = 1.0;
    }
  } else {
    U(b, b) = discrete ? (stable ? 1.0 - t : 1.0 + t) : (stable ? -t : t);
  }
  return permuted(U, rng);
}

TEST(ExactStability, LoopsWithinTwoToMinus45OfBoundaryNeedTheExactTest) {
  constexpr Index kOrder = 8, kPlantOrder = 3;
  constexpr int kSeeds = 40;
  int total = 0, wrong_side = 0, infinite_r = 0;
  double min_r = std::numeric_limits<double>::infinity(), max_r = 0.0;
  double max_bits = 0;
  for (bool discrete : {true, false})
    for (bool complex_pair : {false, true})
      for (bool truth : {true, false}) {
        int wrong_here = 0;
        for (int seed = 0; seed < kSeeds; ++seed) {
          std::mt19937 rng(static_cast<unsigned>(7919 * seed + 17));
          const double h = discrete ? kH : 0.0;
          const MatrixXd Z = near_boundary_matrix(rng, kOrder, discrete, complex_pair, truth, 30.0);
          const ClosedLoop loop = loop_with_matrix(Z, kPlantOrder, h);
          ASSERT_EQ(loop.A_cl(), Z);
          const StabilityCertificate c = certify_closed_loop(loop);
          const std::string what = std::string(discrete ? "discrete" : "continuous") +
                                   (complex_pair ? " complex pair" : " real pole") +
                                   (truth ? " stable" : " unstable") + " seed " +
                                   std::to_string(seed);
          EXPECT_EQ(c.stable, truth) << what;
          EXPECT_FALSE(c.floating_point_decides) << what << " r " << c.eigenvalue_error_bound;
          EXPECT_GT(c.eigenvalue_error_bound, std::ldexp(1.0, -45)) << what;
          const bool fp_stable = computed_min_distance(Z, h) > 0;
          wrong_here += fp_stable != truth;
          ++total;
          if (std::isinf(c.eigenvalue_error_bound)) {
            ++infinite_r;
          } else {
            min_r = std::min(min_r, c.eigenvalue_error_bound);
            max_r = std::max(max_r, c.eigenvalue_error_bound);
          }
          max_bits = std::max<double>(max_bits, c.max_coefficient_bits);
        }
        std::cout << "[ near boundary ] " << (discrete ? "discrete " : "continuous ")
                  << (complex_pair ? "complex pair " : "real pole ")
                  << (truth ? "stable:   " : "unstable: ") << wrong_here << " of " << kSeeds
                  << " computed on the wrong side\n";
        wrong_side += wrong_here;
      }
  std::cout << "[ near boundary ] " << total << " loops, " << wrong_side
            << " with the plain floating-point verdict wrong; enclosure radius " << min_r << " .. "
            << max_r << " (" << infinite_r << " unbounded); max coefficient bits " << max_bits
            << "\n";
  RecordProperty("wrong_side", wrong_side);
  RecordProperty("loops", total);
  EXPECT_GT(wrong_side, 0);
}

// ---- (d) invariants -------------------------------------------------------------------------

TEST(ExactStability, MarginBoundIsBelowTrueDistanceForKnownSpectra) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const bool discrete = trial % 2 == 0;
    const double h = discrete ? kH : 0.0;
    const Index n = 3 + trial % 5;
    // Known eigenvalues: dyadic reals and one pair 3/8 +- j/2 (|.| = 5/8) or -3/8 +- j/2.
    MatrixXd U = test::random_matrix(rng, n, n).triangularView<Eigen::StrictlyUpper>();
    U *= 0.5 + trial % 3;
    std::vector<std::complex<double>> eig;
    std::vector<double> true_distance;  // exact in double: dyadic values
    for (Index i = 0; i < n; ++i) {
      const double v = discrete ? (i % 2 ? -1.0 : 1.0) * static_cast<double>(1 + i) / 16.0
                                : -static_cast<double>(1 + i) / 8.0;
      U(i, i) = v;
      eig.emplace_back(v, 0.0);
      true_distance.push_back(discrete ? 1.0 - std::abs(v) : -v);
    }
    const double re = discrete ? 0.375 : -0.375;  // pair re +- j/2; |3/8 + j/2| = 5/8
    U(0, 0) = U(1, 1) = re;
    U(0, 1) = -0.5;
    U(1, 0) = 0.5;
    eig[0] = {re, 0.5};
    eig[1] = {re, -0.5};
    true_distance[0] = true_distance[1] = 0.375;  // 1 - 5/8, or -(-3/8)
    const double true_min = *std::min_element(true_distance.begin(), true_distance.end());
    const MatrixXd A = permuted(U, rng);
    const StabilityCertificate c = certify_stability(A, h);
    EXPECT_TRUE(c.stable);
    EXPECT_TRUE(c.floating_point_decides);
    EXPECT_GT(c.margin_lower_bound, 0.0);
    EXPECT_LE(c.margin_lower_bound, true_min);
    EXPECT_GE(c.fp_distance, c.margin_lower_bound);
    // The enclosure holds: each exact eigenvalue is within r of a computed one.
    const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(A).eigenvalues();
    for (const auto& z : eig) {
      double nearest = std::numeric_limits<double>::infinity();
      for (Index k = 0; k < ev.size(); ++k) nearest = std::min(nearest, std::abs(ev[k] - z));
      EXPECT_LE(nearest, c.eigenvalue_error_bound * (1 + 1e-12)) << "trial " << trial;
    }
    // Moving one real eigenvalue outside makes the enclosure prove instability.
    MatrixXd V = U;
    V(n - 1, n - 1) = discrete ? 1.5 : 0.5;
    const StabilityCertificate u = certify_stability(permuted(V, rng), h);
    EXPECT_FALSE(u.stable);
    EXPECT_TRUE(u.floating_point_decides);
    EXPECT_LT(u.margin_lower_bound, 0.0);
  }
}

TEST(ExactStability, ClosedLoopCertificateEqualsMatrixCertificateWhenExact) {
  // Entries k/8 with |k| <= 16: every product and sum of M0 + M1 X M2 is exact in double.
  std::mt19937 rng(21);
  std::uniform_int_distribution<int> k(-16, 16);
  const auto dyadic = [&](Index r, Index c) {
    MatrixXd M(r, c);
    for (Index j = 0; j < c; ++j)
      for (Index i = 0; i < r; ++i) M(i, j) = k(rng) / 8.0;
    return M;
  };
  for (double h : {kH, 0.0}) {
    const StateSpace plant(dyadic(3, 3), dyadic(3, 2), dyadic(2, 3), MatrixXd::Zero(2, 2), h);
    const StateSpace ctrl(dyadic(2, 2), dyadic(2, 2), dyadic(2, 2), dyadic(2, 2), h);
    const ClosedLoop loop = form_closed_loop(plant, ctrl);
    const StabilityCertificate a = certify_closed_loop(loop), b = certify_stability(loop.A_cl(), h);
    EXPECT_EQ(a.stable, b.stable);
    EXPECT_EQ(a.method, b.method);
    EXPECT_EQ(a.degree, 5);
    EXPECT_EQ(a.characteristic_polynomial, b.characteristic_polynomial);
    EXPECT_EQ(a.max_coefficient_bits, b.max_coefficient_bits);
    EXPECT_EQ(a.fp_distance, b.fp_distance);
    EXPECT_EQ(a.eigenvalue_error_bound, b.eigenvalue_error_bound);
    EXPECT_EQ(a.margin_lower_bound, b.margin_lower_bound);
    EXPECT_EQ(a.floating_point_decides, b.floating_point_decides);
  }
}

TEST(ExactStability, ClosedLoopIsCertifiedAsImplementedNotAsRounded) {
  // Plant x+ = 3 u, y = x; static controller u = fl(1/3) y. fl(1/3) = (2^54 - 1) / (3 2^54), so
  // the exact A_cl = 3 fl(1/3) = 1 - 2^-54 (stable), while the double product rounds (tie to
  // even) to 1.0, a pole on the unit circle.
  const double third = 1.0 / 3.0;
  ASSERT_EQ(3.0 * third, 1.0);
  const StateSpace plant(MatrixXd::Zero(1, 1), MatrixXd::Constant(1, 1, 3.0),
                         MatrixXd::Identity(1, 1), MatrixXd::Zero(1, 1), kH);
  const ClosedLoop loop =
      form_closed_loop(plant, StateSpace::gain(MatrixXd::Constant(1, 1, third), kH));
  ASSERT_EQ(loop.A_cl()(0, 0), 1.0);
  const StabilityCertificate exact = certify_closed_loop(loop);
  EXPECT_TRUE(exact.stable);
  // The displayed coefficient -(1 - 2^-54) is a tie between two doubles, rounded to even: -1.
  EXPECT_EQ(exact.characteristic_polynomial, (std::vector<double>{1.0, -1.0}));
  EXPECT_EQ(exact.max_coefficient_bits, 54 + 55);  // (2^54 - 1) / 2^54: 54 + 55 bits
  EXPECT_FALSE(certify_stability(loop.A_cl(), kH).stable);
  // Floating point cannot tell: r covers the 2^-54 gap between the two matrices.
  EXPECT_FALSE(exact.floating_point_decides);
}

TEST(ExactStability, BadInputThrowsInvalidArgument) {
  const auto message = [](auto&& f) {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no InvalidArgument");
  };
  EXPECT_NE(message([] { certify_stability(MatrixXd::Zero(2, 3), kH); }).find("A is 2x3"),
            std::string::npos);
  MatrixXd A = MatrixXd::Identity(2, 2);
  A(1, 0) = std::nan("");
  EXPECT_NE(message([&] { certify_stability(A, kH); }).find("A(1, 0) is not finite"),
            std::string::npos);
  A(1, 0) = std::numeric_limits<double>::infinity();
  EXPECT_NE(message([&] { certify_stability(A, 0.0); }).find("A(1, 0)"), std::string::npos);
  EXPECT_NE(message([] { certify_stability(MatrixXd::Zero(2, 2), -1.0); }).find("sample_time"),
            std::string::npos);
  EXPECT_NE(
      message([] { certify_stability(MatrixXd::Zero(2, 2), std::nan("")); }).find("sample_time"),
      std::string::npos);
  EXPECT_NE(message([] { exact_characteristic_polynomial(MatrixXd::Zero(1, 2)); }).find("A is 1x2"),
            std::string::npos);
  EXPECT_NE(message([] {
              routh_hurwitz_stable({0.0, 1.0});
            }).find("coefficients[0]"),
            std::string::npos);
  EXPECT_NE(message([] { schur_cohn_stable({}); }).find("coefficients"), std::string::npos);
  EXPECT_NE(message([] {
              schur_cohn_stable({1.0, std::nan("")});
            }).find("coefficients[1]"),
            std::string::npos);
  std::mt19937 rng(1);
  const test::PlantController pc = test::random_stable_pair(rng, 2, 1, 1, 2, kH);
  ClosedLoop loop = form_closed_loop(pc.plant, pc.controller);
  ClosedLoop bad = loop;
  bad.M1 = MatrixXd::Zero(3, 3);
  EXPECT_NE(message([&] { certify_closed_loop(bad); }).find("M1"), std::string::npos);
  bad = loop;
  bad.X(0, 0) = std::nan("");
  EXPECT_NE(message([&] { certify_closed_loop(bad); }).find("X(0, 0) is not finite"),
            std::string::npos);
  bad = loop;
  bad.sample_time = -0.1;
  EXPECT_NE(message([&] { certify_closed_loop(bad); }).find("sample_time"), std::string::npos);
}

// ---- (e) timing -----------------------------------------------------------------------------

TEST(ExactStability, TimingOfDenseRandomMatrices) {
  std::mt19937 rng(99);
  for (Index n : {12, 20}) {
    const MatrixXd A = 0.9 / std::sqrt(static_cast<double>(n)) * test::random_matrix(rng, n, n);
    const StabilityCertificate c = certify_stability(A, kH);
    std::cout << "[ timing ] " << n << "x" << n << " dense: " << c.seconds << " s, stable "
              << c.stable << ", max coefficient bits " << c.max_coefficient_bits
              << ", enclosure radius " << c.eigenvalue_error_bound << ", margin bound "
              << c.margin_lower_bound << "\n";
    EXPECT_EQ(c.stable, computed_min_distance(A, kH) > 0);
    RecordProperty("seconds_" + std::to_string(n), std::to_string(c.seconds));
  }
}

}  // namespace
}  // namespace keel
