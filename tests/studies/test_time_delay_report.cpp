// The `keel delay` report: its files, and the relations its figures must satisfy (the numerics
// themselves are tested in tests/synthesis/test_time_delay.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "base/error.hpp"
#include "studies/time_delay.hpp"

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

}  // namespace
}  // namespace keel::studies
