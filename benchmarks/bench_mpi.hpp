// `keel bench` distributed over MPI ranks (docs/benchmarks.md, "Distributed runs with
// MPI"). In a build with -DKEEL_WITH_MPI=ON, `mpirun -np N keel bench SUITE` shares the entries of
// the suite among the N ranks; rank 0 hands them out one at a time (a dynamic work queue), solves
// some itself on its own --jobs threads, gathers every record (as serialized JSON), keeps the
// results cache and writes the one report. The other ranks write and print nothing (errors
// aside). Without the build switch, or without an MPI launcher, everything is one process.
#pragma once

#include <string>

#include "benchmarks/bench_suite.hpp"

namespace keel::bench {

/// The MPI context of the keel process: one per process, made at the start of main and alive
/// until its end (the destructor calls MPI_Finalize when the constructor initialized MPI).
class BenchMpi {
 public:
  /// Initializes MPI (MPI_Init_thread, asking for MPI_THREAD_MULTIPLE) only in a KEEL_WITH_MPI
  /// build started by an MPI launcher, recognized by its environment (OMPI_COMM_WORLD_SIZE from
  /// Open MPI's mpirun, PMI_SIZE or PMIX_RANK from other launchers); a plain `keel` run never
  /// calls MPI (no singleton init). A build without MPI started by mpirun with more than one
  /// process refuses to run (every rank would write the same report): launched_without_mpi().
  BenchMpi(int* argc, char*** argv);
  ~BenchMpi();
  BenchMpi(const BenchMpi&) = delete;
  BenchMpi& operator=(const BenchMpi&) = delete;

  int rank() const { return rank_; }  ///< 0 in a single process
  int size() const { return size_; }  ///< 1 in a single process
  /// True when a launcher started several processes of a build without MPI support.
  bool launched_without_mpi() const { return launched_without_mpi_; }
  /// Non-empty when MPI's rank or size disagrees with the launcher's (a broken link: the run
  /// must stop, every process would act as rank 0).
  const std::string& startup_error() const { return startup_error_; }

  /// BenchRunOptions::distribute for this process: empty for a single process (run_bench then
  /// uses its own thread pool). With several ranks: rank 0 (the results process) checks that
  /// every rank built the same entry keys, then deals out the todo entries, costliest-looking
  /// first (last in the fixed order, where the random suite puts its largest controllers), to its
  /// own jobs threads and to the jobs threads of every other rank, which ask for one entry at a
  /// time and send back its record; rank 0 stores every record (results cache, progress). A stop
  /// raised on any rank ends the dealing (BenchInterrupted on every rank); an exception on any
  /// rank is rethrown on rank 0 as std::runtime_error naming the rank (fail() then ends all).
  /// Needs MPI_THREAD_MULTIPLE from the library when jobs > 1 (InvalidArgument otherwise).
  BenchDistributor distributor() const;

  /// Reports a fatal error `line` (one line, no newline; empty: already printed) and ends the run
  /// with status `code`; every non-zero exit under mpirun goes through here, since a rank that
  /// ends in MPI_Finalize would wait there for ranks still working. In a single process: prints
  /// it on stderr and returns code. With several ranks: rank 0 prints it
  /// and calls MPI_Abort (which ends every rank: none is left waiting); another rank first waits
  /// 3 s, so that an error every rank hits (a bad argument) is printed once, by rank 0, before
  /// the abort ends it, then prints the line with "rank R: " after its "keel: " and aborts.
  int fail(const std::string& line, int code) const;

 private:
  int rank_ = 0, size_ = 1;
  int provided_ = 0;  ///< MPI thread support level
  bool initialized_ = false, launched_without_mpi_ = false;
  std::string startup_error_;
};

}  // namespace keel::bench
