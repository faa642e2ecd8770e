// Implemented-controller responses: the errors vanish as the word length grows (about 2^-W), a
// full double mantissa reproduces the exact response, the closed-loop figures of a stable
// implementation approach the ideal loop's, and the stability flag is the eigenvalue test.
#include <gtest/gtest.h>

#include <cmath>

#include "models/uh60.hpp"
#include "studies/implementation_responses.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"

namespace keel::studies {
namespace {

TEST(ImplementationResponses, ErrorsShrinkWithWordLengthAndVanishAtFullPrecision) {
  const double h = 0.01;
  const std::vector<NamedRealization> forms = uh60_implementation_forms(h);
  ASSERT_EQ(forms.size(), 5u);
  // Every form is a realization of the same discrete controller: equal frequency responses.
  for (const NamedRealization& f : forms) {
    for (double w : {0.1, 1.0, 10.0, 100.0}) {
      EXPECT_LT(std::abs(f.controller.frequency_response(w)(0, 0) -
                         forms[0].controller.frequency_response(w)(0, 0)),
                1e-6 * std::abs(forms[0].controller.frequency_response(w)(0, 0)))
          << f.name << " at " << w;
    }
  }
  ImplementationResponseOptions o;
  o.word_lengths = {16, 24, 32};
  o.mantissa_bits = {20, 52};
  o.random_samples = 300;
  o.chirp_duration = 3.0;
  o.step_duration = 3.0;
  const std::vector<NamedRealization> two = {forms[3], forms[4]};  // normalized modal, optimal
  const nlohmann::json r = implementation_responses(models::uh60_plant(), two, o);
  ASSERT_EQ(r["rows"].size(), 2u * 5u);
  const StateSpace plant_d = discretize(models::uh60_plant(), h);
  for (std::size_t f = 0; f < 2; ++f) {
    const nlohmann::json* rows = &r["rows"][f * 5];
    auto mae = [&](int i, const char* key) { return rows[i][key].get<double>(); };
    // Fixed point W = 16, 24, 32: each 8 more bits cut the error by well over 10x.
    EXPECT_LT(mae(1, "mae_chirp"), mae(0, "mae_chirp") / 10.0) << two[f].name;
    EXPECT_LT(mae(2, "mae_chirp"), mae(1, "mae_chirp") / 10.0) << two[f].name;
    EXPECT_LT(mae(1, "mae_random"), mae(0, "mae_random") / 10.0) << two[f].name;
    // p = 52 is double precision up to the order of the sums: error at rounding level.
    EXPECT_LT(mae(4, "mae_chirp"), 1e-14) << two[f].name;
    EXPECT_LT(mae(4, "mae_step"), 1e-12) << two[f].name;
    for (int i = 0; i < 5; ++i) {
      // The stability flag is the eigenvalue test of the quantized loop.
      const int bits = rows[i]["bits"].get<int>();
      const StateSpace values =
          rows[i]["implementation"] == "fixed"
              ? quantize_realization(two[f].controller,
                                     coefficient_formats(two[f].controller, bits))
                    .values
              : round_realization_mantissa(two[f].controller, bits);
      EXPECT_EQ(rows[i]["stable"].get<bool>(), quantized_loop(plant_d, values).stable);
    }
    // At W = 32 the step figures are the ideal loop's to 1e-6.
    for (const char* k : {"rise_time", "overshoot_percent"}) {
      EXPECT_NEAR(mae(2, k), r["ideal"][k].get<double>(), 1e-6 * (1.0 + std::abs(mae(2, k)))) << k;
    }
  }
}

}  // namespace
}  // namespace keel::studies
