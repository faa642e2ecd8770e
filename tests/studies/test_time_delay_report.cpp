// The `keel delay` report: its files, and the relations its figures must satisfy (the numerics
// themselves are tested in tests/synthesis/test_time_delay.cpp), for the UH-60 loop and for case
// files (continuous SISO, continuous MIMO; discrete models refused).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "base/error.hpp"
#include "case_util.hpp"
#include "problems/case_file.hpp"
#include "studies/time_delay.hpp"
#include "synthesis/discretize.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace keel::studies {
namespace {

TEST(DelayReport, Uh60FiguresAreConsistent) {
  DelayReportOptions o;
  const auto files = delay_report_files(o);
  for (const char* f : {"report.md", "report.json", "step.csv", "radius.csv", "effect.csv",
                        "plots.gp", "step.png", "radius.png", "fragility.png"}) {
    ASSERT_TRUE(files.count(f)) << f;
    EXPECT_FALSE(files.at(f).empty()) << f;
  }
  EXPECT_EQ(files.at("step.png").substr(1, 3), "PNG");
  const nlohmann::json r = nlohmann::json::parse(files.at("report.json"));
  const double h = r["sample_time"].get<double>();
  const nlohmann::json &c = r["continuous"], &s = r["sampled"];
  // The hold costs about h/2 of the continuous margin (O(h^2) convergence is tested elsewhere).
  const double lost = c["delay"].get<double>() - s["delay"].get<double>();
  EXPECT_NEAR(lost, h / 2, 0.1 * h / 2);
  const int margin = s["integer_margin"].get<int>();
  EXPECT_EQ(margin, static_cast<int>(std::floor(s["delay_samples"].get<double>())));
  EXPECT_EQ(margin, static_cast<int>(std::ceil(s["phase_estimate_samples"].get<double>())) - 1);
  EXPECT_NEAR(s["critical_frequency"].get<double>(), c["frequency"].get<double>(),
              0.01 * c["frequency"].get<double>());

  // Default table: d = 0 .. margin + 1; stable exactly up to the margin.
  ASSERT_EQ(r["delays"].size(), static_cast<std::size_t>(margin + 2));
  const nlohmann::json& d0 = r["delays"][0];
  for (const auto& row : r["delays"]) {
    const int d = row["d"].get<int>();
    EXPECT_EQ(row["stable"].get<bool>(), d <= margin) << d;
    EXPECT_EQ(row["realizations"].empty(), d > margin) << d;
    for (const auto& f : row["realizations"]) {
      EXPECT_GT(f["real_radius"].get<double>(), 0.0) << d;
    }
  }
  EXPECT_EQ(d0["step"]["mae_vs_ideal"].get<double>(), 0.0);

  // The predictor: the undelayed loop's slowest pole and damping, and its response d samples
  // later, for a delay the plain loop survives and one it does not.
  ASSERT_EQ(r["compensation"]["cases"].size(), 2u);
  for (const auto& cs : r["compensation"]["cases"]) {
    const int d = cs["d"].get<int>();
    const auto &u = cs["uncompensated"], &k = cs["compensated"];
    EXPECT_EQ(u["spectral_radius"].get<double>() < 1.0, d <= margin);
    EXPECT_NEAR(k["spectral_radius"].get<double>(), d0["spectral_radius"].get<double>(), 1e-9);
    EXPECT_NEAR(k["min_damping"].get<double>(), d0["min_damping"].get<double>(), 1e-6);
    EXPECT_LT(k["mae_vs_ideal_delayed"].get<double>(), 1e-12);
    EXPECT_NEAR(k["step"]["overshoot_percent"].get<double>(),
                d0["step"]["overshoot_percent"].get<double>(), 1e-9);
    EXPECT_NEAR(k["step"]["settling_time"].get<double>(),
                d0["step"]["settling_time"].get<double>() + d * h, 1e-9);
    EXPECT_TRUE(k["psi_total"].is_null());
    EXPECT_GT(k["real_radius"].get<double>(), 0.0);
    EXPECT_GT(k["extra_delay_margin"].get<double>(), 0.0);
  }
}

TEST(DelayReport, RejectsBadOptions) {
  DelayReportOptions o;
  o.sample_time = 0.0;
  EXPECT_THROW(delay_report(o), InvalidArgument);
  o = {};
  o.delays = {0, -1};
  EXPECT_THROW(delay_report(o), InvalidArgument);
  o = {};
  o.compensate = {-2};
  EXPECT_THROW(delay_report(o), InvalidArgument);
  o = {};
  o.step_duration = -1.0;
  EXPECT_THROW(delay_report(o), InvalidArgument);
}

// What every delay report must satisfy: the integer margin is the floor of the sampled one, a
// delay is stable exactly up to it, and the predictor gives back the undelayed loop: its poles
// are the undelayed loop's, the observer's and zeros (so its spectral radius is the larger of the
// two), its response the undelayed one d samples later (overshoot the same, settling d h later).
void expect_delay_relations(const nlohmann::json& r) {
  const double h = r["sample_time"].get<double>();
  const nlohmann::json& s = r["sampled"];
  const int margin = s["integer_margin"].get<int>();
  if (s["delay_samples"].is_number()) {  // null for a discrete plant (integer delays only)
    EXPECT_EQ(margin, static_cast<int>(std::floor(s["delay_samples"].get<double>())));
  }
  const nlohmann::json& d0 = r["delays"][0];
  ASSERT_EQ(d0["d"], 0);
  EXPECT_EQ(d0["step"]["mae_vs_ideal"].get<double>(), 0.0);
  for (const auto& row : r["delays"]) {
    const int d = row["d"].get<int>();
    EXPECT_EQ(row["stable"].get<bool>(), d <= margin) << d;
  }
  for (const auto& cs : r["compensation"]["cases"]) {
    const int d = cs["d"].get<int>();
    const auto& k = cs["compensated"];
    double observer = 0.0;
    for (const auto& p : r["compensation"]["observer_poles"]) {
      observer = std::max(observer, std::hypot(p[0].get<double>(), p[1].get<double>()));
    }
    EXPECT_NEAR(k["spectral_radius"].get<double>(),
                std::max(d0["spectral_radius"].get<double>(), observer), 1e-9)
        << d;
    EXPECT_LT(k["mae_vs_ideal_delayed"].get<double>(), 1e-12);
    EXPECT_NEAR(k["step"]["overshoot_percent"].get<double>(),
                d0["step"]["overshoot_percent"].get<double>(), 1e-9);
    EXPECT_NEAR(k["step"]["settling_time"].get<double>(),
                d0["step"]["settling_time"].get<double>() + d * h, 1e-9);
  }
}

// The sample time of the continuous case-file tests: 0.01 s; 0.05 s under the sanitizers (the
// same relations on fewer samples: margins of a few samples instead of 20, shorter scans).
constexpr double kCaseSampleTime = test::kInstrumented ? 0.05 : 0.01;
// The 2 x 2 loop below keeps a delay margin of at least a sample at 0.02 s (none at 0.05 s).
constexpr double kMimoSampleTime = test::kInstrumented ? 0.02 : 0.01;

// Options of the case-file tests: sample time h, the delays of the effect table, one delay to
// compensate (the defaults re-search the optimum at every stable delay up to the margin).
DelayReportOptions case_options(double h, std::vector<int> delays, int compensate) {
  DelayReportOptions o;
  o.sample_time = h;
  o.delays = std::move(delays);
  o.compensate = {compensate};
  return o;
}

// The lead-lag example (continuous SISO, no integral action): the continuous margin exists and
// the hold costs about h/2 of it; the step figures are measured against the steady state 25/24 of
// the step (G(0) = -1, C(0) = 25), so the settling time is finite.
TEST(DelayReport, ContinuousCaseFile) {
  const DelayLoop loop =
      case_delay_loop(test::example_case("example_lead_lag.json"), kCaseSampleTime);
  // Ten time constants of the slowest pole (-0.217: 46 s), as keel delay FILE runs it.
  const DelayReportOptions o =
      with_step_run_for(loop, case_options(kCaseSampleTime, {0, 1, 40}, 5));
  EXPECT_GT(o.step_duration, 40.0);
  EXPECT_EQ(loop.forms.front().name, "given");
  EXPECT_EQ(loop.forms.back().name, "optimal (d = 0)");
  const nlohmann::json r = delay_report(loop, o);
  EXPECT_EQ(r["case"], "example-lead-lag");
  EXPECT_NEAR(r["steady_state"].get<double>(), 0.1 * 25.0 / 24.0, 1e-12);
  const double lost = r["continuous"]["delay"].get<double>() - r["sampled"]["delay"].get<double>();
  EXPECT_NEAR(lost, o.sample_time / 2, 0.1 * o.sample_time / 2);
  EXPECT_TRUE(r["delays"][0]["step"]["settling_time"].is_number());
  expect_delay_relations(r);
}

// A continuous 2 x 2 loop: no continuous (phase) margin, which is SISO, and a note saying so; the
// sampled margin, the effect table and the predictor (Kalman measurement noise I_2) as for SISO.
TEST(DelayReport, ContinuousMimoCase) {
  const CaseFile c = parse_case_json(R"({"name": "continuous-mimo",
    "plant": {"type": "state_space", "A": [[-1, 0.2], [0, -2]], "B": [[1, 0], [0, 1]],
              "C": [[1, 0], [0, 1]]},
    "controller": {"type": "state_space", "A": [[-5, 0], [0, -4]], "B": [[1, 0], [0, 1]],
                   "C": [[200, 0], [0, 100]], "D": [[20, 0], [0, 10]]},
    "interconnection": {"feedback_sign": -1}})",
                                     "continuous-mimo.json");
  const nlohmann::json r = delay_report(case_delay_loop(c, kMimoSampleTime),
                                        case_options(kMimoSampleTime, {0, 1, 30}, 1));
  EXPECT_EQ(r["channels"], 2);
  EXPECT_TRUE(r["continuous"]["delay"].is_null());
  EXPECT_TRUE(r["continuous"].contains("note"));
  EXPECT_TRUE(r["sampled"]["phase_estimate_samples"].is_null());
  EXPECT_GT(r["sampled"]["integer_margin"].get<int>(), 0);
  expect_delay_relations(r);
  EXPECT_NE(delay_report_markdown(r).find("the phase margin is a SISO measure"), std::string::npos);
}

// A discrete plant has integer delays only: the ZOH discretization of the lead-lag example's plant
// gives the continuous report's integer margin, its effect table (spectral radii to 1e-12, step
// figures to 1e-9: the sampled-data run is exact at the samples) and its predictor, whose extra
// integer margin is the floor of the continuous one's fractional margin.
TEST(DelayReport, DiscretePlantAgreesWithTheSampledContinuousOne) {
  const DelayLoop continuous =
      case_delay_loop(test::example_case("example_lead_lag.json"), kCaseSampleTime);
  const DelayReportOptions o =
      with_step_run_for(continuous, case_options(kCaseSampleTime, {0, 3, 40}, 5));
  DelayLoop discrete = continuous;
  discrete.plant = discretize(continuous.plant, o.sample_time);
  discrete.continuous_controller.reset();
  const nlohmann::json c = delay_report(continuous, o);
  const nlohmann::json d = delay_report(discrete, o);
  EXPECT_TRUE(d["sampled"]["delay"].is_null());
  EXPECT_TRUE(d["continuous"].contains("note"));
  EXPECT_EQ(d["sampled"]["integer_margin"], c["sampled"]["integer_margin"]);
  ASSERT_EQ(c["delays"].size(), d["delays"].size());
  for (std::size_t i = 0; i < c["delays"].size(); ++i) {
    const auto &a = c["delays"][i], &b = d["delays"][i];
    EXPECT_NEAR(a["spectral_radius"].get<double>(), b["spectral_radius"].get<double>(), 1e-12);
    for (const char* k : {"overshoot_percent", "settling_time", "mae_vs_ideal"}) {
      if (a["step"][k].is_number()) {
        EXPECT_NEAR(a["step"][k].get<double>(), b["step"][k].get<double>(), 1e-9) << i << k;
      } else {
        EXPECT_EQ(a["step"][k], b["step"][k]) << i << k;
      }
    }
  }
  const auto &kc = c["compensation"]["cases"][0]["compensated"],
             &kd = d["compensation"]["cases"][0]["compensated"];
  EXPECT_EQ(kd["extra_delay_margin_samples"].get<double>(),
            std::floor(kc["extra_delay_margin_samples"].get<double>()));
  EXPECT_NEAR(kd["step"]["settling_time"].get<double>(), kc["step"]["settling_time"].get<double>(),
              1e-9);
  expect_delay_relations(d);
}

// problems/cases/discrete_mimo.json (both models discrete, 2 x 2): the integer-delay report and
// its relations.
TEST(DelayReport, DiscreteMimoCaseFile) {
  const DelayLoop loop = case_delay_loop(test::example_case("discrete_mimo.json"), 0.1);
  const DelayReportOptions o = with_step_run_for(loop, case_options(0.1, {0, 2, 40}, 3));
  EXPECT_TRUE(loop.plant.is_discrete());
  EXPECT_FALSE(loop.continuous_controller.has_value());
  const nlohmann::json r = delay_report(loop, o);
  EXPECT_EQ(r["channels"], 2);
  EXPECT_GT(r["sampled"]["integer_margin"].get<int>(), 2);
  expect_delay_relations(r);
  EXPECT_THROW(case_delay_loop(test::example_case("discrete_mimo.json"), 0.2), InvalidArgument);
}

}  // namespace
}  // namespace keel::studies
