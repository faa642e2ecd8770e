// The bench results cache is keel's own file in --out (issue 37): a symbolic link (to a user's
// file outside --out, to /dev/zero, dangling) or a user's file at its path is refused before
// any solve, with and without --fresh, and the victim is left byte-identical; a real keel cache
// still resumes (BenchCache.* in test_bench_cache.cpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "base/error.hpp"
#include "benchmarks/bench_suite.hpp"
#include "require_solvers.hpp"
#include "test_util.hpp"

namespace keel::bench {
namespace {

namespace fs = std::filesystem;

using test::read_text_file;

struct Scratch : test::ScratchDir {
  Scratch() : ScratchDir("keel-cache-paths") { fs::create_directories(path / "out"); }
};

std::vector<BenchCase> one_solver() {
  std::vector<BenchCase> cases = suite_cases("uh60");
  cases[0].problems = {{"min-psi", {"nlopt:lbfgs"}}};
  return cases;
}

// run_bench on `cache`: the message of its InvalidArgument; fails the test if any entry ran.
std::string refused_run(const fs::path& cache) {
  BenchRunOptions o;
  o.cache_path = cache.string();
  std::size_t solved = 0;
  o.progress = [&](std::size_t, std::size_t, const std::string&) { ++solved; };
  std::string why;
  try {
    run_bench(one_solver(), o);
  } catch (const InvalidArgument& e) {
    why = e.what();
  }
  EXPECT_EQ(solved, 0u) << "entries solved before the refusal";
  return why;
}

TEST(BenchCachePaths, LinkOrUsersFileAtTheCachePathIsRefusedBeforeAnySolve) {
  const Scratch s;
  const fs::path cache = s.path / "out" / "bench-uh60-nlopt-lbfgs.cache.jsonl";
  const std::string victim_text = "the user's own lines\n";
  std::ofstream(s.path / "victim.txt") << victim_text;
  // A symbolic link out of --out.
  fs::create_symlink(s.path / "victim.txt", cache);
  std::string why = refused_run(cache);
  EXPECT_EQ(why, "--out: " + cache.string() +
                     " is a symbolic link, not a results cache keel wrote (keel does not follow "
                     "it); move it away or choose another --out");
  EXPECT_THROW(prepare_results_cache(cache.string(), true), InvalidArgument);  // --fresh
  EXPECT_EQ(read_text_file(s.path / "victim.txt"), victim_text);
  EXPECT_TRUE(fs::is_symlink(cache));
  fs::remove(cache);
  // A link to /dev/zero and a dangling one: refused by what they are, nothing read or created.
  fs::create_symlink("/dev/zero", cache);
  EXPECT_NE(refused_run(cache).find("is a symbolic link"), std::string::npos);
  fs::remove(cache);
  fs::create_symlink(s.path / "created-outside", cache);
  EXPECT_NE(refused_run(cache).find("is a symbolic link"), std::string::npos);
  EXPECT_FALSE(fs::exists(s.path / "created-outside"));
  fs::remove(cache);
  // The user's own file at that path.
  std::ofstream(cache) << victim_text;
  why = refused_run(cache);
  EXPECT_NE(why.find("is not a results cache keel wrote (it does not start as one)"),
            std::string::npos)
      << why;
  EXPECT_THROW(prepare_results_cache(cache.string(), true), InvalidArgument);
  EXPECT_EQ(read_text_file(cache), victim_text);
  fs::remove(cache);
  // A hard link to the user's file.
  fs::create_hard_link(s.path / "victim.txt", cache);
  EXPECT_NE(refused_run(cache).find("2 hard links"), std::string::npos);
  EXPECT_EQ(read_text_file(s.path / "victim.txt"), victim_text);
  // Nothing but the cases above was ever in --out.
  fs::remove(cache);
  EXPECT_TRUE(fs::is_empty(s.path / "out"));
}

TEST(BenchCachePaths, FreshRemovesOnlyKeelsOwnCache) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs");
  const Scratch s;
  const fs::path cache = s.path / "out" / "c.cache.jsonl";
  BenchRunOptions o;
  o.cache_path = cache.string();
  std::atomic<bool> stop{false};
  o.stop = &stop;
  o.progress = [&](std::size_t done, std::size_t, const std::string&) {
    if (done == 1) stop.store(true);
  };
  EXPECT_THROW(run_bench(one_solver(), o), BenchInterrupted);
  ASSERT_TRUE(fs::is_regular_file(cache));
  EXPECT_EQ(read_text_file(cache).rfind("{\"key\":{\"case\":\"uh60\"", 0),
            0u);  // keel's record line
  EXPECT_NO_THROW(check_results_cache(cache.string()));
  EXPECT_NO_THROW(prepare_results_cache(cache.string(), false));
  EXPECT_TRUE(fs::exists(cache));
  EXPECT_NO_THROW(prepare_results_cache(cache.string(), true));
  EXPECT_FALSE(fs::exists(cache));
  EXPECT_NO_THROW(prepare_results_cache(cache.string(), true));  // absent: nothing to do
  // Grown past 256 MiB (sparse, after keel's first bytes): refused at once, not read; --fresh
  // removes it.
  std::ofstream(cache) << "{\"key\":{\"case\":\"uh60\"";
  ASSERT_EQ(::truncate(cache.c_str(), std::int64_t{300} << 20), 0);
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  try {
    check_results_cache(cache.string());
  } catch (const InvalidArgument& e) {
    why = e.what();
  }
  EXPECT_NE(why.find("has 314572800 bytes, more than 256 MiB"), std::string::npos) << why;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  EXPECT_THROW(prepare_results_cache(cache.string(), false), InvalidArgument);
  EXPECT_NO_THROW(prepare_results_cache(cache.string(), true));
  EXPECT_FALSE(fs::exists(cache));
}

}  // namespace
}  // namespace keel::bench
