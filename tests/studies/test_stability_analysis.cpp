// The stability-analysis report: its files and the agreement of its Nyquist counts with the
// closed-loop eigenvalues it lists (the numerics are tested in tests/synthesis).
#include "studies/stability_analysis.hpp"

#include <gtest/gtest.h>

#include <string>

#include "base/error.hpp"

namespace keel::studies {
namespace {

TEST(StabilityAnalysis, Uh60ReportFilesAndCounts) {
  StabilityAnalysisOptions o;
  o.t_end = 300.0;
  const auto files = stability_analysis_report(o);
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
  o.case_name = "quadrotor";
  o.sample_time = 0.0;
  o.t_end = 20.0;
  const nlohmann::json a = stability_analysis(o);
  ASSERT_EQ(a["loops"].size(), 1u);
  const auto& l = a["loops"][0];
  EXPECT_EQ(l["closed_loop_unstable_nyquist"], 0);
  EXPECT_EQ(l["closed_loop_unstable_eigenvalues"], 0);
  EXPECT_EQ(l["margins"].size(), 3u);
}

TEST(StabilityAnalysis, RejectsBadOptions) {
  StabilityAnalysisOptions o;
  o.case_name = "nope";
  EXPECT_THROW(stability_analysis(o), InvalidArgument);
  o.case_name = "uh60";
  o.t_end = -1.0;
  EXPECT_THROW(stability_analysis(o), InvalidArgument);
}

}  // namespace
}  // namespace keel::studies
