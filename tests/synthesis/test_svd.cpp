// singular_values (LAPACK dgesdd / zgesdd, values only) against Eigen's JacobiSVD, an independent
// algorithm, on square, tall and wide, real and complex matrices, and on closed forms.
#include "synthesis/svd.hpp"

#include <gtest/gtest.h>

#include <complex>
#include <random>

namespace keel {
namespace {

TEST(SingularValues, AgreeWithJacobiSvdToRoundingOfTheLargest) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  int checked = 0;
  for (const auto& [r, c] : {std::pair{1, 1}, {3, 3}, {7, 4}, {4, 9}, {60, 60}, {202, 202}}) {
    Eigen::MatrixXd A(r, c);
    Eigen::MatrixXcd Z(r, c);
    for (int i = 0; i < r; ++i) {
      for (int j = 0; j < c; ++j) {
        A(i, j) = n(rng);
        Z(i, j) = {n(rng), n(rng)};
      }
    }
    const Eigen::VectorXd sa = singular_values(A),
                          ja = Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues();
    const Eigen::VectorXd sz = singular_values(Z),
                          jz = Eigen::JacobiSVD<Eigen::MatrixXcd>(Z).singularValues();
    ASSERT_EQ(sa.size(), std::min(r, c));
    ASSERT_EQ(sz.size(), std::min(r, c));
    for (Eigen::Index k = 0; k < sa.size(); ++k) {
      EXPECT_NEAR(sa(k), ja(k), 1e-13 * ja(0)) << r << "x" << c << " k " << k;
      EXPECT_NEAR(sz(k), jz(k), 1e-13 * jz(0)) << r << "x" << c << " k " << k;
      if (k > 0) EXPECT_LE(sa(k), sa(k - 1));
    }
    ++checked;
  }
  EXPECT_EQ(checked, 6);
}

TEST(SingularValues, ClosedFormsAndEmptyMatrices) {
  // diag(3, -5, 0.5) has singular values 5, 3, 0.5; a unitary matrix times 2 has all 2.
  const Eigen::VectorXd d =
      singular_values(Eigen::Vector3d(3, -5, 0.5).asDiagonal().toDenseMatrix());
  EXPECT_DOUBLE_EQ(d(0), 5.0);
  EXPECT_DOUBLE_EQ(d(1), 3.0);
  EXPECT_DOUBLE_EQ(d(2), 0.5);
  const double t = 0.7;
  Eigen::Matrix2cd U;
  U << std::cos(t), std::complex<double>(0, std::sin(t)), std::complex<double>(0, std::sin(t)),
      std::cos(t);
  const Eigen::VectorXd u = singular_values(Eigen::MatrixXcd(2.0 * U));
  EXPECT_NEAR(u(0), 2.0, 1e-15);
  EXPECT_NEAR(u(1), 2.0, 1e-15);
  EXPECT_EQ(singular_values(Eigen::MatrixXd(0, 3)).size(), 0);
  EXPECT_EQ(singular_values(Eigen::MatrixXcd(4, 0)).size(), 0);
}

}  // namespace
}  // namespace keel
