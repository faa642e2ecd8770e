// Sylvester / Stein / Lyapunov solvers checked against independent dense Kronecker solves,
// closed forms and residuals.
#include "synthesis/lyapunov.hpp"

#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "base/error.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using Eigen::MatrixXd;

/// Deterministic Gaussian random matrix (tests/test_util.hpp, argument order of this file).
/// V D V^-1 with D block diagonal: 2x2 rotation-scaling blocks [a b; -b a] (eigenvalues
/// a +- i b) and, when n is odd, one real eigenvalue; so the real Schur form has 2x2 blocks.
MatrixXd with_complex_eigenvalues(Eigen::Index n, std::mt19937& rng, double re_lo, double re_hi,
                                  double im_lo = 0.5, double im_hi = 2.0) {
  std::uniform_real_distribution<double> re(re_lo, re_hi), im(im_lo, im_hi);
  MatrixXd D = MatrixXd::Zero(n, n);
  Eigen::Index k = 0;
  for (; k + 1 < n; k += 2) {
    const double a = re(rng), b = im(rng);
    D(k, k) = a;
    D(k + 1, k + 1) = a;
    D(k, k + 1) = b;
    D(k + 1, k) = -b;
  }
  if (k < n) D(k, k) = re(rng);
  const MatrixXd V = test::random_matrix(rng, n, n) + 3.0 * MatrixXd::Identity(n, n);
  return V * D * V.inverse();
}

MatrixXd kron(const MatrixXd& X, const MatrixXd& Y) {
  MatrixXd K(X.rows() * Y.rows(), X.cols() * Y.cols());
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    for (Eigen::Index j = 0; j < X.cols(); ++j)
      K.block(i * Y.rows(), j * Y.cols(), Y.rows(), Y.cols()) = X(i, j) * Y;
  return K;
}

/// Independent reference: vec(A X + X B) = (I kron A + B^T kron I) vec X.
MatrixXd kronecker_sylvester(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C) {
  const Eigen::Index n = A.rows(), m = B.rows();
  const MatrixXd K =
      kron(MatrixXd::Identity(m, m), A) + kron(B.transpose(), MatrixXd::Identity(n, n));
  const Eigen::VectorXd x = K.fullPivLu().solve(C.reshaped());
  return x.reshaped(n, m);
}

/// Independent reference: vec(A X B - X) = (B^T kron A - I) vec X.
MatrixXd kronecker_stein(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C) {
  const Eigen::Index n = A.rows(), m = B.rows();
  const MatrixXd K = kron(B.transpose(), A) - MatrixXd::Identity(n * m, n * m);
  const Eigen::VectorXd x = K.fullPivLu().solve(C.reshaped());
  return x.reshaped(n, m);
}

double rel_diff(const MatrixXd& X, const MatrixXd& Y) {
  return (X - Y).norm() / Y.norm();
}

/// Shifts A so that max Re(eig) = -margin (continuous-time stable).
MatrixXd make_hurwitz(const MatrixXd& A, double margin) {
  const double top = A.eigenvalues().real().maxCoeff();
  return A - (top + margin) * MatrixXd::Identity(A.rows(), A.cols());
}

/// Scales A so that its spectral radius is rho (discrete-time stable for rho < 1).
MatrixXd make_schur_stable(const MatrixXd& A, double rho) {
  return A * (rho / A.eigenvalues().cwiseAbs().maxCoeff());
}

template <class F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "<no InvalidArgument thrown>";
}

// The condition numbers of the random test equations below are modest (spectra well apart,
// eigenvector matrices I*3 + Gaussian), so both solvers should agree to ~1e-12 relative; 1e-10
// leaves a margin for the conditioning of the similarity transforms.
constexpr double kAgree = 1e-10;

TEST(Sylvester, MatchesKroneckerSolveOnRandomRealAndNonSquare) {
  std::mt19937 rng(12345);
  for (const auto& [n, m] : {std::pair{1, 1}, std::pair{3, 3}, std::pair{5, 2}, std::pair{2, 7},
                             std::pair{8, 6}, std::pair{12, 12}}) {
    const MatrixXd A = test::random_matrix(rng, n, n) + 4.0 * MatrixXd::Identity(n, n);
    const MatrixXd B = test::random_matrix(rng, m, m) + 4.0 * MatrixXd::Identity(m, m);
    const MatrixXd C = test::random_matrix(rng, n, m);
    const MatrixXd X = solve_sylvester(A, B, C);
    ASSERT_EQ(X.rows(), n);
    ASSERT_EQ(X.cols(), m);
    EXPECT_LT(rel_diff(X, kronecker_sylvester(A, B, C)), kAgree) << n << "x" << m;
  }
}

TEST(Sylvester, MatchesKroneckerSolveWithComplexEigenvalues) {
  std::mt19937 rng(777);
  for (const auto& [n, m] : {std::pair{2, 2}, std::pair{4, 3}, std::pair{5, 6}, std::pair{9, 4}}) {
    const MatrixXd A = with_complex_eigenvalues(n, rng, 0.5, 3.0);
    const MatrixXd B = with_complex_eigenvalues(m, rng, 0.2, 2.0);
    const MatrixXd C = test::random_matrix(rng, n, m);
    const MatrixXd X = solve_sylvester(A, B, C);
    EXPECT_LT(rel_diff(X, kronecker_sylvester(A, B, C)), kAgree) << n << "x" << m;
  }
}

TEST(Sylvester, ResidualIsTinyOnLargerProblem) {
  std::mt19937 rng(4);
  const MatrixXd A = test::random_matrix(rng, 60, 60);
  const MatrixXd B = test::random_matrix(rng, 45, 45) + 25.0 * MatrixXd::Identity(45, 45);
  const MatrixXd C = test::random_matrix(rng, 60, 45);
  const MatrixXd X = solve_sylvester(A, B, C);
  const double res = (A * X + X * B - C).norm();
  // Backward-stable Schur method: residual ~ eps (||A|| + ||B||) ||X||.
  EXPECT_LT(res / ((A.norm() + B.norm()) * X.norm() + C.norm()), 1e-13);
}

TEST(Sylvester, SingularEquationThrows) {
  // A has eigenvalues 1 and 2, B = -A^T has -1 and -2: A X + X B = C is singular.
  MatrixXd A(2, 2);
  A << 1.0, 5.0, 0.0, 2.0;
  EXPECT_THROW(solve_sylvester(A, -A.transpose(), MatrixXd::Ones(2, 2)), NumericalError);
  // Complex pair: eigenvalues +-i in A and in B.
  MatrixXd R(2, 2);
  R << 0.0, 1.0, -1.0, 0.0;
  EXPECT_THROW(solve_sylvester(R, R, MatrixXd::Ones(2, 2)), NumericalError);
}

TEST(Sylvester, InvalidArgumentsNameTheArgument) {
  const MatrixXd A = MatrixXd::Identity(3, 3), B = MatrixXd::Identity(2, 2);
  EXPECT_EQ(error_message([&] { solve_sylvester(MatrixXd::Ones(3, 2), B, MatrixXd::Ones(3, 2)); }),
            "solve_sylvester: A is 3x2, expected a square matrix");
  EXPECT_EQ(error_message([&] { solve_sylvester(A, B, MatrixXd::Ones(2, 3)); }),
            "solve_sylvester: C is 2x3, expected 3x2");
  MatrixXd Bn = B;
  Bn(0, 1) = std::nan("");
  EXPECT_EQ(error_message([&] { solve_sylvester(A, Bn, MatrixXd::Ones(3, 2)); }),
            "solve_sylvester: B has a non-finite entry");
  EXPECT_EQ(solve_sylvester(MatrixXd(0, 0), B, MatrixXd(0, 2)).size(), 0);
}

TEST(DiscreteSylvester, MatchesKroneckerSolveOnRandomProblems) {
  std::mt19937 rng(99);
  for (const auto& [n, m] : {std::pair{1, 1}, std::pair{1, 4}, std::pair{3, 3}, std::pair{6, 2},
                             std::pair{7, 9}, std::pair{10, 10}}) {
    const MatrixXd A = make_schur_stable(test::random_matrix(rng, n, n), 0.9);
    const MatrixXd B = make_schur_stable(test::random_matrix(rng, m, m), 0.8);
    const MatrixXd C = test::random_matrix(rng, n, m);
    const MatrixXd X = solve_discrete_sylvester(A, B, C);
    EXPECT_LT(rel_diff(X, kronecker_stein(A, B, C)), kAgree) << n << "x" << m;
  }
}

TEST(DiscreteSylvester, MatchesKroneckerSolveWithComplexBlocksAndUnstableFactors) {
  std::mt19937 rng(2024);
  // |lambda| in [0.58, 2.1] and |mu| >= 2.5, so |lambda mu| > 1.4: well posed although B is
  // unstable.
  for (const auto& [n, m] : {std::pair{2, 2}, std::pair{4, 5}, std::pair{6, 3}, std::pair{8, 8}}) {
    const MatrixXd A = with_complex_eigenvalues(n, rng, 0.3, 0.6);
    const MatrixXd B = with_complex_eigenvalues(m, rng, 2.5, 3.0);
    const MatrixXd C = test::random_matrix(rng, n, m);
    const MatrixXd X = solve_discrete_sylvester(A, B, C);
    EXPECT_LT(rel_diff(X, kronecker_stein(A, B, C)), kAgree) << n << "x" << m;
    EXPECT_LT((A * X * B - X - C).norm() / C.norm(), 1e-12);
  }
}

TEST(DiscreteSylvester, ResidualIsTinyOnLargerProblem) {
  std::mt19937 rng(5);
  const MatrixXd A = make_schur_stable(test::random_matrix(rng, 50, 50), 0.95);
  const MatrixXd B = make_schur_stable(test::random_matrix(rng, 40, 40), 0.9);
  const MatrixXd C = test::random_matrix(rng, 50, 40);
  const MatrixXd X = solve_discrete_sylvester(A, B, C);
  const double res = (A * X * B - X - C).norm();
  EXPECT_LT(res / (A.norm() * B.norm() * X.norm() + X.norm() + C.norm()), 1e-13);
}

TEST(DiscreteSylvester, SingularEquationThrows) {
  // 2 * 0.5 = 1.
  const MatrixXd A = Eigen::Vector2d(2.0, 3.0).asDiagonal();
  const MatrixXd B = Eigen::Vector2d(0.5, 4.0).asDiagonal();
  EXPECT_THROW(solve_discrete_sylvester(A, B, MatrixXd::Ones(2, 2)), NumericalError);
  // Rotation R (eigenvalues e^{+-i t}) and B = R^T: products e^{i t} e^{-i t} = 1 (4x4 block).
  const double t = 0.7;
  MatrixXd R(2, 2);
  R << std::cos(t), std::sin(t), -std::sin(t), std::cos(t);
  EXPECT_THROW(solve_discrete_sylvester(R, R.transpose(), MatrixXd::Ones(2, 2)), NumericalError);
  EXPECT_EQ(error_message(
                [&] { solve_discrete_sylvester(A, MatrixXd::Ones(2, 3), MatrixXd::Ones(2, 3)); }),
            "solve_discrete_sylvester: B is 2x3, expected a square matrix");
}

TEST(Lyapunov, DiagonalClosedForm) {
  // A = diag(a): (a_i + a_j) X_ij = -Q_ij.
  const Eigen::Vector3d a(-1.0, -2.5, -0.1);
  MatrixXd Q(3, 3);
  Q << 4.0, 1.0, -2.0, 1.0, 3.0, 0.5, -2.0, 0.5, 1.0;
  const MatrixXd X = solve_lyapunov(MatrixXd(a.asDiagonal()), Q);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(X(i, j), -Q(i, j) / (a(i) + a(j)), 1e-14 * 20.0);
}

TEST(Lyapunov, ControllabilityGramianIsSymmetricPositiveDefinite) {
  std::mt19937 rng(31);
  for (int n : {2, 4, 6}) {
    const MatrixXd A = make_hurwitz(test::random_matrix(rng, n, n), 0.5);
    const MatrixXd B = test::random_matrix(rng, n, 2);  // generically controllable
    const MatrixXd Q = B * B.transpose();
    const MatrixXd X = solve_lyapunov(A, Q);
    EXPECT_EQ((X - X.transpose()).norm(), 0.0);
    const MatrixXd res = A * X + X * A.transpose() + Q;
    EXPECT_LT(res.norm() / (2.0 * A.norm() * X.norm() + Q.norm()), 1e-13);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(X).eigenvalues().minCoeff(), 0.0);
    EXPECT_EQ(Eigen::LLT<MatrixXd>(X).info(), Eigen::Success);
  }
}

TEST(Lyapunov, MatchesKroneckerSolveWithComplexEigenvalues) {
  std::mt19937 rng(8);
  for (int n : {1, 3, 7, 12}) {
    const MatrixXd A = with_complex_eigenvalues(n, rng, -2.0, -0.3);
    const MatrixXd G = test::random_matrix(rng, n, n);
    const MatrixXd Q = G + G.transpose();  // symmetric, indefinite
    const MatrixXd X = solve_lyapunov(A, Q);
    EXPECT_LT(rel_diff(X, kronecker_sylvester(A, A.transpose(), -Q)), kAgree) << n;
  }
}

TEST(Lyapunov, InvalidArgumentsAndSingularCase) {
  const MatrixXd A = -MatrixXd::Identity(3, 3);
  EXPECT_EQ(error_message([&] { solve_lyapunov(A, MatrixXd::Ones(2, 3)); }),
            "solve_lyapunov: Q is 2x3, expected 3x3");
  EXPECT_EQ(error_message([&] { solve_lyapunov(MatrixXd::Ones(3, 2), MatrixXd::Ones(3, 3)); }),
            "solve_lyapunov: A is 3x2, expected a square matrix");
  MatrixXd Qn = MatrixXd::Identity(3, 3);
  Qn(0, 2) = 1.0;
  EXPECT_THROW(solve_lyapunov(A, Qn), InvalidArgument);
  EXPECT_NE(error_message([&] { solve_lyapunov(A, Qn); }).find("Q is not symmetric"),
            std::string::npos);
  // A with eigenvalues +-i: lambda_i + lambda_j = 0.
  MatrixXd Ar(2, 2);
  Ar << 0.0, 1.0, -1.0, 0.0;
  EXPECT_THROW(solve_lyapunov(Ar, MatrixXd::Identity(2, 2)), NumericalError);
}

TEST(DiscreteLyapunov, DiagonalClosedForm) {
  // A = diag(a): (a_i a_j - 1) X_ij = -Q_ij.
  const Eigen::Vector3d a(0.5, -0.9, 0.1);
  MatrixXd Q(3, 3);
  Q << 2.0, -1.0, 0.3, -1.0, 1.0, 0.2, 0.3, 0.2, 5.0;
  const MatrixXd X = solve_discrete_lyapunov(MatrixXd(a.asDiagonal()), Q);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(X(i, j), Q(i, j) / (1.0 - a(i) * a(j)), 1e-13);
}

TEST(DiscreteLyapunov, GramianIsPositiveDefiniteAndMatchesKronecker) {
  std::mt19937 rng(64);
  for (int n : {1, 2, 5, 8, 11}) {
    const MatrixXd A = make_schur_stable(test::random_matrix(rng, n, n), 0.9);
    const MatrixXd B = test::random_matrix(rng, n, 2);
    const MatrixXd Q = B * B.transpose();
    const MatrixXd X = solve_discrete_lyapunov(A, Q);
    EXPECT_EQ((X - X.transpose()).norm(), 0.0);
    EXPECT_LT(rel_diff(X, kronecker_stein(A, A.transpose(), -Q)), kAgree) << n;
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(X).eigenvalues().minCoeff(), 0.0) << n;
  }
}

TEST(DiscreteLyapunov, ComplexEigenvaluesAndErrors) {
  std::mt19937 rng(65);
  for (int n : {2, 3, 6, 9}) {
    const MatrixXd A = with_complex_eigenvalues(n, rng, -0.5, 0.5, 0.1, 0.8);  // |lambda| < 0.95
    const MatrixXd G = test::random_matrix(rng, n, n);
    const MatrixXd Q = G * G.transpose();
    const MatrixXd X = solve_discrete_lyapunov(A, Q);
    EXPECT_LT(rel_diff(X, kronecker_stein(A, A.transpose(), -Q)), kAgree) << n;
    EXPECT_LT((A * X * A.transpose() - X + Q).norm() / Q.norm(), 1e-12);
  }
  EXPECT_EQ(error_message([] {
              solve_discrete_lyapunov(MatrixXd::Identity(2, 2), MatrixXd::Identity(3, 3));
            }),
            "solve_discrete_lyapunov: Q is 3x3, expected 2x2");
  // Eigenvalue 1: lambda^2 = 1.
  EXPECT_THROW(solve_discrete_lyapunov(MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 2)),
               NumericalError);
}

}  // namespace
}  // namespace keel
