// The envelope report: its files, their shapes, and their agreement with the model functions
// and the closed forms (the numbers themselves are checked in tests/models).
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "models/quadrotor_envelope.hpp"
#include "studies/quadrotor_envelope.hpp"

namespace keel::studies {
namespace {

std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> row;
    std::istringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

TEST(QuadrotorEnvelopeReport, FilesAgreeWithTheModel) {
  QuadrotorEnvelopeReportOptions o;
  o.t_end = 4.0;
  o.points = 5;
  const auto files = quadrotor_envelope_report(o);
  for (const char* name : {"envelope.md", "envelope.csv", "comparison.csv", "hover.csv",
                           "scheduled.csv", "pointwise.csv", "plots.gp", "envelope.png",
                           "margins.png", "attitudes.png", "rotors.png"}) {
    ASSERT_TRUE(files.count(name)) << name;
  }
  for (const char* png : {"envelope.png", "margins.png", "attitudes.png", "rotors.png"}) {
    EXPECT_EQ(files.at(png).substr(1, 3), "PNG") << png;
  }

  // envelope.csv: 6 axes x 5 points; the psid column of dphidd/dthetad is the closed form.
  const models::QuadrotorParameters p;
  const auto env = parse_csv(files.at("envelope.csv"));
  ASSERT_EQ(env.size(), 1u + 6u * 5u);
  const std::size_t columns = env[0].size();
  EXPECT_EQ(env[0][3], "dphidd/dthetad");
  for (std::size_t r = 1; r < env.size(); ++r) {
    ASSERT_EQ(env[r].size(), columns) << r;
    const int axis = std::stoi(env[r][0]);
    const double value = std::stod(env[r][2]);
    const double psid = axis == 5 ? value : 0.0;
    EXPECT_NEAR(std::stod(env[r][3]), psid * (p.Jy - p.Jz) / p.Jx, 1e-9);
    EXPECT_LT(std::stod(env[r][10]), 0.0);  // closed-loop abscissa
  }

  // comparison.csv: 5 initial conditions x 2 rotor models x 3 controllers; the hover-LQR run
  // from the seed's initial condition is simulate_quadrotor's.
  const auto cmp = parse_csv(files.at("comparison.csv"));
  ASSERT_EQ(cmp.size(), 1u + 5u * 2u * 3u);
  EXPECT_EQ(cmp[1][0], "seed");
  EXPECT_EQ(cmp[1][3], "hover LQR");
  EXPECT_EQ(cmp[1][4], "0");
  models::QuadrotorSimulationOptions so;
  so.t_end = o.t_end;
  const models::QuadrotorTrajectory tr = models::simulate_quadrotor(
      models::seed_initial_condition(), models::hover_attitude_lqr(p).K, p, so);
  EXPECT_NEAR(std::stod(cmp[1][6]), tr.settling_time_1mrad, 1e-9);

  // Main-condition trajectories: t_end / 0.01 + 1 samples and a header.
  const auto hover = parse_csv(files.at("hover.csv"));
  EXPECT_EQ(hover.size(), 1u + 401u);
  EXPECT_NEAR(std::stod(hover[1][7]), o.attitude, 1e-12);  // phi(0)
  EXPECT_NEAR(std::stod(hover[1][8]), o.rate, 1e-12);      // phid(0)

  const std::string& md = files.at("envelope.md");
  for (const char* section :
       {"### phid (rad/s)", "## K range", "## Gain schedule", "## Comparison", "pointwise LQR"}) {
    EXPECT_NE(md.find(section), std::string::npos) << section;
  }
}

TEST(QuadrotorEnvelopeReport, RejectsBadOptions) {
  QuadrotorEnvelopeReportOptions o;
  o.points = 4;
  EXPECT_THROW(quadrotor_envelope_report(o), InvalidArgument);
  o = {};
  o.t_end = -1.0;
  EXPECT_THROW(quadrotor_envelope_report(o), InvalidArgument);
  o = {};
  o.max_omega = std::nan("");
  EXPECT_THROW(quadrotor_envelope_report(o), InvalidArgument);
  o = {};
  o.rate = 50.0;
  EXPECT_THROW(quadrotor_envelope_report(o), InvalidArgument);
}

}  // namespace
}  // namespace keel::studies
