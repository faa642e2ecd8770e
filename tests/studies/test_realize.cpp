// The UH-60 realization search end to end: every gradient-based backend reaches the same
// min-Psi point from the Schur/QR start (a stationary point: the gradient vanishes there), the
// max-r_R search beats every standard form, and every accepted result is a validated
// realization of the same controller.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "require_solvers.hpp"
#include "solvers/multistart.hpp"
#include "solvers/registry.hpp"
#include "studies/realize.hpp"
#include "test_util.hpp"

namespace keel::studies {
namespace {

TEST(RealizeUh60, GradientBackendsAgreeOnTheMinPsiOptimum) {
  KEEL_REQUIRE_SOLVERS("ceres:bfgs", "ceres:lbfgs", "ceres:ncg", "ipopt", "nlopt:ccsaq",
                       "nlopt:lbfgs", "nlopt:mma", "nlopt:slsqp");
  const RealizationSearch search =
      uh60_realization_search(models::Uh60Variant::RadianConsistent, 0.0, {});
  const Eigen::VectorXd x0 = test::named(search.starting_points(), "schur-qr").x;
  std::vector<double> psi;
  for (const std::string name : {"ipopt", "nlopt:lbfgs", "nlopt:slsqp", "nlopt:mma", "nlopt:ccsaq",
                                 "ceres:lbfgs", "ceres:bfgs", "ceres:ncg"}) {
    const std::unique_ptr<Solver> solver = make_solver(name);
    SolverOptions so = realization_solver_options(name, search, 1e-12);
    const SolverResult r = solver->solve(search, x0, so);
    ASSERT_TRUE(r.converged()) << name << ": " << r.message;
    const RealizationValidation v = validate_realization(search, r.x);
    EXPECT_TRUE(v.passed) << name << ": " << (v.reasons.empty() ? "" : v.reasons[0]);
    // Stationarity: the gradient of log Psi in the (order-one) variables is ~0.
    EXPECT_LT(search.gradient(r.x).norm(), 1e-5) << name;
    psi.push_back(v.psi);
  }
  const double best = *std::min_element(psi.begin(), psi.end());
  for (double p : psi) EXPECT_NEAR(p, best, 1e-6 * best);
}

// The search's variables are relative to the reference transform: the registry's NLopt entries
// take its first step of 0.1 (RealizationSearch::initial_step), the other backends none.
TEST(RealizeUh60, SolverOptionsTakeTheSearchsInitialStep) {
  KEEL_REQUIRE_SOLVERS("ceres:lbfgs", "ipopt", "nlopt:bobyqa");
  const RealizationSearch search =
      uh60_realization_search(models::Uh60Variant::RadianConsistent, 0.0, {});
  const SolverOptions nlopt = realization_solver_options("nlopt:bobyqa", search, 1e-10);
  EXPECT_EQ(nlopt.tolerance, 1e-10);
  EXPECT_EQ(nlopt.backend_options, (std::map<std::string, std::string>{{"initial_step", "0.1"}}));
  EXPECT_TRUE(realization_solver_options("ipopt", search, 1e-10).backend_options.empty());
  EXPECT_TRUE(realization_solver_options("ceres:lbfgs", search, 1e-10).backend_options.empty());
}

TEST(RealizeUh60, MaxRealRadiusBeatsEveryStandardForm) {
  KEEL_REQUIRE_SOLVERS("nlopt:bobyqa");
  RealizationSearchOptions o;
  o.objective = RealizationObjective::RealRadius;
  const RealizationSearch search =
      uh60_realization_search(models::Uh60Variant::RadianConsistent, 0.0, o);
  const std::unique_ptr<Solver> solver = make_solver("nlopt:bobyqa");
  const nlohmann::json r =
      realize("uh60", search, *solver, realization_solver_options("nlopt:bobyqa", search, 1e-10));
  ASSERT_FALSE(r["best"].is_null());
  const double found = r["best"]["real_radius"].get<double>();
  for (const auto& f : r["standard_forms"]) {
    EXPECT_GE(found, f["real_radius"].get<double>()) << f["name"];
  }
  EXPECT_LT(r["best"]["validation"]["frequency_response_error"].get<double>(), 1e-9);
}

}  // namespace
}  // namespace keel::studies

namespace keel::studies {
namespace {

// "no accepted run" says why: the common status and message, or the count of each status.
TEST(RealizeReport, NoAcceptedRunSaysWhy) {
  const nlohmann::json alike = {
      {"runs",
       {{{"start", "identity"}, {"status", "refused"}, {"message", "no constraints"}},
        {{"start", "modal"}, {"status", "refused"}, {"message", "no constraints"}}}}};
  EXPECT_EQ(why_no_accepted_run(alike), "every start refused: no constraints");
  const nlohmann::json mixed = {
      {"runs",
       {{{"start", "identity"}, {"status", "failed"}, {"message", ""}},
        {{"start", "modal"}, {"status", "refused"}, {"message", "bounds"}},
        {{"start", "balanced"}, {"status", "refused"}, {"message", "bounds"}}}}};
  EXPECT_EQ(why_no_accepted_run(mixed), "1 failed, 2 refused (modal: bounds)");
  EXPECT_EQ(why_no_accepted_run(nlohmann::json{{"runs", nlohmann::json::array()}}),
            "no start to run");
}

}  // namespace
}  // namespace keel::studies
