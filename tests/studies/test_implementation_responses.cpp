// Implemented-controller responses: the errors vanish as the word length grows (about 2^-W), a
// full double mantissa reproduces the exact response, the closed-loop figures of a stable
// implementation approach the ideal loop's, and the stability flag is the eigenvalue test; for case
// files, the steady state against the closed form, the discrete-plant path against the sampled
// continuous plant, and a discrete MIMO loop.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "base/error.hpp"
#include "case_util.hpp"
#include "models/uh60.hpp"
#include "problems/case_file.hpp"
#include "studies/implementation_responses.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"
#include "test_paths.hpp"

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

// The lead-lag loop of problems/cases/example_lead_lag.json: G(0) = -1, C(0) = 50 (0.5)(0.1) /
// ((10)(0.01)) = 25, unity negative feedback, so the output settles to L(0) / (1 + L(0)) r =
// 25/24 r (no integral action); the report's figures are measured against that.
TEST(ImplementationResponses, CaseFileSteadyStateIsTheClosedForm) {
  const CaseResponsesLoop loop =
      case_responses_loop(test::example_case("example_lead_lag.json"), 0.01);
  EXPECT_FALSE(loop.plant.is_discrete());
  ASSERT_EQ(loop.forms.size(), 5u);             // given, modal, normalized modal, Schur, balanced
  EXPECT_GT(loop.options.step_duration, 20.0);  // the slowest pole, -0.217: ten 4.6 s
  ImplementationResponseOptions o = loop.options;
  o.word_lengths = {16};
  o.mantissa_bits = {20};
  const nlohmann::json r = implementation_responses(loop.plant, loop.forms, o);
  EXPECT_NEAR(r["steady_state"].get<double>(), 0.1 * 25.0 / 24.0, 1e-12);
  EXPECT_TRUE(r["ideal"]["settling_time"].is_number());
  EXPECT_EQ(r["plant"], "continuous");
  EXPECT_EQ(r["rows"].size(), 10u);
}

// A discrete plant is stepped at its samples: with one output point per period the sampled
// continuous plant (exact between samples) gives the same report as its ZOH discretization.
TEST(ImplementationResponses, DiscretePlantMatchesTheSampledContinuousOne) {
  const CaseResponsesLoop loop =
      case_responses_loop(test::example_case("example_lead_lag.json"), 0.01);
  ImplementationResponseOptions o = loop.options;
  o.substeps = 1;
  o.word_lengths = {12};
  o.mantissa_bits = {10};
  const nlohmann::json c = implementation_responses(loop.plant, loop.forms, o);
  const nlohmann::json d = implementation_responses(discretize(loop.plant, 0.01), loop.forms, o);
  EXPECT_EQ(d["plant"], "discrete");
  ASSERT_EQ(c["rows"].size(), d["rows"].size());
  auto near = [](const nlohmann::json& a, const nlohmann::json& b, const std::string& what) {
    if (a.is_number() && b.is_number()) {
      EXPECT_NEAR(a.get<double>(), b.get<double>(), 1e-9 * (1.0 + std::abs(a.get<double>())))
          << what;
    } else {
      EXPECT_EQ(a, b) << what;
    }
  };
  near(c["steady_state"], d["steady_state"], "steady state");
  for (const char* k : {"rise_time", "settling_time", "overshoot_percent"}) {
    near(c["ideal"][k], d["ideal"][k], std::string("ideal ") + k);
  }
  for (std::size_t i = 0; i < c["rows"].size(); ++i) {
    for (const auto& [key, value] : c["rows"][i].items()) {
      near(value, d["rows"][i][key], "row " + std::to_string(i) + " " + key);
    }
  }
}

// problems/cases/discrete_mimo.json: two channels, the chirp ended below the 5 Hz Nyquist
// frequency, the steady state (a linear solve) where the simulated ideal response ends (its
// slowest pole, |z| = 0.91, has decayed 10^-8 in the 20 s run), and the double-precision-like
// float (p = 40) reproducing the exact responses.
TEST(ImplementationResponses, DiscreteMimoCaseFile) {
  const CaseResponsesLoop loop = case_responses_loop(test::example_case("discrete_mimo.json"), 0.1);
  EXPECT_TRUE(loop.plant.is_discrete());
  EXPECT_LT(loop.options.chirp_f1, 5.0);
  ImplementationResponseOptions o = loop.options;
  o.word_lengths = {16};
  o.mantissa_bits = {40};
  const auto files = implementation_responses_report(loop.plant, loop.forms, o);
  const nlohmann::json r = nlohmann::json::parse(files.at("responses.json"));
  EXPECT_EQ(r["channels"], 2);
  const std::string& step = files.at("step.csv");
  const std::size_t last = step.rfind('\n', step.size() - 2) + 1;
  const std::size_t comma = step.find(',', last);
  const double ideal_end = std::stod(step.substr(comma + 1));
  EXPECT_NEAR(ideal_end, r["steady_state"].get<double>(), 1e-6);
  for (const auto& row : r["rows"]) {
    EXPECT_TRUE(row["stable"].get<bool>()) << row["form"];
    if (row["implementation"] == "float") {
      EXPECT_LT(row["mae_chirp"].get<double>(), 1e-9) << row["form"];
      EXPECT_LT(row["mae_step"].get<double>(), 1e-9) << row["form"];
    }
  }
  EXPECT_THROW(case_responses_loop(test::example_case("discrete_mimo.json"), 0.2), InvalidArgument);
}

}  // namespace
}  // namespace keel::studies
