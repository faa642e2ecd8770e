// The stability-analysis report: its files and the agreement of its Nyquist counts with the
// closed-loop eigenvalues it lists (the numerics are tested in tests/synthesis), for the built-in
// loops and for case files (continuous SISO, discrete MIMO, and uh60.json = the built-in loop).
#include "studies/stability_analysis.hpp"

#include <gtest/gtest.h>

#include <string>

#include "base/error.hpp"
#include "case_util.hpp"
#include "problems/case_file.hpp"
#include "test_paths.hpp"

namespace keel::studies {
namespace {

TEST(StabilityAnalysis, Uh60ReportFilesAndCounts) {
  StabilityAnalysisOptions o;
  o.t_end = 300.0;
  const auto files = stability_analysis_report(builtin_stability_loop("uh60"), o);
  for (const char* f : {"report.md", "analysis.json", "nyquist.csv", "circle.csv", "simulation.csv",
                        "nyquist.png", "det.png", "circle.png", "simulation.png"}) {
    ASSERT_TRUE(files.count(f)) << f;
    EXPECT_FALSE(files.at(f).empty()) << f;
  }
  const nlohmann::json a = nlohmann::json::parse(files.at("analysis.json"));
  ASSERT_EQ(a["loops"].size(), 2u);
  for (const auto& l : a["loops"]) {
    EXPECT_EQ(l["open_loop_unstable"], 2);
    EXPECT_EQ(l["closed_loop_unstable_nyquist"], l["closed_loop_unstable_eigenvalues"]);
    EXPECT_EQ(l["closed_loop_unstable_eigenvalues"], 0);
    EXPECT_TRUE(l["reliable"].get<bool>());
    ASSERT_FALSE(l["sector_around_nominal"].is_null());
    EXPECT_TRUE(l["sector_from_zero"].is_null());
    for (const auto& s : l["simulations"]) {
      if (s["inside"].get<bool>()) {
        EXPECT_FALSE(s["diverged"].get<bool>()) << s["name"];
      } else {
        EXPECT_TRUE(s["diverged"].get<bool>() || s["final_ratio"].get<double>() > 1.0) << s["name"];
      }
    }
  }
  EXPECT_NE(files.at("report.md").find("certified sector"), std::string::npos);
}

TEST(StabilityAnalysis, QuadrotorMimoCounts) {
  StabilityAnalysisOptions o;
  o.sample_time = 0.0;
  o.t_end = 20.0;
  const nlohmann::json a = stability_analysis(builtin_stability_loop("quadrotor"), o);
  ASSERT_EQ(a["loops"].size(), 1u);
  const auto& l = a["loops"][0];
  EXPECT_EQ(l["closed_loop_unstable_nyquist"], 0);
  EXPECT_EQ(l["closed_loop_unstable_eigenvalues"], 0);
  EXPECT_EQ(l["margins"].size(), 3u);
}

TEST(StabilityAnalysis, RejectsBadOptions) {
  EXPECT_THROW(builtin_stability_loop("nope"), InvalidArgument);
  StabilityAnalysisOptions o;
  o.t_end = -1.0;
  EXPECT_THROW(stability_analysis(builtin_stability_loop("uh60"), o), InvalidArgument);
  StabilityLoop short_x0 = builtin_stability_loop("uh60");
  short_x0.x0.resize(2);
  EXPECT_THROW(stability_analysis(short_x0, {}), InvalidArgument);
}

// The unstable plant 1/(s^2 - 1) under the lead-lag: one unstable open-loop pole, a stable
// closed loop (the file states its poles), continuous and sampled; Nyquist agrees with the
// eigenvalues in both.
TEST(StabilityAnalysis, ContinuousCaseFileAndItsSampledLoop) {
  StabilityAnalysisOptions o;
  o.sample_time = 0.02;
  o.t_end = 20.0;
  const nlohmann::json a =
      stability_analysis(case_stability_loop(test::example_case("example_lead_lag.json")), o);
  EXPECT_EQ(a["case"], "example-lead-lag");
  ASSERT_EQ(a["loops"].size(), 2u);
  EXPECT_EQ(a["loops"][0]["loop"], "continuous");
  EXPECT_EQ(a["loops"][1]["loop"], "discrete");
  EXPECT_EQ(a["loops"][1]["sample_time"].get<double>(), 0.02);
  for (const auto& l : a["loops"]) {
    EXPECT_EQ(l["open_loop_unstable"], 1);
    EXPECT_EQ(l["closed_loop_unstable_eigenvalues"], 0);
    EXPECT_EQ(l["closed_loop_unstable_nyquist"], l["closed_loop_unstable_eigenvalues"]);
    EXPECT_TRUE(l["reliable"].get<bool>());
    EXPECT_EQ(l["margins"].size(), 1u);
  }
}

// A discrete 2x2 case: its own loop only (an --h is refused), the plant's integrator on the
// unit circle indented, a stable closed loop counted the same both ways, one margin per input.
TEST(StabilityAnalysis, DiscreteMimoCaseFile) {
  const StabilityLoop loop = case_stability_loop(test::example_case("discrete_mimo.json"));
  EXPECT_TRUE(loop.plant.is_discrete());
  EXPECT_EQ(loop.x0.size(), 5);
  StabilityAnalysisOptions o;
  EXPECT_THROW(stability_analysis(loop, o), InvalidArgument);  // sample_time 0.01 given
  o.sample_time = 0.0;
  o.t_end = 20.0;
  const nlohmann::json a = stability_analysis(loop, o);
  ASSERT_EQ(a["loops"].size(), 1u);
  const auto& l = a["loops"][0];
  EXPECT_EQ(l["loop"], "discrete");
  EXPECT_EQ(l["sample_time"].get<double>(), 0.1);
  EXPECT_EQ(l["open_loop_boundary"], 1);
  EXPECT_EQ(l["closed_loop_unstable_eigenvalues"], 0);
  EXPECT_EQ(l["closed_loop_unstable_nyquist"], 0);
  EXPECT_EQ(l["margins"].size(), 2u);
}

// problems/cases/uh60.json is the built-in loop: the same analysis but for the simulations, which
// start from another initial state (every plant state 0.1 instead of theta alone).
TEST(StabilityAnalysis, Uh60CaseFileIsTheBuiltInLoop) {
  StabilityAnalysisOptions o;
  o.t_end = 20.0;
  nlohmann::json from_file =
      stability_analysis(case_stability_loop(test::example_case("uh60.json")), o);
  nlohmann::json built_in = stability_analysis(builtin_stability_loop("uh60"), o);
  for (nlohmann::json* a : {&from_file, &built_in}) {
    a->erase("case");
    for (auto& l : (*a)["loops"]) l.erase("simulations");
  }
  EXPECT_EQ(from_file.dump(), built_in.dump());
}

}  // namespace
}  // namespace keel::studies
