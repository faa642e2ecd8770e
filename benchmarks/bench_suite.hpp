// Benchmark suites and their runner (docs/benchmarks.md): the cases of a suite (the
// built-in UH-60 and quadrotor loops, a seeded family of random loops, or a case file), every
// (case, problem, solver, start) entry solved on a pool of threads, and the results JSON that
// benchmarks/bench_report.hpp turns into the report.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include "synthesis/eigen.hpp"

#include "problems/lqr_tuning.hpp"
#include "problems/problem_kind.hpp"
#include "problems/realization_search.hpp"
#include "studies/report.hpp"

namespace keel::bench {

/// One problem kind of a case and the solvers to run on it. Kinds: "min-psi", "max-rs", "mix"
/// (realization searches), "lqr-psi", "lqr-rs" (LQR weight tuning), which the runner builds from
/// the case, and the kinds of registered tasks (problems/problem_kind.hpp), which bring their own.
struct BenchProblem {
  std::string kind;
  std::vector<std::string> solvers;  ///< registry names
  /// The problem of a registered kind (kind == posed->kind()); null for the built-in kinds.
  std::shared_ptr<const PosedProblem> posed = nullptr;
};

/// The data of an LQR weight-tuning problem (problems/lqr_tuning.hpp).
struct BenchLqr {
  StateSpace plant;  ///< continuous
  Eigen::VectorXd q, r, x0;
  LqrTuningOptions options;  ///< objective set per problem kind
};

/// One case of a suite.
struct BenchCase {
  BenchCase(std::string name_, std::string suite_, StateSpace plant_, StateSpace controller_)
      : name(std::move(name_)),
        suite(std::move(suite_)),
        plant(std::move(plant_)),
        controller(std::move(controller_)) {}
  std::string name, suite;
  StateSpace plant, controller;  ///< the loop; the controller is the given realization
  RealizationSearchOptions
      search;  ///< fragility, radius, random starts and seed (objective set per kind)
  std::vector<studies::ControllerForm> forms;  ///< the realization table of the report
  std::vector<BenchProblem> problems;
  std::optional<BenchLqr> lqr;  ///< required by the lqr-* kinds
  /// False for a case file without a controller (only LQR or registered-kind problems): then
  /// `controller` is a placeholder, the case records "controller": "none" and no bounds.
  bool has_controller = true;
  double time_limit = 5.0;  ///< s per solve
};

/// Suite names (the uh60 and quadrotor cases are the built-in case files problems/cases/uh60.json
/// and quadrotor.json, compiled in): "uh60", "quadrotor", "random", "carex" (the Riccati solvers on
/// CAREX/DAREX, benchmarks/bench_riccati.hpp; no solver records), "large" (sparse/dense scaling of
/// r_R and a Nyquist sweep, benchmarks/bench_scaling.hpp; no solver records), "reference" (keel
/// against SLICOT, benchmarks/bench_reference.hpp; no solver records), "default" (uh60 +
/// quadrotor) and "all" (uh60 + quadrotor + random + carex).
std::vector<std::string> suite_names();

/// The cases of a suite. "random": for each controller order in {2, 3, 4, 6, 8, 10, 14, 20}, a
/// stable SISO plant of order n_c + 2 and a stable controller of order n_c with a stable closed
/// loop, drawn from std::mt19937(seed + n_c) (deterministic for a seed and a standard library).
/// InvalidArgument for an unknown suite.
std::vector<BenchCase> suite_cases(const std::string& suite, unsigned seed = 1);

/// True for the suites that include the Riccati (CAREX/DAREX) benchmark: "carex" and "all".
bool suite_has_riccati(const std::string& suite);

/// True for the suite with the sparse/dense scaling measurements (benchmarks/bench_scaling.hpp):
/// "large" (not part of "all": its dense runs at n = 1000 take minutes).
bool suite_has_scaling(const std::string& suite);

/// True for the suite that compares keel with SLICOT (benchmarks/bench_reference.hpp):
/// "reference" (not part of "all": it needs SLICOT, and its n = 1000 rows take minutes).
bool suite_has_reference(const std::string& suite);

/// The cases of a case file's realize, lqr_tuning and registered-kind tasks (one case; "all"
/// solver lists mean every registered solver, as for keel realize). Throws CaseFileError for an
/// invalid file, InvalidArgument when it has none of these tasks.
std::vector<BenchCase> case_file_cases(const std::string& path);

/// A way to share out the entries of run_bench among processes (benchmarks/bench_mpi.hpp spreads
/// them over MPI ranks). run_bench calls it once, on the calling thread, after reading the results
/// cache, with:
///   keys      the cache key of every entry, in the fixed record order (equal in every process of
///             a run, so a distributor can check that they all built the same entries)
///   todo      the indices (into keys) of the entries to solve, in order (cached ones excluded)
///   jobs      BenchRunOptions::jobs
///   solve(i)  solves entry i and returns its record (thread-safe; throws what the solver threw)
///   store(i, record)   hands over a finished record: cached, kept and reported (thread-safe)
///   stopped() true once BenchRunOptions::stop was raised
/// It returns true in the process that holds the results: run_bench then requires a stored record
/// for every todo entry (BenchInterrupted otherwise) and returns the results. It returns false in
/// a helper process, whose run_bench then returns null. Failures propagate as exceptions.
using BenchDistributor =
    std::function<bool(const std::vector<std::string>& keys, const std::vector<std::size_t>& todo,
                       int jobs, const std::function<nlohmann::json(std::size_t)>& solve,
                       const std::function<void(std::size_t, nlohmann::json)>& store,
                       const std::function<bool()>& stopped)>;

struct BenchRunOptions {
  int jobs = 1;         ///< worker threads (>= 1); Ipopt solves are serialized (MUMPS is not
                        ///< thread-safe)
  int repetitions = 1;  ///< solves per entry; wall_time_s is their median (fewer when > 1 s)
  unsigned seed = 1;    ///< recorded; the cases carry their own seeds
  std::string suite;    ///< recorded name
  /// Called (under a lock, from any thread) after each entry with (done, total, entry label);
  /// total counts the entries to solve in this run (cached ones excluded).
  std::function<void(std::size_t, std::size_t, const std::string&)> progress;
  /// Results cache (JSON lines, appended and flushed after every finished entry; empty = none).
  /// Entries whose key is in the file are taken from it instead of being solved again. The key
  /// is (case, problem, solver, start, keel version, commit, fingerprint), the fingerprint a
  /// 64-bit FNV-1a hash of the plant and controller matrices, the problem's variable and
  /// constraint bounds, the start's x and objective value, the time limit and the repetitions,
  /// so a changed case, option, start or build never reuses a stale record. Unreadable lines (a
  /// line cut short by a killed process) are ignored.
  std::string cache_path;
  /// When set and true, no further entry is started (running ones finish and are cached) and
  /// run_bench throws BenchInterrupted. Set it from a signal handler (lock-free atomic).
  const std::atomic<bool>* stop = nullptr;
  /// When set, the entries to solve go to it instead of the local pool of jobs threads.
  BenchDistributor distribute;
  /// Recorded as "mpi_ranks" (a timing field, bench_timing_fields(): left out of results.json).
  int mpi_ranks = 1;
  /// Recorded in every record solved here as "mpi_rank" (a timing field: which process solved it).
  int mpi_rank = 0;
};

/// Thrown by run_bench when BenchRunOptions::stop was raised before every entry was done.
class BenchInterrupted : public std::runtime_error {
 public:
  BenchInterrupted(std::size_t done, std::size_t total)
      : std::runtime_error("interrupted after " + std::to_string(done) + " of " +
                           std::to_string(total) + " entries"),
        done_(done),
        total_(total) {}
  std::size_t done() const { return done_; }    ///< entries with a record (cached included)
  std::size_t total() const { return total_; }  ///< entries of the run

 private:
  std::size_t done_, total_;
};

/// Runs every (case, problem, solver, start) entry and returns the results JSON of
/// benchmarks/bench_report.hpp (records in a fixed order: case, problem, solver, start, whatever
/// the thread schedule; only the timing fields, bench_timing_fields(), differ between runs with the
/// same seed, unless a solve hits its time limit). The records add "median_of" (number of timed
/// solves) and "mpi_rank"; the results add "resumed_entries" (records taken from the cache) and
/// "mpi_ranks". InvalidArgument for jobs < 1 or repetitions < 1; BenchInterrupted when options.stop
/// was raised. With options.distribute, null in the helper processes (see BenchDistributor).
nlohmann::json run_bench(const std::vector<BenchCase>& cases, const BenchRunOptions& options);

/// Throws InvalidArgument (one line naming the path and why) unless the results cache at `path`
/// is absent, empty or a cache keel wrote: a regular file of one hard link (not a symbolic link,
/// a folder or a device) whose first line starts as keel's records do, of at most 256 MiB (it is
/// read whole when the run starts; --fresh removes one that grew larger). run_bench checks it
/// before any solve, so a user's file (or a link out of --out) at that path is never appended to.
void check_results_cache(const std::string& path);

/// check_results_cache, then (when `fresh`) removes the cache: --fresh deletes only keel's own.
void prepare_results_cache(const std::string& path, bool fresh);

/// A progress bar on stderr for run_bench: silent for the first second; on a terminal one line
/// redrawn in place, otherwise a line at every further 10%. Thread-safe (run_bench serializes).
std::function<void(std::size_t, std::size_t, const std::string&)> stderr_progress();

/// "keel VERSION (commit COMMIT, BUILD_TYPE build)", the commit and build type as configured
/// (what `keel --version` prints; the commit is the one recorded in bench results).
std::string version_string();

}  // namespace keel::bench
