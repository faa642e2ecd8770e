// singular_values (LAPACK dgesdd / zgesdd, values only) against Eigen's JacobiSVD, an independent
// algorithm, on square, tall and wide, real and complex matrices, and on closed forms.
#include "synthesis/svd.hpp"

#include <gtest/gtest.h>

#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <complex>
#include <cstdio>
#include <random>
#include <utility>
#include <vector>

// As in synthesis/svd.cpp: LAPACKE's complex types as std::complex.
#define lapack_complex_float std::complex<float>
#define lapack_complex_double std::complex<double>
#include <lapacke.h>

#include "test_util.hpp"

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

// Runs zgesdd (values only) in a child process on an m x n matrix placed so that `slack` complex
// elements after it end exactly at an inaccessible page. True when the child ran to completion,
// false when it was killed (the library read past the slack).
bool zgesdd_stays_inside(int m, int n, std::ptrdiff_t slack) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::size_t bytes = sizeof(std::complex<double>) * (std::size_t(m) * n + slack);
    const std::size_t page = std::size_t(sysconf(_SC_PAGESIZE)), pages = (bytes + page - 1) / page;
    char* base = static_cast<char*>(mmap(nullptr, (pages + 1) * page, PROT_READ | PROT_WRITE,
                                         MAP_PRIVATE | MAP_ANONYMOUS, -1, 0));
    if (base == MAP_FAILED || mprotect(base + pages * page, page, PROT_NONE) != 0) _exit(2);
    auto* a = reinterpret_cast<std::complex<double>*>(base + pages * page - bytes);
    std::mt19937 rng(1000 * m + n);
    std::normal_distribution<double> g(0.0, 1.0);
    for (std::size_t i = 0; i < std::size_t(m) * n + slack; ++i) {
      a[i] = i < std::size_t(m) * n ? std::complex<double>(g(rng), g(rng)) : 0.0;
    }
    std::vector<double> s(std::min(m, n));
    const lapack_int info =
        LAPACKE_zgesdd(LAPACK_COL_MAJOR, 'N', m, n, a, m, s.data(), nullptr, 1, nullptr, 1);
    _exit(info == 0 ? 0 : 3);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

// The slack singular_values leaves after the matrix is enough for the BLAS installed here: with
// Debian 12's OpenBLAS zgesdd reads past the end of a bare matrix at most sizes (counted and
// printed, not asserted: the reference BLAS reads nothing past it), never past the slack.
// Under the sanitizers a fork of the instrumented process and each sanitizer report of a child
// cost a second or more: a 12 x 12 grid, and no bare runs (their faults are the reports).
TEST(SingularValues, ComplexSlackCoversTheLibrarysReadsPastTheMatrix) {
  std::vector<std::pair<int, int>> sizes;
  const int grid = test::kInstrumented ? 12 : 24;
  for (int m = 1; m <= grid; ++m) {
    for (int n = 1; n <= grid; ++n) sizes.emplace_back(m, n);
  }
  for (const auto& mn : {std::pair{40, 39}, {60, 59}, {101, 101}, {150, 149}, {250, 250}}) {
    sizes.push_back(mn);
  }
  int bare_faults = 0;
  for (const auto& [m, n] : sizes) {
    EXPECT_TRUE(zgesdd_stays_inside(m, n, zgesdd_slack(m))) << m << " x " << n;
    if (!test::kInstrumented && !zgesdd_stays_inside(m, n, 0)) ++bare_faults;
  }
  if (!test::kInstrumented) {
    std::printf("zgesdd read past a bare matrix at %d of %zu sizes\n", bare_faults, sizes.size());
  }
}

}  // namespace
}  // namespace keel
