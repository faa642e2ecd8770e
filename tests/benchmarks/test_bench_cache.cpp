// The bench runner's results cache, interruption and determinism: an interrupted run
// leaves the finished entries in the cache and no results; the rerun takes them from the cache,
// solves the rest, and gives byte-for-byte the results of an uninterrupted run (timings aside,
// which bench_timings keeps apart); a changed case never reuses a stale record.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "benchmarks/bench_report.hpp"
#include "benchmarks/bench_suite.hpp"
#include "require_solvers.hpp"
#include "synthesis/realization.hpp"

namespace keel::bench {
namespace {

namespace fs = std::filesystem;

std::vector<BenchCase> cache_cases() {
  std::vector<BenchCase> cases = suite_cases("uh60");
  cases[0].problems = {{"min-psi", {"nlopt:lbfgs", "nlopt:slsqp"}}};
  return cases;
}

std::size_t line_count(const fs::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty();
  return n;
}

struct TempDir {
  fs::path path;
  TempDir() {
    path =
        fs::temp_directory_path() /
        ("keel-bench-cache-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

TEST(BenchCache, InterruptedRunResumesToTheUninterruptedResults) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  const std::vector<BenchCase> cases = cache_cases();
  const TempDir dir;
  BenchRunOptions o;
  o.suite = "small";
  const nlohmann::json reference = run_bench(cases, o);  // no cache
  const std::size_t total = reference["records"].size();
  ASSERT_EQ(total, 2u * 6u);
  EXPECT_EQ(reference["resumed_entries"], 0);

  // Raise the stop flag from the progress callback after the third entry.
  o.cache_path = (dir.path / "cache.jsonl").string();
  std::atomic<bool> stop{false};
  o.stop = &stop;
  o.progress = [&](std::size_t done, std::size_t, const std::string&) {
    if (done == 3) stop.store(true);
  };
  try {
    run_bench(cases, o);
    FAIL() << "run_bench returned although it was stopped";
  } catch (const BenchInterrupted& e) {
    EXPECT_EQ(e.done(), 3u);
    EXPECT_EQ(e.total(), total);
  }
  EXPECT_EQ(line_count(o.cache_path), 3u);

  // A kill while a line was being written leaves half a line: it is ignored, and the next
  // record still starts on its own line.
  {
    std::ofstream f(o.cache_path, std::ios::app | std::ios::binary);
    f << "{\"key\": {\"case\": \"uh60\", \"problem\"";
  }
  stop.store(false);
  std::size_t solved = 0;
  o.progress = [&](std::size_t, std::size_t, const std::string&) { ++solved; };
  const nlohmann::json resumed = run_bench(cases, o);
  EXPECT_EQ(resumed["resumed_entries"], 3);
  EXPECT_EQ(solved, total - 3);
  EXPECT_EQ(line_count(o.cache_path), total + 1);  // the torn line stays, ignored
  EXPECT_EQ(bench_results_without_timings(resumed).dump(2),
            bench_results_without_timings(reference).dump(2));

  // Everything cached: nothing is solved, same results again.
  solved = 0;
  const nlohmann::json again = run_bench(cases, o);
  EXPECT_EQ(again["resumed_entries"], static_cast<int>(total));
  EXPECT_EQ(solved, 0u);
  EXPECT_EQ(bench_results_without_timings(again).dump(2),
            bench_results_without_timings(reference).dump(2));
}

TEST(BenchCache, StopBeforeTheFirstEntrySolvesNothing) {
  const TempDir dir;
  BenchRunOptions o;
  o.cache_path = (dir.path / "cache.jsonl").string();
  std::atomic<bool> stop{true};
  o.stop = &stop;
  EXPECT_THROW(run_bench(cache_cases(), o), BenchInterrupted);
  EXPECT_EQ(line_count(o.cache_path), 0u);
}

TEST(BenchCache, ChangedCaseOrOptionDoesNotReuseRecords) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  const TempDir dir;
  BenchRunOptions o;
  o.cache_path = (dir.path / "cache.jsonl").string();
  std::vector<BenchCase> cases = cache_cases();
  run_bench(cases, o);
  // Same name, same problem list, another realization of the same controller: the transfer
  // function and the UH-60 name are unchanged, but the records are not valid for it.
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(3, 3);
  T(0, 1) = 0.5;
  cases[0].controller = similarity_transform(cases[0].controller, T);
  EXPECT_EQ(run_bench(cases, o)["resumed_entries"], 0);
  // Another time limit changes the key as well.
  cases = cache_cases();
  EXPECT_EQ(run_bench(cases, o)["resumed_entries"], 12);
  cases[0].time_limit = 7.0;
  EXPECT_EQ(run_bench(cases, o)["resumed_entries"], 0);
  // So does an option that only moves a constraint bound (same starts, same objective values).
  cases = cache_cases();
  cases[0].search.max_condition = 1e6;
  EXPECT_EQ(run_bench(cases, o)["resumed_entries"], 0);
  EXPECT_EQ(run_bench(cases, o)["resumed_entries"], 12);
}

TEST(BenchCache, TimingsAndResultsSplitExactly) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  BenchRunOptions o;
  o.suite = "small";
  const nlohmann::json r = run_bench(cache_cases(), o);
  const nlohmann::json det = bench_results_without_timings(r), t = bench_timings(r);
  // Putting the timing fields back gives the full results.
  nlohmann::json merged = det;
  for (const std::string& k : bench_timing_fields().top) {
    ASSERT_TRUE(t.contains(k)) << k;
    merged[k] = t[k];
  }
  ASSERT_EQ(t["records"].size(), r["records"].size());
  for (std::size_t i = 0; i < r["records"].size(); ++i) {
    EXPECT_EQ(t["records"][i]["solver"], r["records"][i]["solver"]);
    for (const std::string& k : bench_timing_fields().record) {
      ASSERT_TRUE(t["records"][i].contains(k)) << k;
      EXPECT_FALSE(det["records"][i].contains(k)) << k;
      merged["records"][i][k] = t["records"][i][k];
    }
  }
  EXPECT_EQ(merged, r);
}

// BenchRunOptions::distribute (what benchmarks/bench_mpi.cpp plugs in): a distributor that solves
// the todo entries in reverse order gets the results of the thread pool; the cache keys it sees are
// those of every entry; a helper process (false) gets null; a missing record is an interrupt.
TEST(BenchCache, DistributorGetsTheSameResultsAsThePool) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  const std::vector<BenchCase> cases = cache_cases();
  BenchRunOptions o;
  const nlohmann::json reference = run_bench(cases, o);
  std::size_t seen_keys = 0, seen_todo = 0;
  o.distribute = [&](const std::vector<std::string>& keys, const std::vector<std::size_t>& todo,
                     int jobs, const std::function<nlohmann::json(std::size_t)>& solve,
                     const std::function<void(std::size_t, nlohmann::json)>& store,
                     const std::function<bool()>& stopped) {
    EXPECT_EQ(jobs, 1);
    EXPECT_FALSE(stopped());
    seen_keys = keys.size();
    seen_todo = todo.size();
    for (auto it = todo.rbegin(); it != todo.rend(); ++it) store(*it, solve(*it));
    return true;
  };
  o.mpi_ranks = 3;
  const nlohmann::json distributed = run_bench(cases, o);
  EXPECT_EQ(seen_keys, 12u);
  EXPECT_EQ(seen_todo, 12u);
  EXPECT_EQ(distributed["mpi_ranks"], 3);
  EXPECT_EQ(reference["mpi_ranks"], 1);
  EXPECT_EQ(bench_results_without_timings(distributed).dump(2),
            bench_results_without_timings(reference).dump(2));

  o.distribute = [](const std::vector<std::string>&, const std::vector<std::size_t>&, int,
                    const std::function<nlohmann::json(std::size_t)>&,
                    const std::function<void(std::size_t, nlohmann::json)>&,
                    const std::function<bool()>&) { return false; };
  EXPECT_TRUE(run_bench(cases, o).is_null());
  o.distribute = [](const std::vector<std::string>&, const std::vector<std::size_t>& todo, int,
                    const std::function<nlohmann::json(std::size_t)>& solve,
                    const std::function<void(std::size_t, nlohmann::json)>& store,
                    const std::function<bool()>&) {
    store(todo[0], solve(todo[0]));  // one record only
    return true;
  };
  EXPECT_THROW(run_bench(cases, o), BenchInterrupted);
}

}  // namespace
}  // namespace keel::bench
