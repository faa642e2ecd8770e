// Family (a) of the r_R stress loops (stress_loops.hpp): lightly damped plants with close
// closed-loop pole pairs, where the frequency scan alone can land on the lower of two narrow
// peaks. The certified r_R may never exceed the reference's verified destabilizing perturbation
// by more than 1e-8 (relative); the scan alone (certify = false) is run beside it and the number
// of loops it overstates is reported (docs/fragility.md records the figures).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "stress_loops.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel {
namespace {

// Loops per test: 6 shards of 50 make the 300 loops of the family; under the sanitizers (5 to 20
// times slower) the first 10 of each shard, the same code on fewer inputs.
#if defined(KEEL_TEST_INSTRUMENTED)
constexpr int kShardSize = 10;
#else
constexpr int kShardSize = 50;
#endif
constexpr int kShardStride = 50;

struct ShardTally {
  int loops = 0, scan_overstated = 0, loosened = 0;
  double worst_scan = 0.0, worst_certified = -1.0;
};

void run_shard(int shard) {
  ShardTally t;
  for (int i = shard * kShardStride; i < shard * kShardStride + kShardSize; ++i) {
    const test::StressLoop s = test::stress_loop(i);
    const test::ReferenceRadius ref = test::reference_real_radius(s.loop);
    ASSERT_TRUE(std::isfinite(ref.radius)) << s.label;
    // The reference is an upper bound on the true r_R: its perturbation destabilizes.
    ASSERT_LT(ref.boundary_miss, 1e-6) << s.label;
    const RealStabilityRadius r = real_stability_radius(s.loop);
    EXPECT_TRUE(r.certified) << s.label << ": " << r.not_certified_reason;
    if (r.certified && r.certified_tolerance > 1e-9) ++t.loosened;
    const double excess = r.radius / ref.radius - 1.0;
    EXPECT_LE(excess, 1e-8) << s.label << ": r_R " << r.radius << ", reference " << ref.radius
                            << " at " << ref.frequency << " rad/s (keel's peak at " << r.frequency
                            << ")";
    // keel's own perturbation is destabilizing, so r_R is not understated either.
    ASSERT_GT(r.destabilizing_perturbation.size(), 0) << s.label;
    const double norm =
        Eigen::JacobiSVD<Eigen::MatrixXd>(r.destabilizing_perturbation).singularValues()(0);
    EXPECT_NEAR(norm, r.radius, 1e-6 * r.radius) << s.label;
    StabilityRadiusOptions scan;
    scan.certify = false;
    const RealStabilityRadius old = real_stability_radius(s.loop, scan);
    const double old_excess = old.radius / ref.radius - 1.0;
    ++t.loops;
    if (old_excess > 1e-8) ++t.scan_overstated;
    t.worst_scan = std::max(t.worst_scan, old_excess);
    t.worst_certified = std::max(t.worst_certified, excess);
  }
  std::printf(
      "[stress shard %d] %d loops: scan alone overstated %d (largest %.3g relative); certified "
      "largest excess over the reference %.3g; %d certified at a loosened level\n",
      shard, t.loops, t.scan_overstated, t.worst_scan, t.worst_certified, t.loosened);
  ::testing::Test::RecordProperty("scan_overstated", t.scan_overstated);
  ::testing::Test::RecordProperty("worst_scan", std::to_string(t.worst_scan));
  ::testing::Test::RecordProperty("worst_certified", std::to_string(t.worst_certified));
}

TEST(RadiusStress, Shard0) {
  run_shard(0);
}
TEST(RadiusStress, Shard1) {
  run_shard(1);
}
TEST(RadiusStress, Shard2) {
  run_shard(2);
}
TEST(RadiusStress, Shard3) {
  run_shard(3);
}
TEST(RadiusStress, Shard4) {
  run_shard(4);
}
TEST(RadiusStress, Shard5) {
  run_shard(5);
}

}  // namespace
}  // namespace keel
