// Multi-start driver: every start recorded, the best accepted run kept, a validator's rejection
// turns a converged run into a failure, and a run that did not converge is never the best.
#include <gtest/gtest.h>

#include <cmath>

#include "nlp_test_problems.hpp"
#include "require_solvers.hpp"
#include "solvers/multistart.hpp"
#include "solvers/registry.hpp"

namespace keel {
namespace {

TEST(solvers, MultiStartKeepsTheBestAcceptedRun) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs");
  const testing::Rosenbrock problem;
  const std::unique_ptr<Solver> solver = make_solver("nlopt:lbfgs");
  const std::vector<StartingPoint> starts{{"classic", Eigen::Vector2d(-1.2, 1.0)},
                                          {"far", Eigen::Vector2d(3.0, -2.0)},
                                          {"near", Eigen::Vector2d(1.1, 1.2)}};
  // The validator rejects the third converged run (the "near" start), whatever its point.
  int calls = 0;
  const MultiStartResult r = multi_start(*solver, problem, starts, {}, [&](const Eigen::VectorXd&) {
    return ++calls == 3 ? std::string("rejected on purpose") : std::string();
  });
  ASSERT_EQ(r.runs.size(), 3u);
  EXPECT_EQ(r.runs[0].start, "classic");
  EXPECT_TRUE(r.runs[0].accepted);
  EXPECT_TRUE(r.runs[1].accepted);
  EXPECT_FALSE(r.runs[2].accepted);
  EXPECT_EQ(r.runs[2].result.status, SolverStatus::Failed);
  EXPECT_NE(r.runs[2].result.message.find("rejected on purpose"), std::string::npos);
  ASSERT_NE(r.best_run(), nullptr);
  EXPECT_NE(r.best, 2);
  // Rosenbrock's minimum is f = 0 at (1, 1).
  EXPECT_LT(r.best_run()->result.objective, 1e-12);
  EXPECT_NEAR(r.runs[0].start_objective, 24.2, 1e-12);  // f(-1.2, 1) = 4.84 + 19.36

  // A budget too small to converge: nothing is accepted, no best.
  SolverOptions tiny;
  tiny.max_iterations = 2;
  const MultiStartResult none = multi_start(*solver, problem, starts, tiny);
  EXPECT_EQ(none.best, -1);
  for (const MultiStartRun& run : none.runs) EXPECT_FALSE(run.accepted);
}

}  // namespace
}  // namespace keel
