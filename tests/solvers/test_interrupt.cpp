// Interruption (base/interrupt.hpp) and the serialization of solvers that are not thread-safe
// (SolverBase::solve, SolverInfo::thread_safe), as keel's Python module relies on them: a raised
// flag stops every registered backend before it evaluates anything, a flag raised from another
// thread stops a long solve at its next evaluation, a solve without a flag is never
// interrupted, and a solver registered as not thread-safe never runs two solves at once while a
// thread-safe one does.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "base/interrupt.hpp"
#include "solvers/monitored_problem.hpp"
#include "solvers/multistart.hpp"
#include "solvers/nlp_test_problems.hpp"
#include "solvers/registry.hpp"
#include "solvers/solver.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using testing::Rosenbrock;

// Rosenbrock counting its objective evaluations.
class Counting : public Rosenbrock {
 public:
  using Rosenbrock::Rosenbrock;
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    ++calls;
    return Rosenbrock::objective(x);
  }
  mutable std::atomic<int> calls{0};
};

TEST(Interrupt, ARaisedFlagStopsEveryBackendBeforeItEvaluates) {
  const std::atomic<bool> raised{true};
  for (const std::string& name : solver_names()) {
    const std::unique_ptr<Solver> s = make_solver(name);
    Counting p(Rosenbrock::Config{.bounded = true});
    const InterruptScope scope(&raised);
    EXPECT_THROW(s->solve(p, Eigen::Vector2d(-1.2, 1.0), {}), Interrupted) << name;
    EXPECT_EQ(p.calls.load(), 0) << name;
  }
}

TEST(Interrupt, WithoutAFlagOrWithALoweredOneNothingIsInterrupted) {
  const std::atomic<bool> raised{true}, lowered{false};
  const std::unique_ptr<Solver> s = make_solver("nlopt:lbfgs");
  {
    const InterruptScope outer(&raised);
    const InterruptScope inner(nullptr);  // a scope without a flag hides the outer one
    EXPECT_FALSE(interrupted());
    EXPECT_TRUE(s->solve(Rosenbrock(), Eigen::Vector2d(-1.2, 1.0), {}).converged());
  }
  const InterruptScope scope(&lowered);
  const SolverResult r = s->solve(Rosenbrock(), Eigen::Vector2d(-1.2, 1.0), {});
  EXPECT_TRUE(r.converged()) << r.message;
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);
}

TEST(Interrupt, TheScopeRestoresThePreviousFlag) {
  const std::atomic<bool> a{false}, b{true};
  EXPECT_EQ(current_interrupt_flag(), nullptr);
  {
    const InterruptScope sa(&a);
    {
      const InterruptScope sb(&b);
      EXPECT_EQ(current_interrupt_flag(), &b);
      EXPECT_THROW(throw_if_interrupted(), Interrupted);
    }
    EXPECT_EQ(current_interrupt_flag(), &a);
    EXPECT_NO_THROW(throw_if_interrupted());
  }
  EXPECT_EQ(current_interrupt_flag(), nullptr);
}

// A solve of minutes (2 ms an evaluation, 100,000 evaluations, tolerance 1e-300) stopped by a flag
// raised from another thread 50 ms in: Interrupted within a second (one evaluation after).
TEST(Interrupt, AFlagRaisedFromAnotherThreadStopsALongSolve) {
  for (const std::string name : {"nlopt:neldermead", "nlopt:lbfgs", "ipopt", "ceres:lbfgs"}) {
    if (registered_solvers({name}).empty()) continue;
    std::atomic<bool> stop{false};
    const Rosenbrock p(Rosenbrock::Config{.fault = Rosenbrock::Fault::Slow});
    SolverOptions o;
    o.tolerance = 1e-300;
    o.max_iterations = 100000;
    std::thread raiser([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      stop.store(true);
    });
    const auto t0 = std::chrono::steady_clock::now();
    bool thrown = false;
    {
      const InterruptScope scope(&stop);
      try {
        make_solver(name)->solve(p, Eigen::Vector2d(-1.2, 1.0), o);
      } catch (const Interrupted&) {
        thrown = true;
      }
    }
    raiser.join();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // A gradient solver may converge before 50 ms (about 40 evaluations of 2 ms): then no throw,
    // but never a run past the flag.
    if (thrown) EXPECT_LT(s, 1.0) << name;
    if (name == std::string("nlopt:neldermead")) EXPECT_TRUE(thrown);  // 200 s of work
  }
}

TEST(Interrupt, MultiStartStopsBetweenStarts) {
  const std::atomic<bool> raised{true};
  const InterruptScope scope(&raised);
  const std::unique_ptr<Solver> s = make_solver("nlopt:lbfgs");
  Counting p;
  EXPECT_THROW(multi_start(*s, p, p.starting_points(), {}), Interrupted);
  EXPECT_EQ(p.calls.load(), 0);  // not even the start's objective
}

// A toy backend that records how many of its solves run at once (each holds 30 ms).
std::atomic<int> active{0}, most{0};

template <bool kThreadSafe>
class Toy final : public SolverBase {
 public:
  std::string name() const override { return kThreadSafe ? "toy:parallel" : "toy:serial"; }
  SolverRequirements capabilities() const override { return {}; }

 protected:
  BackendResult run(MonitoredProblem& problem, const Eigen::VectorXd& x0,
                    const SolverOptions&) const override {
    const int now = ++active;
    int seen = most.load();
    while (now > seen && !most.compare_exchange_weak(seen, now)) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    double f = 0.0;
    problem.objective(x0, f);
    --active;
    BackendResult out;
    out.status = SolverStatus::Converged;
    out.x = x0;
    return out;
  }
};

int most_at_once(const std::string& name) {
  active = 0;
  most = 0;
  std::vector<std::thread> threads;
  for (int i = 0; i < 6; ++i) {
    threads.emplace_back([&] {
      const SolverResult r = make_solver(name)->solve(Rosenbrock(), Eigen::Vector2d(1.0, 1.0), {});
      EXPECT_TRUE(r.converged()) << r.message;
    });
  }
  for (std::thread& t : threads) t.join();
  return most.load();
}

// In a child process (a gtest death test that exits 0): the toys registered there do not join
// the registry of the other tests, which put every registered solver through its checks.
TEST(SerializedSolvers, ASolverRegisteredAsNotThreadSafeRunsOneSolveAtATime) {
  EXPECT_EXIT(
      {
        register_solver([] { return std::make_unique<Toy<false>>(); }, /*thread_safe=*/false);
        register_solver([] { return std::make_unique<Toy<true>>(); }, /*thread_safe=*/true);
        bool ok = !solver_is_thread_safe("toy:serial") && solver_is_thread_safe("toy:parallel") &&
                  solver_is_thread_safe("not registered");
        if (!registered_solvers({"ipopt"}).empty()) ok = ok && !solver_is_thread_safe("ipopt");
        const int serial = most_at_once("toy:serial");
        // The same toy registered as thread-safe overlaps (6 threads of 30 ms): the count is real.
        const int parallel = most_at_once("toy:parallel");
        std::fprintf(stderr, "most at once: serial %d, parallel %d\n", serial, parallel);
        std::exit(ok && serial == 1 && parallel > 1 ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "most at once: serial 1, parallel [2-6]");
}

}  // namespace
}  // namespace keel

namespace keel {
namespace {

// Issue 37: 8 threads solving with Ipopt at once (MUMPS inside it is not thread-safe: 5 of 5
// runs of 8 Python threads crashed before the serialization) all reach Rosenbrock's minimizer,
// 20 rounds in a row (5 under ASan + UBSan in CI, where one round takes about 10 x longer).
TEST(SerializedSolvers, EightThreadsOnIpoptTwentyTimesInARow) {
  const std::vector<std::string> names = solver_names();
  if (std::find(names.begin(), names.end(), "ipopt") == names.end())
    GTEST_SKIP() << "no Ipopt backend in this build";
  EXPECT_FALSE(solver_is_thread_safe("ipopt"));
  const int rounds = test::kInstrumented ? 5 : 20;
  for (int round = 0; round < rounds; ++round) {
    std::vector<std::thread> threads;
    std::vector<SolverResult> results(8);
    for (std::size_t t = 0; t < results.size(); ++t) {
      threads.emplace_back([&results, t] {
        results[t] = make_solver("ipopt")->solve(Rosenbrock(), Eigen::Vector2d(-1.2, 1.0), {});
      });
    }
    for (std::thread& th : threads) th.join();
    for (const SolverResult& r : results) {
      ASSERT_EQ(r.status, SolverStatus::Converged) << "round " << round << ": " << r.message;
      EXPECT_NEAR(r.x[0], 1.0, 1e-6);
      EXPECT_NEAR(r.x[1], 1.0, 1e-6);
    }
  }
}

}  // namespace
}  // namespace keel
