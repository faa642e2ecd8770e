// The benchmark runner: the results it produces are valid report input, complete (one record per
// case x problem x solver x start, in a fixed order) and deterministic: the same cases give the
// same records, timings aside, whatever the number of threads.
#include "benchmarks/bench_suite.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "base/error.hpp"
#include "benchmarks/bench_report.hpp"
#include "benchmarks/bench_riccati.hpp"
#include "benchmarks/embedded_data.hpp"
#include "models/uh60.hpp"
#include "problems/case_file.hpp"
#include "require_solvers.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "test_paths.hpp"

namespace keel::bench {
namespace {

// A small, fast selection: the UH-60 case with two solvers on each problem.
std::vector<BenchCase> suite_small_cases() {
  std::vector<BenchCase> cases = suite_cases("uh60");
  cases[0].problems = {{"min-psi", {"nlopt:lbfgs", "nlopt:bobyqa"}},
                       {"max-rs", {"nlopt:slsqp", "nlopt:lbfgs"}}};
  return cases;
}

nlohmann::json without_timings(const nlohmann::json& results) {
  for (const auto& rec : results["records"]) {
    // Time-limited solvers could stop at a different point; none of these hits its limit.
    EXPECT_NE(rec["status"], "max_time");
  }
  return bench_results_without_timings(results);
}

TEST(BenchSuite, RecordsAreCompleteOrderedValidAndDeterministic) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  const std::vector<BenchCase> cases = suite_small_cases();
  BenchRunOptions o;
  o.suite = "small";
  o.jobs = 1;
  const nlohmann::json one = run_bench(cases, o);
  o.jobs = 2;
  const nlohmann::json two = run_bench(cases, o);
  EXPECT_NO_THROW(validate_bench_results(one));
  EXPECT_EQ(without_timings(one), without_timings(two));

  // One record per problem x solver x start, in that order.
  const std::size_t starts = 6;  // identity, modal, balanced, schur-qr and 2 random
  ASSERT_EQ(one["records"].size(), 2 * 2 * starts);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < one["records"].size(); ++i) {
    const auto& r = one["records"][i];
    const std::string expected_problem = i < 2 * starts ? "min-psi" : "max-rs";
    EXPECT_EQ(r["problem"], expected_problem) << i;
    EXPECT_TRUE(seen.insert(r["problem"].get<std::string>() + r["solver"].get<std::string>() +
                            r["start"].get<std::string>())
                    .second);
  }
  // nlopt:lbfgs cannot take the max-r_R epigraph (inequality constraints): refused, with reason.
  for (const auto& r : one["records"]) {
    if (r["problem"] == "max-rs" && r["solver"] == "nlopt:lbfgs") {
      EXPECT_EQ(r["status"], "refused");
      EXPECT_FALSE(r["message"].get<std::string>().empty());
      EXPECT_FALSE(r["accepted"].get<bool>());
    }
    // A success improved on its start (objectives are minimized).
    if (is_success(r) && r["objective_start"].is_number()) {
      EXPECT_LE(r["objective"].get<double>(), r["objective_start"].get<double>() + 1e-12);
    }
    // The best-so-far history is non-increasing and has one entry per evaluation, except for the
    // epigraph exchange (max-rs with a gradient solver), which records none.
    const auto& h = r["history"];
    const bool epigraph = r["problem"] == "max-rs" && r["solver"] == "nlopt:slsqp";
    EXPECT_EQ(h.size(), epigraph ? 0u : r["objective_evaluations"].get<std::size_t>());
    for (std::size_t k = 1; k < h.size(); ++k) {
      if (h[k].is_number() && h[k - 1].is_number()) {
        EXPECT_LE(h[k].get<double>(), h[k - 1].get<double>());
      }
    }
  }
  EXPECT_EQ(one["cases"][0]["controller_order"], 3);
  EXPECT_FALSE(one["machine"]["cpu"].get<std::string>().empty());
}

TEST(BenchSuite, RandomSuiteIsSeededAndStable) {
  const std::vector<BenchCase> a = suite_cases("random", 1), b = suite_cases("random", 1),
                               c = suite_cases("random", 2);
  const std::vector<int> orders{2, 3, 4, 6, 8, 10, 14, 20};
  ASSERT_EQ(a.size(), orders.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].controller.order(), orders[i]);
    EXPECT_EQ(a[i].plant.order(), orders[i] + 2);
    EXPECT_EQ(a[i].plant.A(), b[i].plant.A());
    EXPECT_EQ(a[i].controller.B(), b[i].controller.B());
    EXPECT_NE(a[i].plant.A(), c[i].plant.A());
    const Eigen::VectorXcd ev = form_closed_loop(a[i].plant, a[i].controller).A_cl().eigenvalues();
    EXPECT_LT(ev.real().maxCoeff(), -1e-3) << a[i].name;
  }
}

// The built-in suites are the committed case files: the same models as parsing the files in the
// source tree, and the same as the C++ models (to the 17 digits the files keep).
TEST(BenchSuite, BuiltInCasesAreTheCaseFiles) {
  for (const std::string name : {"uh60", "quadrotor"}) {
    const BenchCase b = suite_cases(name)[0];
    const CaseFile f =
        parse_case_file(std::string(KEEL_SOURCE_DIR) + "/problems/cases/" + name + ".json");
    EXPECT_EQ(b.plant.A(), f.plant.A()) << name;
    EXPECT_EQ(b.plant.B(), f.plant.B()) << name;
    EXPECT_EQ(b.controller.A(), f.controller->A()) << name;
    EXPECT_EQ(b.controller.C(), f.controller->C()) << name;
  }
  const BenchCase u = suite_cases("uh60")[0];
  EXPECT_LT((u.plant.A() - models::uh60_plant().A()).norm(), 1e-12);
  const StateSpace tf = controllable_companion(models::uh60_pitch_controller());
  EXPECT_LT((u.controller.A() - tf.A()).norm() + (u.controller.D() - tf.D()).norm(), 1e-12);
  EXPECT_THROW(builtin_case_json("nowhere"), InvalidArgument);
}

TEST(BenchSuite, SuitesAndCaseFiles) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  EXPECT_EQ(suite_cases("default").size(), 2u);
  EXPECT_EQ(suite_cases("all").size(), 10u);  // uh60, quadrotor and 8 random loops
  EXPECT_THROW(suite_cases("nowhere"), InvalidArgument);
  const std::vector<BenchCase> f =
      case_file_cases(std::string(KEEL_SOURCE_DIR) + "/problems/cases/example_lead_lag.json");
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].name, "example-lead-lag");
  ASSERT_EQ(f[0].problems.size(), 2u);
  EXPECT_EQ(f[0].problems[0].kind, "min-psi");
  EXPECT_EQ(f[0].problems[1].kind, "max-rs");
  BenchRunOptions o;
  o.jobs = 0;
  EXPECT_THROW(run_bench(f, o), InvalidArgument);
  // A continuous case file with an lqr_tuning task: the tuning problem is benchmarked too, on the
  // same plant and weights as the built-in quadrotor suite.
  const std::vector<BenchCase> q =
      case_file_cases(std::string(KEEL_SOURCE_DIR) + "/problems/cases/quadrotor.json");
  ASSERT_EQ(q.size(), 1u);
  bool has_lqr = false;
  for (const BenchProblem& p : q[0].problems) has_lqr = has_lqr || p.kind == "lqr-psi";
  EXPECT_TRUE(has_lqr);
  ASSERT_TRUE(q[0].lqr.has_value());
  const BenchCase builtin = suite_cases("quadrotor")[0];
  EXPECT_EQ(q[0].lqr->plant.A(), builtin.lqr->plant.A());
  EXPECT_EQ(q[0].lqr->q, builtin.lqr->q);
  EXPECT_EQ(q[0].lqr->x0, builtin.lqr->x0);
}

// The carex suite solves every equation of the fixture to the accuracy the fixture itself
// requires of keel (tol_P, set from the condition estimate) and reports it.
TEST(BenchSuite, RiccatiBenchmarkMeetsTheFixtureTolerances) {
  const nlohmann::json fixture = nlohmann::json::parse(riccati_fixture_json());
  const nlohmann::json rows = riccati_benchmark(1);
  ASSERT_EQ(rows.size(), fixture["care"].size() + fixture["dare"].size());
  std::size_t i = 0;
  for (const char* eq : {"care", "dare"}) {
    for (const auto& c : fixture[eq]) {
      const auto& r = rows[i++];
      EXPECT_EQ(r["name"], c["name"]);
      ASSERT_EQ(r["status"], "solved") << r["message"];
      EXPECT_LE(r["error_vs_reference"].get<double>(), c["tol_P"].get<double>()) << c["name"];
      EXPECT_LT(r["relative_residual"].get<double>(), 1e-10) << c["name"];
      EXPECT_EQ(r["solves"], 1);
    }
  }
  const std::string csv = riccati_csv(rows);
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), rows.size() + 1);
  EXPECT_THROW(riccati_benchmark(0), InvalidArgument);
  EXPECT_TRUE(suite_has_riccati("all"));
  EXPECT_TRUE(suite_cases("carex").empty());
}

}  // namespace
}  // namespace keel::bench
