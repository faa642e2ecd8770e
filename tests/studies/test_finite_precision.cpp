// The UH-60 finite-precision report: five forms (TF, modal, normalized modal, balanced, optimum),
// word-length searches consistent with their per-W stability lists, and the Markdown table.
#include <gtest/gtest.h>

#include <string>

#include "base/error.hpp"
#include "studies/finite_precision.hpp"

namespace keel::studies {
namespace {

TEST(FinitePrecisionReport, Uh60TableIsConsistent) {
  const nlohmann::json r = uh60_finite_precision(models::Uh60Variant::RadianConsistent, 0.01);
  ASSERT_EQ(r["forms"].size(), 5u) << r["optimum"].dump();
  for (const auto& f : r["forms"]) {
    const auto& fx = f["fixed_point"];
    const int w = fx["min_stable_word_length"].get<int>();
    ASSERT_GE(w, 2) << f["name"];
    for (int W = w; W <= 32; ++W)
      EXPECT_TRUE(fx["stable_by_word_length"][std::to_string(W)].get<bool>());
    if (w > 2) {
      EXPECT_FALSE(fx["stable_by_word_length"][std::to_string(w - 1)].get<bool>());
    }
    EXPECT_EQ(fx["stable"]["24"].get<bool>(),
              w <= 24 || fx["stable_by_word_length"]["24"].get<bool>());
    EXPECT_GE(f["float"]["min_stable_mantissa_bits"].get<int>(), 1);
    EXPECT_LT(f["spectral_radius"].get<double>(), 1.0);
  }
  EXPECT_LT(r["forms"][4]["psi_total"].get<double>(), r["forms"][0]["psi_total"].get<double>());
  const std::string md = uh60_finite_precision_markdown(r);
  EXPECT_NE(md.find("| W_min fixed (round)"), std::string::npos);
  EXPECT_NE(md.find("optimal (min Psi"), std::string::npos);
}

TEST(FinitePrecisionReport, RejectsBadSampleTime) {
  EXPECT_THROW(uh60_finite_precision(models::Uh60Variant::RadianConsistent, 0.0), InvalidArgument);
}

}  // namespace
}  // namespace keel::studies
