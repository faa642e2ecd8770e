// certified_gaps_json (studies/bounds.hpp): the Psi gap is never negative and the r_R ratio never
// above 1, the two invariants of the bounds over all realizations (docs/certificates.md);
// rounding-level violations are reported at the invariant with a note, larger ones as undefined.
#include <gtest/gtest.h>

#include <cmath>

#include "studies/bounds.hpp"
#include "studies/json_util.hpp"

namespace keel::studies {
namespace {

using nlohmann::json;

json bounds(double psi_bound, double radius_bound) {
  return {{"psi_lower_bound", psi_bound}, {"real_radius_upper_bound", radius_bound}};
}

TEST(CertifiedGaps, OrdinaryFiguresAreTheirQuotients) {
  const json g = certified_gaps_json(bounds(64.0, 0.5), 80.0, 0.25);
  EXPECT_DOUBLE_EQ(g["psi_certified_gap"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(g["real_radius_certified_ratio"].get<double>(), 0.5);
  EXPECT_EQ(g["psi_certified_gap_note"], "");
  EXPECT_EQ(g["real_radius_certified_ratio_note"], "");
}

TEST(CertifiedGaps, RoundingBelowTheBoundIsZeroWithANote) {
  // Psi one ulp-scale below its bound (the -4.4e-16 of issue 37), r_R just above its bound.
  const double psi_bound = 214.3169;
  const json g = certified_gaps_json(bounds(psi_bound, 0.0221), psi_bound * (1.0 - 4.4e-16),
                                     0.0221 * (1.0 + 3e-12));
  EXPECT_EQ(g["psi_certified_gap"].get<double>(), 0.0);
  EXPECT_NE(g["psi_certified_gap_note"].get<std::string>().find("within rounding"),
            std::string::npos);
  EXPECT_EQ(g["real_radius_certified_ratio"].get<double>(), 1.0);
  EXPECT_NE(g["real_radius_certified_ratio_note"].get<std::string>().find("within rounding"),
            std::string::npos);
}

TEST(CertifiedGaps, RealViolationsAreUndefinedWithTheReason) {
  const json g = certified_gaps_json(bounds(100.0, 0.1), 99.0, 0.11);
  EXPECT_TRUE(g["psi_certified_gap"].is_null());
  EXPECT_NE(g["psi_certified_gap_note"].get<std::string>().find("below its lower bound"),
            std::string::npos);
  EXPECT_TRUE(g["real_radius_certified_ratio"].is_null());
  EXPECT_NE(g["real_radius_certified_ratio_note"].get<std::string>().find("above its upper"),
            std::string::npos);
}

TEST(CertifiedGaps, MissingFiguresGiveNoGap) {
  const json g = certified_gaps_json(
      {{"psi_lower_bound", nullptr}, {"real_radius_upper_bound", nullptr}}, json(nullptr), 0.2);
  EXPECT_TRUE(g["psi_certified_gap"].is_null());
  EXPECT_TRUE(g["real_radius_certified_ratio"].is_null());
}

}  // namespace
}  // namespace keel::studies
