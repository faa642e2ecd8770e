// CARE / DARE / LQR checked against closed forms, independent residuals and equivalent problems.
#include "synthesis/riccati.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "base/error.hpp"
#include "synthesis/lyapunov.hpp"
#include "synthesis/state_space.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using Eigen::MatrixXd;

/// Deterministic Gaussian random matrix (tests/test_util.hpp, argument order of this file).
/// Random symmetric positive definite matrix (eigenvalues >= shift).
MatrixXd random_spd(Eigen::Index n, std::mt19937& rng, double shift = 0.5) {
  const MatrixXd G = test::random_matrix(rng, n, n);
  return G * G.transpose() / static_cast<double>(n) + shift * MatrixXd::Identity(n, n);
}

using MatrixXl = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;

/// CARE residual relative to the sum of the norms of its terms, computed independently of the
/// solver and in extended precision (long double) so that evaluation error does not mask or
/// fake residuals: A^T P + P A - (P B + S) R^-1 (B^T P + S^T) + Q.
double care_residual(const MatrixXd& A0, const MatrixXd& B0, const MatrixXd& Q0, const MatrixXd& R0,
                     const MatrixXd& S0, const MatrixXd& P0) {
  const MatrixXl A = A0.cast<long double>(), B = B0.cast<long double>(), Q = Q0.cast<long double>(),
                 R = R0.cast<long double>(), S = S0.cast<long double>(), P = P0.cast<long double>();
  const MatrixXl N = P * B + S;
  const MatrixXl quad = N * R.ldlt().solve(N.transpose());
  const MatrixXl res = A.transpose() * P + P * A - quad + Q;
  return static_cast<double>(
      res.norm() / ((A.transpose() * P).norm() + (P * A).norm() + quad.norm() + Q.norm()));
}

/// DARE residual: A^T P A - P - (A^T P B + S) (R + B^T P B)^-1 (B^T P A + S^T) + Q, in long double.
double dare_residual(const MatrixXd& A0, const MatrixXd& B0, const MatrixXd& Q0, const MatrixXd& R0,
                     const MatrixXd& S0, const MatrixXd& P0) {
  const MatrixXl A = A0.cast<long double>(), B = B0.cast<long double>(), Q = Q0.cast<long double>(),
                 R = R0.cast<long double>(), S = S0.cast<long double>(), P = P0.cast<long double>();
  const MatrixXl N = A.transpose() * P * B + S;
  const MatrixXl quad = N * (R + B.transpose() * P * B).ldlt().solve(N.transpose());
  const MatrixXl AtPA = A.transpose() * P * A;
  const MatrixXl res = AtPA - P - quad + Q;
  return static_cast<double>(res.norm() / (AtPA.norm() + P.norm() + quad.norm() + Q.norm()));
}

double min_eigenvalue(const MatrixXd& P) {
  return Eigen::SelfAdjointEigenSolver<MatrixXd>(P).eigenvalues().minCoeff();
}

template <class F>
std::string invalid_argument_message(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "<no InvalidArgument thrown>";
}

/// Scalar CARE 2 a p - p^2 b^2 / r + q = 0: p = r (a + sqrt(a^2 + b^2 q / r)) / b^2, evaluated
/// as q / (sqrt(a^2 + b^2 q / r) - a) when a <= 0 to avoid cancellation.
double scalar_care(double a, double b, double q, double r) {
  const double s = std::sqrt(a * a + b * b * q / r);
  return a > 0.0 ? r * (a + s) / (b * b) : q / (s - a);
}

/// Scalar DARE p = a^2 p - a^2 b^2 p^2 / (r + b^2 p) + q, i.e. (multiplying by r + b^2 p)
/// b^2 p^2 + c1 p - q r = 0 with c1 = r - a^2 r - q b^2; the stabilizing solution is the
/// non-negative root, evaluated without cancellation.
double scalar_dare(double a, double b, double q, double r) {
  const double c1 = r - a * a * r - q * b * b;
  const double d = std::sqrt(c1 * c1 + 4.0 * b * b * q * r);
  return c1 < 0.0 ? (d - c1) / (2.0 * b * b) : 2.0 * q * r / (c1 + d);
}

// ---------------------------------------------------------------------------------------------
// CARE

TEST(Care, ScalarClosedForm) {
  for (const auto& [a, b, q, r] : {std::array{1.0, 1.0, 1.0, 1.0}, std::array{-2.0, 0.5, 3.0, 0.1},
                                   std::array{5.0, 2.0, 0.0, 1.0}, std::array{0.0, 1.0, 4.0, 9.0},
                                   std::array{-1.0, 3.0, 1e-3, 10.0}}) {
    const double p = scalar_care(a, b, q, r);
    const RiccatiSolution s = solve_care(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                         MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
    // Scalar problem, condition ~1: agreement to a few ulps.
    EXPECT_NEAR(s.P(0, 0), p, 1e-13 * std::abs(p) + 1e-15) << a << " " << b << " " << q << " " << r;
    EXPECT_NEAR(s.K(0, 0), b * p / r, 1e-13 * std::abs(b * p / r) + 1e-15);
    EXPECT_NEAR(s.closed_loop_eigenvalues(0).real(), -std::sqrt(a * a + b * b * q / r),
                1e-13 * (1.0 + std::abs(a)));
  }
}

TEST(Care, DoubleIntegrator) {
  // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1: P = [sqrt3 1; 1 sqrt3], K = [1 sqrt3].
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const RiccatiSolution s = solve_care(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  MatrixXd P(2, 2);
  const double r3 = std::sqrt(3.0);
  P << r3, 1, 1, r3;
  EXPECT_LT((s.P - P).norm(), 1e-13);
  EXPECT_NEAR(s.K(0, 0), 1.0, 1e-13);
  EXPECT_NEAR(s.K(0, 1), r3, 1e-13);
  // Closed-loop polynomial s^2 + sqrt3 s + 1: poles (-sqrt3 +- i) / 2.
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(s.closed_loop_eigenvalues(k).real(), -r3 / 2.0, 1e-13);
    EXPECT_NEAR(std::abs(s.closed_loop_eigenvalues(k).imag()), 0.5, 1e-13);
  }
  EXPECT_LT(s.relative_residual, 1e-15);
  EXPECT_GE(s.condition_u11, 1.0);
}

// Random test systems: Gaussian A (generically unstable), B, Q = C^T C (positive definite, so
// detectable) and R SPD, with m = n/4, n/2 and n inputs. Single-input random systems of order
// >~ 10 have an exponentially ill-conditioned controllability matrix, P spans ~10 orders of
// magnitude there and no Schur method reaches 1e-12 (see the next test); with m >= n/4 inputs
// cond(U11) stays below ~1e4 and the backward-stable-in-practice Schur method gives residuals
// of a few hundred eps.
int input_count(int n, int variant) {
  return variant == 0 ? std::max(1, n / 4) : variant == 1 ? std::max(1, n / 2) : n;
}

TEST(Care, RandomStabilizableSystemsHaveTinyResidual) {
  std::mt19937 rng(20240601);
  double worst = 0.0;
  for (int n = 2; n <= 20; ++n) {
    for (int variant = 0; variant < 3; ++variant) {
      const int m = input_count(n, variant);
      const MatrixXd A = test::random_matrix(rng, n, n);
      const MatrixXd B = test::random_matrix(rng, n, m);
      const MatrixXd C = test::random_matrix(rng, n, n);
      const MatrixXd Q = C.transpose() * C;
      const MatrixXd R = random_spd(m, rng);
      const RiccatiSolution s = solve_care(A, B, Q, R);
      const double res = care_residual(A, B, Q, R, MatrixXd::Zero(n, m), s.P);
      worst = std::max(worst, res);
      EXPECT_LE(res, 1e-12) << "n = " << n << ", m = " << m;
      EXPECT_NEAR(s.relative_residual, res,
                  0.5 * res + 1e-15);  // same quantity; both are rounding-level
      EXPECT_EQ((s.P - s.P.transpose()).norm(), 0.0);
      EXPECT_GE(min_eigenvalue(s.P), -1e-10 * s.P.norm());
      EXPECT_LT((A - B * s.K).eigenvalues().real().maxCoeff(), 0.0);
      EXPECT_LT(s.closed_loop_eigenvalues.real().maxCoeff(), 0.0);
    }
  }
  std::printf("[ CARE     ] max relative residual over random systems: %.3g\n", worst);
}

TEST(Care, IllConditionedSingleInputIsAccurateOrRefused) {
  // Single-input random systems up to n = 20: some have cond(U11) ~ 1e9. The solver must then
  // either report the true residual (<= max_relative_residual) or throw NumericalError.
  std::mt19937 rng(99);
  int refused = 0;
  for (int n = 8; n <= 20; ++n) {
    const MatrixXd A = test::random_matrix(rng, n, n), B = test::random_matrix(rng, n, 1);
    const MatrixXd C = test::random_matrix(rng, n, n);
    const MatrixXd Q = C.transpose() * C, R = MatrixXd::Identity(1, 1);
    try {
      const RiccatiSolution s = solve_care(A, B, Q, R);
      const double res = care_residual(A, B, Q, R, MatrixXd::Zero(n, 1), s.P);
      EXPECT_LE(res, 1.1 * RiccatiOptions{}.max_relative_residual) << n;
      EXPECT_NEAR(s.relative_residual, res, 0.5 * res + 1e-15) << n;
    } catch (const NumericalError& e) {
      ++refused;
      EXPECT_NE(std::string(e.what()).find("residual"), std::string::npos) << e.what();
    }
  }
  std::printf("[ CARE     ] ill-conditioned single-input systems refused: %d of 13\n", refused);
}

TEST(Care, SatisfiesClosedLoopLyapunovEquation) {
  // Independent check of P through a different solver: with S = 0,
  // (A - B K)^T P + P (A - B K) + Q + K^T R K = 0.
  std::mt19937 rng(5);
  const int n = 6, m = 2;
  const MatrixXd A = test::random_matrix(rng, n, n), B = test::random_matrix(rng, n, m);
  const MatrixXd Q = random_spd(n, rng), R = random_spd(m, rng);
  const RiccatiSolution s = solve_care(A, B, Q, R);
  const MatrixXd Acl = A - B * s.K;
  const MatrixXd P = solve_lyapunov(Acl.transpose(), Q + s.K.transpose() * R * s.K);
  EXPECT_LT((P - s.P).norm() / s.P.norm(), 1e-10);
}

TEST(Care, CrossTermMatchesEquivalentProblem) {
  // u = v - R^-1 S^T x turns the problem with S into one without:
  // (A - B R^-1 S^T, B, Q - S R^-1 S^T, R) has the same P, and K = Kh + R^-1 S^T.
  std::mt19937 rng(17);
  for (int n : {2, 5, 9}) {
    const int m = 2;
    const MatrixXd A = test::random_matrix(rng, n, n), B = test::random_matrix(rng, n, m);
    const MatrixXd R = random_spd(m, rng);
    const MatrixXd S = 0.3 * test::random_matrix(rng, n, m);
    const MatrixXd Q = random_spd(n, rng, 1.0) + S * R.ldlt().solve(S.transpose());
    const RiccatiSolution s = solve_care(A, B, Q, R, S);
    const MatrixXd RiSt = R.ldlt().solve(S.transpose());
    const RiccatiSolution h = solve_care(A - B * RiSt, B, Q - S * RiSt, R);
    EXPECT_LT((s.P - h.P).norm() / h.P.norm(), 1e-10) << n;
    EXPECT_LT((s.K - (h.K + RiSt)).norm() / s.K.norm(), 1e-10) << n;
    EXPECT_LE(care_residual(A, B, Q, R, S, s.P), 1e-12);
  }
}

TEST(Care, BadlyScaledWeights) {
  // Weights spanning many orders of magnitude; scaling of the Hamiltonian keeps the basis
  // well conditioned. Scalar-like closed form per decoupled channel: A, B diagonal.
  const Eigen::Vector3d a(1.0, -3.0, 0.5), b(1.0, 2.0, 1e-2), q(1e8, 1e-6, 1.0);
  const double r = 1e-4;
  const RiccatiSolution s = solve_care(MatrixXd(a.asDiagonal()), MatrixXd(b.asDiagonal()),
                                       MatrixXd(q.asDiagonal()), r * MatrixXd::Identity(3, 3));
  for (int i = 0; i < 3; ++i) {
    const double p = scalar_care(a(i), b(i), q(i), r);
    EXPECT_NEAR(s.P(i, i), p, 1e-10 * p) << i;
  }
  EXPECT_LT(s.relative_residual, 1e-13);
}

TEST(Care, UnstabilizableThrows) {
  // The unstable mode +1 is not reached by B.
  const MatrixXd A = Eigen::Vector2d(1.0, -1.0).asDiagonal();
  MatrixXd B(2, 1);
  B << 0.0, 1.0;
  EXPECT_THROW(solve_care(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)),
               NumericalError);
  // Undamped oscillator with Q = 0: Hamiltonian eigenvalues +-i on the imaginary axis.
  MatrixXd Ao(2, 2);
  Ao << 0.0, 1.0, -1.0, 0.0;
  try {
    solve_care(Ao, B, MatrixXd::Zero(2, 2), MatrixXd::Identity(1, 1));
    ADD_FAILURE() << "expected NumericalError";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("imaginary axis"), std::string::npos) << e.what();
  }
}

TEST(Care, InvalidArgumentsNameTheArgument) {
  const MatrixXd A = MatrixXd::Identity(3, 3), B = MatrixXd::Ones(3, 2);
  const MatrixXd Q = MatrixXd::Identity(3, 3), R = MatrixXd::Identity(2, 2);
  EXPECT_EQ(invalid_argument_message([&] { solve_care(A, MatrixXd::Ones(2, 2), Q, R); }),
            "solve_care: B has 2 rows, expected 3 (rows of A)");
  EXPECT_EQ(invalid_argument_message([&] { solve_care(A, B, MatrixXd::Identity(2, 3), R); }),
            "solve_care: Q is 2x3, expected 3x3");
  EXPECT_EQ(invalid_argument_message([&] { solve_care(A, B, Q, MatrixXd::Identity(3, 3)); }),
            "solve_care: R is 3x3, expected 2x2 (columns of B)");
  EXPECT_EQ(invalid_argument_message([&] { solve_care(A, B, Q, R, MatrixXd::Ones(2, 3)); }),
            "solve_care: S is 2x3, expected 3x2 or empty");
  EXPECT_EQ(invalid_argument_message([&] { solve_care(MatrixXd::Ones(3, 2), B, Q, R); }),
            "solve_care: A is 3x2, expected a square matrix");
  MatrixXd Rind(2, 2);
  Rind << 1.0, 0.0, 0.0, -1.0;  // symmetric indefinite
  EXPECT_EQ(invalid_argument_message([&] { solve_care(A, B, Q, Rind); }),
            "solve_care: R is not positive definite");
  MatrixXd Qns = Q;
  Qns(0, 1) = 1e-3;
  EXPECT_NE(invalid_argument_message([&] { solve_care(A, B, Qns, R); }).find("Q is not symmetric"),
            std::string::npos);
  MatrixXd An = A;
  An(1, 1) = INFINITY;
  EXPECT_EQ(invalid_argument_message([&] { solve_care(An, B, Q, R); }),
            "solve_care: A has a non-finite entry");
}

// ---------------------------------------------------------------------------------------------
// DARE

TEST(Dare, ScalarClosedForm) {
  for (const auto& [a, b, q, r] : {std::array{2.0, 1.0, 1.0, 1.0}, std::array{0.5, 1.0, 1.0, 1.0},
                                   std::array{-1.5, 0.3, 2.0, 0.5}, std::array{1.0, 1.0, 1.0, 1.0},
                                   std::array{3.0, 2.0, 0.0, 1.0}}) {
    const double p = scalar_dare(a, b, q, r);
    const RiccatiSolution s = solve_dare(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                         MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
    EXPECT_NEAR(s.P(0, 0), p, 1e-13 * std::abs(p) + 1e-15) << a << " " << b << " " << q << " " << r;
    const double k = a * b * p / (r + b * b * p);
    EXPECT_NEAR(s.K(0, 0), k, 1e-13 * std::abs(k) + 1e-15);
    EXPECT_NEAR(s.closed_loop_eigenvalues(0).real(), a - b * k, 1e-13 * (1.0 + std::abs(a)));
  }
}

TEST(Dare, RandomStabilizableSystemsHaveTinyResidual) {
  std::mt19937 rng(7);
  double worst = 0.0;
  for (int n = 2; n <= 20; ++n) {
    for (int variant = 0; variant < 3; ++variant) {
      const int m = input_count(n, variant);
      // Spectral radius ~ 1.2 (circular law): some modes unstable.
      const MatrixXd A = 1.2 * test::random_matrix(rng, n, n) / std::sqrt(static_cast<double>(n));
      const MatrixXd B = test::random_matrix(rng, n, m);
      const MatrixXd C = test::random_matrix(rng, n, n);
      const MatrixXd Q = C.transpose() * C;
      const MatrixXd R = random_spd(m, rng);
      const RiccatiSolution s = solve_dare(A, B, Q, R);
      const double res = dare_residual(A, B, Q, R, MatrixXd::Zero(n, m), s.P);
      worst = std::max(worst, res);
      EXPECT_LE(res, 1e-12) << "n = " << n << ", m = " << m;
      EXPECT_NEAR(s.relative_residual, res, 0.5 * res + 1e-15);
      EXPECT_EQ((s.P - s.P.transpose()).norm(), 0.0);
      EXPECT_GE(min_eigenvalue(s.P), -1e-10 * s.P.norm());
      EXPECT_LT((A - B * s.K).eigenvalues().cwiseAbs().maxCoeff(), 1.0);
    }
  }
  std::printf("[ DARE     ] max relative residual over random systems: %.3g\n", worst);
}

TEST(Dare, SatisfiesClosedLoopStein) {
  // (A - B K)^T P (A - B K) - P + Q + K^T R K = 0 (S = 0), solved by the Stein solver.
  std::mt19937 rng(9);
  const int n = 7, m = 2;
  const MatrixXd A = test::random_matrix(rng, n, n) / 2.0, B = test::random_matrix(rng, n, m);
  const MatrixXd Q = random_spd(n, rng), R = random_spd(m, rng);
  const RiccatiSolution s = solve_dare(A, B, Q, R);
  const MatrixXd Acl = A - B * s.K;
  const MatrixXd P = solve_discrete_lyapunov(Acl.transpose(), Q + s.K.transpose() * R * s.K);
  EXPECT_LT((P - s.P).norm() / s.P.norm(), 1e-10);
}

TEST(Dare, CrossTermMatchesEquivalentProblem) {
  std::mt19937 rng(23);
  for (int n : {2, 4, 8}) {
    const int m = 2;
    const MatrixXd A = test::random_matrix(rng, n, n) / 1.5, B = test::random_matrix(rng, n, m);
    const MatrixXd R = random_spd(m, rng);
    const MatrixXd S = 0.3 * test::random_matrix(rng, n, m);
    const MatrixXd Q = random_spd(n, rng, 1.0) + S * R.ldlt().solve(S.transpose());
    const RiccatiSolution s = solve_dare(A, B, Q, R, S);
    const MatrixXd RiSt = R.ldlt().solve(S.transpose());
    const RiccatiSolution h = solve_dare(A - B * RiSt, B, Q - S * RiSt, R);
    EXPECT_LT((s.P - h.P).norm() / h.P.norm(), 1e-10) << n;
    EXPECT_LT((s.K - (h.K + RiSt)).norm() / s.K.norm(), 1e-10) << n;
    EXPECT_LE(dare_residual(A, B, Q, R, S, s.P), 1e-12);
  }
}

TEST(Dare, SingularA) {
  std::mt19937 rng(3);
  const int n = 4, m = 2;
  const MatrixXd B = test::random_matrix(rng, n, m), R = random_spd(m, rng);
  const MatrixXd Q = random_spd(n, rng);
  // A = 0, S = 0: A^T P A = 0 and A^T P B = 0, so P = Q and K = 0.
  const RiccatiSolution s = solve_dare(MatrixXd::Zero(n, n), B, Q, R);
  EXPECT_LT((s.P - Q).norm() / Q.norm(), 1e-13);
  EXPECT_LT(s.K.norm(), 1e-13);
  // A = 0, B = 0, S != 0: P = Q - S R^-1 S^T, K = R^-1 S^T (A - B K = 0).
  const MatrixXd S = 0.2 * test::random_matrix(rng, n, m);
  const RiccatiSolution t = solve_dare(MatrixXd::Zero(n, n), MatrixXd::Zero(n, m), Q, R, S);
  EXPECT_LT((t.P - (Q - S * R.ldlt().solve(S.transpose()))).norm() / Q.norm(), 1e-13);
  EXPECT_LT((t.K - R.ldlt().solve(S.transpose())).norm(), 1e-13);
  // Rank-deficient A (rank 2) with unstable modes and a cross term: residual check.
  MatrixXd An = 1.5 * test::random_matrix(rng, n, n);
  An.col(0).setZero();
  An.row(2) = 1.5 * An.row(1);
  ASSERT_LT(An.fullPivLu().rank(), n);
  const RiccatiSolution u = solve_dare(An, B, Q + S * R.ldlt().solve(S.transpose()), R, S);
  EXPECT_LE(dare_residual(An, B, Q + S * R.ldlt().solve(S.transpose()), R, S, u.P), 1e-12);
  EXPECT_LT(u.closed_loop_eigenvalues.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT(An.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
}

TEST(Dare, UnstabilizableThrows) {
  const MatrixXd A = Eigen::Vector2d(2.0, 0.5).asDiagonal();
  MatrixXd B(2, 1);
  B << 0.0, 1.0;
  EXPECT_THROW(solve_dare(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)),
               NumericalError);
  // Rotation with Q = 0: eigenvalues on the unit circle, no stabilizing solution.
  MatrixXd Ar(2, 2);
  Ar << std::cos(0.3), std::sin(0.3), -std::sin(0.3), std::cos(0.3);
  try {
    solve_dare(Ar, B, MatrixXd::Zero(2, 2), MatrixXd::Identity(1, 1));
    ADD_FAILURE() << "expected NumericalError";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("unit circle"), std::string::npos) << e.what();
  }
}

TEST(Dare, InvalidArgumentsNameTheArgument) {
  const MatrixXd A = MatrixXd::Identity(2, 2), B = MatrixXd::Ones(2, 1);
  EXPECT_EQ(invalid_argument_message(
                [&] { solve_dare(A, B, MatrixXd::Identity(2, 2), -MatrixXd::Identity(1, 1)); }),
            "solve_dare: R is not positive definite");
  EXPECT_EQ(invalid_argument_message(
                [&] { solve_dare(A, B, MatrixXd::Identity(3, 3), MatrixXd::Identity(1, 1)); }),
            "solve_dare: Q is 3x3, expected 2x2");
  EXPECT_EQ(invalid_argument_message([&] {
              solve_dare(A, MatrixXd::Ones(3, 1), MatrixXd::Identity(2, 2),
                         MatrixXd::Identity(1, 1));
            }),
            "solve_dare: B has 3 rows, expected 2 (rows of A)");
  MatrixXd Rns(2, 2);
  Rns << 2.0, 1.0, 0.0, 2.0;
  EXPECT_NE(invalid_argument_message([&] {
              solve_dare(A, MatrixXd::Ones(2, 2), MatrixXd::Identity(2, 2), Rns);
            }).find("R is not symmetric"),
            std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// LQR / DLQR

TEST(Lqr, ContinuousMatchesCareAndRejectsDiscrete) {
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const StateSpace sys(A, B, MatrixXd::Identity(2, 2), MatrixXd::Zero(2, 1));
  const RiccatiSolution s = lqr(sys, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_NEAR(s.K(0, 0), 1.0, 1e-13);
  EXPECT_NEAR(s.K(0, 1), std::sqrt(3.0), 1e-13);
  const StateSpace dsys(A, B, MatrixXd::Identity(2, 2), MatrixXd::Zero(2, 1), 0.1);
  EXPECT_THROW(lqr(dsys, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)), InvalidArgument);
}

TEST(Dlqr, DiscreteMatchesDareAndRejectsContinuous) {
  // Scalar x[k+1] = 2 x[k] + u[k], q = r = 1: p^2 - 4 p - 1 = 0, so p = 2 + sqrt5.
  const StateSpace dsys(MatrixXd::Constant(1, 1, 2.0), MatrixXd::Constant(1, 1, 1.0),
                        MatrixXd::Constant(1, 1, 1.0), MatrixXd::Zero(1, 1), 0.5);
  const RiccatiSolution s = dlqr(dsys, MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1));
  EXPECT_NEAR(s.P(0, 0), 2.0 + std::sqrt(5.0), 1e-13 * 5.0);
  const StateSpace csys(MatrixXd::Constant(1, 1, 2.0), MatrixXd::Constant(1, 1, 1.0),
                        MatrixXd::Constant(1, 1, 1.0), MatrixXd::Zero(1, 1));
  EXPECT_THROW(dlqr(csys, MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1)), InvalidArgument);
}

}  // namespace
}  // namespace keel
