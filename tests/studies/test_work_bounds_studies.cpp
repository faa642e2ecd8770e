// Bounded work in the studies (issue 37): the run-length checks of implementation_responses /
// fwl_table (check_response_runs), of keel delay (check_delay_options), the automatically
// lengthened step run (step_run_length within the bound), the sparse-plant cap
// (sparse_work_check, KEEL_MAX_SPARSE_STATES) and the random-start range of RealizationSearch.
// Expected values: sample counts floor(T / h) + 1 and the bound 10^6 of synthesis/simulation.hpp.
#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <string>

#include "base/error.hpp"
#include "models/uh60.hpp"
#include "problems/case_file.hpp"
#include "problems/realization_search.hpp"
#include "studies/case_run.hpp"
#include "studies/implementation_responses.hpp"
#include "studies/time_delay.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/simulation.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace keel::studies {
namespace {

using Eigen::MatrixXd;
using test::message_of;

TEST(WorkBounds, ResponseRuns) {
  const ImplementationResponseOptions o;  // chirp 10 s, 1000 random samples, step 20 s
  EXPECT_NO_THROW(check_response_runs(o, 0.01, true));
  // h = 1e-5 s: the chirp is 10 / 1e-5 + 1 = 1000001 samples, one above the bound.
  EXPECT_EQ(message_of([&] {
              check_response_runs(o, 1e-5, false);
            }).rfind("the open-loop chirp of 10 s at h = 1e-05 s is 1000001 samples", 0),
            0u);
  // h = 1e-4 s: chirp 100001 and step 200001 samples; a continuous plant's step run has 10
  // points per sample (2000010 > 5 10^5), a discrete plant's one.
  EXPECT_NO_THROW(check_response_runs(o, 1e-4, false));
  const std::string msg = message_of([&] { check_response_runs(o, 1e-4, true); });
  EXPECT_EQ(msg.rfind("the closed-loop step run of 20 s at h = 0.0001 s is 200001 samples x 10 "
                      "points",
                      0),
            0u)
      << msg;
  // The remedy names a sample time at which every run fits, not only the one refused first.
  for (const bool continuous : {true, false}) {
    const std::string m = message_of([&] { check_response_runs(o, 1e-5, continuous); });
    const std::size_t at = m.find("of at least ");
    ASSERT_NE(at, std::string::npos) << m;
    const double h_ok = std::stod(m.substr(at + 12));
    EXPECT_NO_THROW(check_response_runs(o, h_ok, continuous)) << m;
    EXPECT_THROW(check_response_runs(o, 0.99 * h_ok, continuous), InvalidArgument) << m;
  }
  ImplementationResponseOptions big = o;
  big.random_samples = kMaxSimulationPoints + 1;
  EXPECT_THROW(check_response_runs(big, 0.01, false), InvalidArgument);
}

TEST(WorkBounds, DelayOptionsBeforeTheSearch) {
  DelayReportOptions o;  // step 20 s
  o.sample_time = 1e-6;
  EXPECT_EQ(message_of([&] {
              check_delay_options(o);
            }).rfind("the step run of 20 s at h = 1e-06 s is 20000001 samples", 0),
            0u);
  // delay_report_files(options) checks before building the UH-60 loop (a min-Psi search).
  EXPECT_THROW((void)delay_report_files(o), InvalidArgument);
  o.sample_time = 4e-5;  // 20 / 4e-5 + 1 = 500001
  EXPECT_THROW(check_delay_options(o), InvalidArgument);
  o.sample_time = 4.1e-5;  // 487806 samples
  EXPECT_NO_THROW(check_delay_options(o));
}

TEST(WorkBounds, LengthenedStepRunStaysWithinTheBound) {
  // x[k+1] = 0.999999 x[k] + u[k], y = x, u = -1e-7 y: closed-loop pole 0.9999989, ten time
  // constants -10 h / ln(0.9999989) = 9.1e4 s at h = 0.01 s, above both caps.
  const double h = 0.01;
  const StateSpace plant(MatrixXd::Constant(1, 1, 0.999999), MatrixXd::Constant(1, 1, 1.0),
                         MatrixXd::Constant(1, 1, 1.0), MatrixXd::Zero(1, 1), h);
  const StateSpace gain(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(1, 0),
                        MatrixXd::Constant(1, 1, -1e-7), h);
  // One point per sample: (5 10^5 - 1) samples of h = 4999.99 s (below the 10^4 s cap); ten
  // points: (5 10^4 - 1) h = 499.99 s.
  EXPECT_NEAR(step_run_length(plant, gain, 20.0), 4999.99, 1e-9);
  EXPECT_NEAR(step_run_length(plant, gain, 20.0, 10), 499.99, 1e-9);
  EXPECT_NO_THROW(
      (void)simulation_samples(step_run_length(plant, gain, 20.0, 10), h, "run", "r", 10));
  // A fast loop keeps its ten time constants; a too long at_least is kept (and then refused).
  const StateSpace fast(MatrixXd::Constant(1, 1, 0.5), MatrixXd::Constant(1, 1, 1.0),
                        MatrixXd::Constant(1, 1, 1.0), MatrixXd::Zero(1, 1), h);
  EXPECT_DOUBLE_EQ(step_run_length(fast, gain, 20.0), 20.0);
  EXPECT_DOUBLE_EQ(step_run_length(plant, gain, 2e4), 2e4);
}

TEST(WorkBounds, SparsePlantCap) {
  const CaseFile c =
      parse_case_file(std::string(KEEL_SOURCE_DIR) + "/problems/cases/chain-1000.json");
  ASSERT_TRUE(c.sparse_plant.has_value());
  ASSERT_EQ(c.sparse_plant->order(), 1000);
  unsetenv("KEEL_MAX_SPARSE_STATES");
  EXPECT_EQ(max_sparse_states(), kDefaultMaxSparseStates);
  EXPECT_EQ(sparse_work_check(c, "analyze"), "");  // at most 10^5 states: nothing to say
  setenv("KEEL_MAX_SPARSE_STATES", "999", 1);
  const std::string msg = message_of([&] { (void)sparse_work_check(c, "analyze"); });
  EXPECT_NE(msg.find("a sparse plant of 1000 states, above the cap of 999 states for analyze"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("KEEL_MAX_SPARSE_STATES=N raises the cap"), std::string::npos);
  // analyze_case and realize_case refuse before any work.
  EXPECT_THROW((void)analyze_case(c), InvalidArgument);
  EXPECT_THROW((void)realize_case(c), InvalidArgument);
  setenv("KEEL_MAX_SPARSE_STATES", "1000", 1);
  EXPECT_EQ(sparse_work_check(c, "analyze"), "");
  for (const char* bad : {"abc", "0", "-3", "12x", ""}) {
    setenv("KEEL_MAX_SPARSE_STATES", bad, 1);
    EXPECT_EQ(message_of([] { (void)max_sparse_states(); }),
              std::string("KEEL_MAX_SPARSE_STATES: '") + bad +
                  "', expected a whole number of states >= 1");
  }
  unsetenv("KEEL_MAX_SPARSE_STATES");
}

TEST(WorkBounds, RandomStartsRange) {
  const double h = 0.01;
  const StateSpace plant = discretize(models::uh60_plant(), h);
  const StateSpace k = discretize(controllable_companion(models::uh60_pitch_controller()), h,
                                  Discretization::Tustin);
  for (int starts : {-1, kMaxRandomStarts + 1, 10000000}) {
    RealizationSearchOptions o;
    o.random_starts = starts;
    EXPECT_EQ(
        message_of([&] { (void)RealizationSearch(plant, k, o); }),
        "starts (--starts): " + std::to_string(starts) + ", expected 0 to 100000 random starts");
  }
}

}  // namespace
}  // namespace keel::studies
