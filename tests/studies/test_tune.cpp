// LQR weight tuning of the quadrotor end to end: the constrained backends improve the objective
// while both constraints hold on an independent recomputation, the tuned K is the LQR gain of the
// reported weights, and solvers that cannot take the problem are refused with a reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "require_solvers.hpp"
#include "studies/tune.hpp"
#include "synthesis/riccati.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel::studies {
namespace {

Eigen::VectorXd to_vector(const nlohmann::json& a) {
  Eigen::VectorXd v(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) v[i] = a[i].get<double>();
  return v;
}

void expect_tuned_design_valid(const LqrWeightTuning& problem, const nlohmann::json& report) {
  ASSERT_FALSE(report["best"].is_null());
  const nlohmann::json& d = report["best"]["design"];
  const Eigen::VectorXd q = to_vector(d["q"]), r = to_vector(d["r"]);
  // Recompute the design from the reported weights with the kernels directly.
  Eigen::VectorXd x(9);
  x << q.array().log().matrix(), r.array().log().matrix();
  const LqrTunedDesign again = problem.design(x);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(d["K"][i][j].get<double>(), again.K(i, j), 1e-9 * again.K.norm());
    }
  }
  EXPECT_LE(again.spectral_abscissa, -problem.sigma_min() + 1e-6);
  EXPECT_LE(again.cost_ratio, 1.0 + problem.options().cost_margin + 1e-6);
  EXPECT_GE(again.cost_ratio, 1.0 - 1e-9);  // the nominal LQR gain is cost-optimal
  // The closed loop of the tuned gain from the nominal weights' point of view is stable and the
  // measure moved the right way.
  if (problem.options().objective == LqrTuningObjective::Psi) {
    EXPECT_GT(problem.nominal().psi_total / again.psi_total, 1.5);
  } else {
    EXPECT_GT(again.real_radius / problem.nominal().real_radius, 1.5);
    // r_R certified from above by its destabilizing perturbation of K.
    const RealStabilityRadius rr = real_stability_radius(problem.closed_loop(again.K));
    EXPECT_NEAR(rr.destabilizing_perturbation.norm() > 0 ? rr.radius : 0.0, again.real_radius,
                1e-6 * again.real_radius);
  }
}

TEST(QuadrotorTune, PsiIsReducedByEveryConstrainedGradientBackend) {
  KEEL_REQUIRE_SOLVERS("ipopt", "nlopt:lbfgs", "nlopt:slsqp");
  const LqrWeightTuning problem = quadrotor_lqr_tuning({});
  const nlohmann::json report =
      lqr_tuning_report("quadrotor", problem, {"ipopt", "nlopt:slsqp", "nlopt:lbfgs"}, {});
  ASSERT_EQ(report["runs"].size(), 3u);
  EXPECT_EQ(report["runs"][2]["status"], "refused");
  EXPECT_NE(report["runs"][2]["message"].get<std::string>().find("inequality"), std::string::npos);
  std::vector<double> f;
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(report["runs"][i]["accepted"].get<bool>()) << report["runs"][i]["solver"];
    f.push_back(report["runs"][i]["objective"].get<double>());
  }
  // Two independent backends reach the same constrained optimum.
  EXPECT_NEAR(f[0], f[1], 1e-3);
  expect_tuned_design_valid(problem, report);
  const std::string md = lqr_tuning_markdown(report);
  EXPECT_NE(md.find("| ipopt | nominal | converged"), std::string::npos);
  EXPECT_NE(md.find("refused"), std::string::npos);
  const std::string csv = lqr_tuning_csv(report);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);  // header + 3 runs
}

TEST(QuadrotorTune, RealRadiusIsIncreasedBySlsqp) {
  KEEL_REQUIRE_SOLVERS("nlopt:slsqp");
  LqrTuningOptions o;
  o.objective = LqrTuningObjective::RealRadius;
  // max r_R is non-smooth with several local maxima: from the nominal weights alone SLSQP stops
  // at 1.19x with OpenBLAS's LAPACK and above 1.5x with ATLAS's (last bits of the same
  // decompositions); two random starts besides make the best run reach the same optimum on both.
  o.random_starts = 2;
  const LqrWeightTuning problem = quadrotor_lqr_tuning(o);
  const nlohmann::json report = lqr_tuning_report("quadrotor", problem, {"nlopt:slsqp"}, {});
  EXPECT_TRUE(report["runs"][0]["accepted"].get<bool>());
  expect_tuned_design_valid(problem, report);
}

}  // namespace
}  // namespace keel::studies
