// RealizationSearch with the finite-word-length objectives (L2 sensitivity, roundoff noise gain
// and their weighted log sum): gradients against finite differences, the weighted objective as
// the weighted sum of the single ones, a min-M_L2 search that validates and beats every start,
// and the errors for loops and options the objectives do not apply to.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "models/uh60.hpp"
#include "problems/realization_search.hpp"
#include "require_solvers.hpp"
#include "solvers/multistart.hpp"
#include "solvers/registry.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fwl_measures.hpp"
#include "synthesis/implicit_form.hpp"

namespace keel {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The UH-60 loop at h = 0.01 s (plant by ZOH, the companion-form controller by Tustin).
std::pair<StateSpace, StateSpace> rfwl_uh60(double h) {
  return {discretize(models::uh60_plant(), h),
          discretize(test::uh60_companion_controller(), h, Discretization::Tustin)};
}

TEST(RealizationSearchFwl, GradientsMatchFiniteDifferences) {
  std::mt19937 rng(12);
  int checked = 0;
  for (RealizationObjective objective :
       {RealizationObjective::L2, RealizationObjective::Noise, RealizationObjective::Weighted}) {
    RealizationSearchOptions o;
    o.objective = objective;
    o.weights = {0.3, 0.5, 0.2};
    o.random_starts = 1;
    for (int trial = 0; trial < 3; ++trial) {
      const test::PlantController pc = test::random_stable_pair(
          rng, 2 + trial, 1 + trial % 2, 1 + (trial + 1) % 2, 2 + trial % 2, 0.1);
      const RealizationSearch search(pc.plant, pc.controller, o);
      EXPECT_TRUE(search.capabilities().gradient);
      for (const StartingPoint& s : search.starting_points()) {
        const DerivativeCheck c = check_derivatives(search, s.x, 1e-6, 1e-6);
        EXPECT_TRUE(c.passed) << to_string(objective) << " trial " << trial << " " << s.name << ": "
                              << c.max_rel_error;
        ++checked;
      }
    }
    const auto loop_pair = rfwl_uh60(0.01);
    const StateSpace &plant = loop_pair.first, &ctrl = loop_pair.second;
    const RealizationSearch uh60(plant, ctrl, o);
    for (const StartingPoint& s : uh60.starting_points()) {
      const DerivativeCheck c = check_derivatives(uh60, s.x, 1e-5, 1e-6);
      EXPECT_TRUE(c.passed) << to_string(objective) << " UH-60 " << s.name << ": "
                            << c.max_rel_error;
      ++checked;
    }
  }
  EXPECT_GE(checked, 30);
}

TEST(RealizationSearchFwl, WeightedObjectiveIsTheWeightedSumOfTheLogs) {
  const auto loop_pair = rfwl_uh60(0.01);
  const StateSpace &plant = loop_pair.first, &ctrl = loop_pair.second;
  RealizationSearchOptions o;
  o.random_starts = 2;
  auto search_for = [&](RealizationObjective objective) {
    RealizationSearchOptions oi = o;
    oi.objective = objective;
    oi.weights = {0.2, 0.7, 0.1};
    return RealizationSearch(plant, ctrl, oi);
  };
  const RealizationSearch psi = search_for(RealizationObjective::Psi),
                          l2 = search_for(RealizationObjective::L2),
                          noise = search_for(RealizationObjective::Noise),
                          weighted = search_for(RealizationObjective::Weighted);
  const ClosedLoop loop = form_closed_loop(plant, ctrl);
  int checked = 0;
  for (const StartingPoint& s : weighted.starting_points()) {
    const double f = weighted.objective(s.x);
    const double sum =
        0.2 * psi.objective(s.x) + 0.7 * l2.objective(s.x) + 0.1 * noise.objective(s.x);
    EXPECT_NEAR(f, sum, 1e-12 * std::max(1.0, std::abs(sum))) << s.name;
    // And each single objective is the log of the measure of the transformed realization,
    // computed from that realization alone (other Stein equations: cond(A_cl) is 1.8e7 here and
    // the two agree to 3e-8; validate_realization allows 1e-6).
    const ClosedLoop cl = form_closed_loop(plant, l2.realization(l2.transform(s.x)));
    EXPECT_NEAR(l2.objective(s.x), std::log(l2_sensitivity(cl)), 1e-6) << s.name;
    EXPECT_NEAR(noise.objective(s.x), std::log(roundoff_noise(cl).gain), 1e-6) << s.name;
    ++checked;
  }
  EXPECT_GE(checked, 4);
  // At T = I the measures are those of the loop as given.
  const MatrixXd I = MatrixXd::Identity(ctrl.order(), ctrl.order());
  EXPECT_NEAR(l2.l2_sensitivity(I), l2_sensitivity(loop), 1e-10 * l2_sensitivity(loop));
  EXPECT_THROW(psi.l2_sensitivity(I), InvalidArgument);
  EXPECT_THROW(l2.noise_gain(I), InvalidArgument);
}

TEST(RealizationSearchFwl, MinL2SearchValidatesAndBeatsEveryStart) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs");
  const auto loop_pair = rfwl_uh60(0.01);
  const StateSpace &plant = loop_pair.first, &ctrl = loop_pair.second;
  for (RealizationObjective objective : {RealizationObjective::L2, RealizationObjective::Noise}) {
    RealizationSearchOptions o;
    o.objective = objective;
    const RealizationSearch search(plant, ctrl, o);
    SolverOptions so;
    so.tolerance = 1e-10;
    const auto solver = make_solver("nlopt:lbfgs");
    const MultiStartResult ms =
        multi_start(*solver, search, search.starting_points(), so, realization_validator(search));
    const MultiStartRun* best = ms.best_run();
    ASSERT_NE(best, nullptr) << to_string(objective);
    const RealizationValidation v = validate_realization(search, best->result.x);
    ASSERT_TRUE(v.passed);
    const double found = objective == RealizationObjective::L2 ? v.l2 : v.noise;
    EXPECT_NEAR(std::log(found), best->result.objective, 1e-6);
    for (const StartingPoint& s : search.starting_points()) {
      EXPECT_LE(best->result.objective, search.objective(s.x) + 1e-9)
          << to_string(objective) << " " << s.name;
    }
    std::printf("%s: start (identity) %.6g, found %.6g (%s)\n", to_string(objective).c_str(),
                std::exp(search.objective(search.starting_points()[0].x)), found,
                best->start.c_str());
  }
}

// The delta form's own similarity search: derivative-free (no analytic gradient; a gradient
// solver refuses it), validated against the realization's delta form recomputed without T, and
// far below the companion form it starts from.
TEST(RealizationSearchFwl, DeltaFormPsiSearchIsDerivativeFreeAndValidates) {
  KEEL_REQUIRE_SOLVERS("nlopt:sbplx", "nlopt:lbfgs");
  const auto loop_pair = rfwl_uh60(0.001);
  const StateSpace &plant = loop_pair.first, &ctrl = loop_pair.second;
  RealizationSearchOptions o;
  o.objective = RealizationObjective::DeltaPsi;
  const RealizationSearch search(plant, ctrl, o);
  EXPECT_EQ(search.delta_step(), 1.0 / 1024.0);  // the power of two nearest 1 ms
  EXPECT_FALSE(search.capabilities().gradient);
  // The objective at a start is the log of form_psi_total of delta_form of that realization.
  const StartingPoint identity = search.starting_points()[0];
  const ImplicitForm f0 = delta_form(ctrl, 1.0 / 1024.0);
  EXPECT_NEAR(search.objective(identity.x),
              std::log(form_psi_total(form_closed_loop(plant, f0), f0)),
              1e-9);  // T = T_ref U is I up to rounding, amplified by the companion form
  SolverOptions so;
  so.tolerance = 1e-8;
  so.max_iterations = 20000;
  const SolverResult refused = make_solver("nlopt:lbfgs")->solve(search, identity.x, so);
  EXPECT_EQ(refused.status, SolverStatus::Refused) << refused.message;
  const auto solver = make_solver("nlopt:sbplx");
  const MultiStartResult ms =
      multi_start(*solver, search, search.starting_points(), so, realization_validator(search));
  const MultiStartRun* best = ms.best_run();
  ASSERT_NE(best, nullptr);
  const RealizationValidation v = validate_realization(search, best->result.x);
  ASSERT_TRUE(v.passed);
  EXPECT_NEAR(std::log(v.delta_psi), best->result.objective, 1e-6);
  const double start = std::exp(search.objective(identity.x));
  EXPECT_LT(v.delta_psi, 1e-3 * start);  // the companion form's delta Psi is 1.8e8
  std::printf("delta-form Psi: companion %.4g, found %.4g (%s)\n", start, v.delta_psi,
              best->start.c_str());
}

TEST(RealizationSearchFwl, RefusesWhatTheObjectivesDoNotApplyTo) {
  RealizationSearchOptions o;
  o.objective = RealizationObjective::L2;
  // A continuous loop.
  try {
    RealizationSearch(models::uh60_plant(), test::uh60_companion_controller(), o);
    ADD_FAILURE() << "a continuous loop was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("discrete"), std::string::npos) << e.what();
  }
  const auto loop_pair = rfwl_uh60(0.01);
  const StateSpace &plant = loop_pair.first, &ctrl = loop_pair.second;
  o.objective = RealizationObjective::Weighted;
  o.weights = {-1.0, 1.0, 1.0};
  try {
    RealizationSearch(plant, ctrl, o);
    ADD_FAILURE() << "a negative weight was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("weights.psi"), std::string::npos) << e.what();
  }
  o.weights = {0.0, 0.0, 0.0};
  EXPECT_THROW(RealizationSearch(plant, ctrl, o), InvalidArgument);
  EXPECT_EQ(parse_realization_objective("l2"), RealizationObjective::L2);
  EXPECT_EQ(parse_realization_objective("noise"), RealizationObjective::Noise);
  EXPECT_EQ(parse_realization_objective("weighted"), RealizationObjective::Weighted);
  EXPECT_EQ(parse_realization_objective("delta-psi"), RealizationObjective::DeltaPsi);
  EXPECT_EQ(to_string(RealizationObjective::Noise), "noise");
  EXPECT_THROW(parse_realization_objective("L2 "), InvalidArgument);
}

}  // namespace
}  // namespace keel
