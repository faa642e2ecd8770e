// Family (b) of the stability stress loops: sparse plants with a marginal, unstable or zero
// eigenvalue hidden among many stable ones (or none), in feedback with a small controller that
// does not touch the hidden mode, so the truth is known by construction. The sparse path's
// verdict (SparseSpectrum::verdict) may never be "stable" for a loop that is not, and where the
// dense path can run (assess_stability of the dense A_cl) it must give the same verdict or "not
// established".
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "synthesis/sparse_loop.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel {
namespace {

enum class Hidden { None, Marginal, Unstable, Zero };

const char* name(Hidden k) {
  switch (k) {
    case Hidden::None:
      return "none";
    case Hidden::Marginal:
      return "marginal pair";
    case Hidden::Unstable:
      return "unstable";
    case Hidden::Zero:
      break;
  }
  return "zero/one";
}

struct VerdictLoop {
  SparseClosedLoop loop;
  Hidden hidden = Hidden::None;
  std::string label;
};

// n plant states: stable 2 x 2 blocks (damping 1e-3 to 0.3, frequencies 0.1 to 100 rad/s; their
// exact exponentials for discrete loops), the hidden mode in one block at a random position, the
// state order shuffled by a random permutation. The controller (order 2, stable, small gain)
// reads and drives three random stable blocks only, never the hidden one.
VerdictLoop verdict_loop(int index, Eigen::Index n, double h) {
  std::mt19937 rng(5000 + index);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Hidden hidden = static_cast<Hidden>(index % 4);
  const Eigen::Index blocks = n / 2;
  const Eigen::Index where = static_cast<Eigen::Index>(U(rng) * blocks) % blocks;
  std::vector<Eigen::Triplet<double>> t;
  std::vector<Eigen::Index> perm(n);
  for (Eigen::Index i = 0; i < n; ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  auto put = [&](Eigen::Index i, Eigen::Index j, double v) {
    if (v != 0.0) t.emplace_back(static_cast<int>(perm[i]), static_cast<int>(perm[j]), v);
  };
  for (Eigen::Index b = 0; b < blocks; ++b) {
    const double w = 0.1 * std::pow(1000.0, U(rng));
    double s = -std::pow(10.0, -3.0 + 2.5 * U(rng)) * w;
    double wd = w;
    if (b == where) {
      if (hidden == Hidden::Marginal) s = 0.0;
      if (hidden == Hidden::Unstable) s = 1e-6 * w;
      if (hidden == Hidden::Zero) s = 0.0, wd = 0.0;  // continuous: 0, 0; discrete: 1, 1
    }
    double a, c, d, e;
    if (h > 0.0) {
      const double r = std::exp(s * h);
      a = r * std::cos(wd * h), c = r * std::sin(wd * h), d = -c, e = a;
    } else {
      a = s, c = wd, d = -wd, e = s;
    }
    put(2 * b, 2 * b, a);
    put(2 * b, 2 * b + 1, c);
    put(2 * b + 1, 2 * b, d);
    put(2 * b + 1, 2 * b + 1, e);
  }
  SparseMatrixD A(n, n), B(n, 1), C(1, n);
  A.setFromTriplets(t.begin(), t.end());
  std::vector<Eigen::Triplet<double>> tb, tc;
  for (int k = 0; k < 3; ++k) {
    Eigen::Index b = static_cast<Eigen::Index>(U(rng) * blocks) % blocks;
    if (b == where) b = (b + 1) % blocks;
    tb.emplace_back(static_cast<int>(perm[2 * b + 1]), 0, 1.0);
    tc.emplace_back(0, static_cast<int>(perm[2 * b]), 1.0);
  }
  B.setFromTriplets(tb.begin(), tb.end());
  C.setFromTriplets(tc.begin(), tc.end());
  const SparseStateSpace plant(A, B, C, Eigen::MatrixXd::Zero(1, 1), h);
  Eigen::MatrixXd Ac(2, 2);
  Ac << -1.0, 0.3, 0.0, -2.0;
  Eigen::MatrixXd Bc(2, 1), Cc(1, 2);
  Bc << 0.01, 0.02;
  Cc << -0.01, 0.01;
  if (h > 0.0) Ac << 0.9, 0.03, 0.0, 0.8;  // a stable discrete controller
  const StateSpace controller(Ac, Bc, Cc, Eigen::MatrixXd::Zero(1, 1), h);
  VerdictLoop v{form_sparse_closed_loop(plant, controller), hidden, {}};
  char buf[120];
  std::snprintf(buf, sizeof buf, "loop %d (%ld states, h = %g, hidden: %s)", index,
                static_cast<long>(n + 2), h, name(hidden));
  v.label = buf;
  return v;
}

void check(const VerdictLoop& v, bool dense_check) {
  const SparseSpectrum sp = sparse_boundary_spectrum(v.loop.A_cl, v.loop.sample_time);
  if (v.hidden != Hidden::None) {
    EXPECT_NE(sp.verdict, StabilityVerdict::Stable) << v.label << ": " << sp.verdict_reason;
  }
  if (v.hidden == Hidden::Unstable) {
    // Strictly unstable (1e-6 w into the right half-plane): never even "not established" where
    // the dense certificate runs.
    if (v.loop.A_cl.rows() <= SparseSpectrumOptions{}.certificate_limit) {
      EXPECT_EQ(sp.verdict, StabilityVerdict::Unstable) << v.label << ": " << sp.verdict_reason;
    }
  }
  if (!dense_check) return;
  const StabilityAssessment dense =
      assess_stability(Eigen::MatrixXd(v.loop.A_cl), v.loop.sample_time);
  // The same verdict, or one of the two not established (a marginal eigenvalue computed just
  // inside the boundary by one eigensolver and just outside by the other).
  EXPECT_TRUE(sp.verdict == dense.verdict || sp.verdict == StabilityVerdict::NotEstablished ||
              dense.verdict == StabilityVerdict::NotEstablished)
      << v.label << ": sparse " << to_string(sp.verdict) << " (" << sp.verdict_reason << "), dense "
      << to_string(dense.verdict) << " (" << dense.reason << ")";
  if (v.hidden == Hidden::None) {
    EXPECT_EQ(dense.verdict, StabilityVerdict::Stable) << v.label << ": " << dense.reason;
    EXPECT_EQ(sp.verdict, StabilityVerdict::Stable) << v.label << ": " << sp.verdict_reason;
  }
}

// Under the sanitizers (5 to 20 times slower) a quarter of the loops: the same code, fewer inputs.
#if defined(KEEL_TEST_INSTRUMENTED)
constexpr int kEvery = 4;
#else
constexpr int kEvery = 1;
#endif

// 300 states, every loop also through the dense path: 4 x 20 loops.
void dense_shard(int shard) {
  for (int i = 0; i < 20; i += kEvery) {
    const int index = shard * 20 + i;
    const Eigen::Index n = 298;
    check(verdict_loop(index, n, index % 2 ? 0.01 : 0.0), true);
  }
}

TEST(SparseVerdictStress, DenseComparable0) {
  dense_shard(0);
}
TEST(SparseVerdictStress, DenseComparable1) {
  dense_shard(1);
}
TEST(SparseVerdictStress, DenseComparable2) {
  dense_shard(2);
}
TEST(SparseVerdictStress, DenseComparable3) {
  dense_shard(3);
}

// Above the dense certificate limit (2000 and 10^4 states): 20 loops, never "stable".
void above_limit(int first, int count, Eigen::Index n) {
  for (int i = 0; i < count; i += kEvery) {
    const int index = first + i;
    const VerdictLoop v = verdict_loop(index, n, index % 2 ? 0.01 : 0.0);
    const SparseSpectrum sp = sparse_boundary_spectrum(v.loop.A_cl, v.loop.sample_time);
    EXPECT_NE(sp.verdict, StabilityVerdict::Stable) << v.label << ": " << sp.verdict_reason;
    EXPECT_FALSE(sp.verdict_reason.empty()) << v.label;
  }
}

TEST(SparseVerdictStress, AboveTheCertificateLimit2000) {
  above_limit(100, 16, 1998);
}
TEST(SparseVerdictStress, AboveTheCertificateLimit10000) {
  above_limit(116, 4, 9998);
}

}  // namespace
}  // namespace keel
