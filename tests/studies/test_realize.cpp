// The UH-60 realization search end to end: every gradient-based backend reaches the same
// min-Psi point from the Schur/QR start (a stationary point: the gradient vanishes there), the
// max-r_R search beats every standard form, and every accepted result is a validated
// realization of the same controller.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "base/error.hpp"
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

// A solver the registry says cannot run the search is refused before the work (issue 37): the
// delta-psi objective has no gradient (RealizationSearch::capabilities), so every solver whose
// requirements include a gradient is unfit and every derivative-free one without global bounds
// fits; the message names the option and the fitting solvers.
TEST(RealizeSolvers, GradientSolversCannotRunTheDeltaPsiSearch) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:sbplx");
  RealizationSearchOptions o;
  o.objective = RealizationObjective::DeltaPsi;
  const RealizationSearch s =
      uh60_realization_search(models::Uh60Variant::RadianConsistent, 0.01, o);
  ASSERT_FALSE(s.capabilities().gradient);
  for (const std::string& name : solver_names()) {
    const SolverRequirements& req = solver_info(name).requirements;
    if (req.needs_gradient) {
      EXPECT_EQ(solver_unfit_reason(name, s),
                "needs gradients, which the delta-psi objective does not have")
          << name;
    } else if (!req.global) {
      EXPECT_EQ(solver_unfit_reason(name, s), "") << name;
    }
  }
  try {
    require_fitting_solver("nlopt:lbfgs", s, "--solver");
    ADD_FAILURE() << "accepted";
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("--solver: nlopt:lbfgs cannot run the delta-psi search: needs gradients", 0),
              0u)
        << m;
    EXPECT_NE(m.find("solvers that can: "), std::string::npos) << m;
    EXPECT_NE(m.find("nlopt:sbplx"), std::string::npos) << m;
    EXPECT_EQ(m.find("nlopt:lbfgs,"), std::string::npos) << m;
  }
  EXPECT_NO_THROW(require_fitting_solver("nlopt:sbplx", s, "--solver"));
}

// A loop that is not stable is refused naming the input that set its sample time: plant
// x+ = 2 x + u, y = x with a zero controller has the closed-loop eigenvalues 2 and 0 exactly.
TEST(RealizeSolvers, UnstableSampledLoopIsRefusedNamingTheInput) {
  const StateSpace plant(Eigen::MatrixXd::Constant(1, 1, 2.0), Eigen::MatrixXd::Ones(1, 1),
                         Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1), 0.1);
  const StateSpace zero(Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Zero(1, 1),
                        Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Zero(1, 1), 0.1);
  try {
    sampled_loop_search(plant, zero, {}, "--h");
    ADD_FAILURE() << "accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(),
                 "--h: at sample time 0.1 s the sampled loop is not stable: eigenvalue 2+0j is not "
                 "inside the unit circle (by 1, beyond 8 times its rounding bound 8.88e-16) (this "
                 "study searches realizations of a stable loop)");
  }
  const StateSpace half(Eigen::MatrixXd::Constant(1, 1, 0.5), Eigen::MatrixXd::Ones(1, 1),
                        Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1), 0.1);
  EXPECT_NO_THROW(require_stable_loop(half, zero, "--h"));
}

}  // namespace
}  // namespace keel::studies
