// The benchmark report writer (docs/benchmarks.md): tables, Dolan-More performance
// profiles, success rates, convergence histories and a scaling plot, as a pure function of the
// results JSON that the suite runner produces. Nothing here runs a solver.
//
// The results JSON (every key required; "(or null)" marks the nullable ones):
//   {"suite": string, "seed": integer, "jobs": integer, "total_time_s": number >= 0,
//    "machine": {"hostname": string, "cores": integer, "cpu": string, "blas": string (optional:
//                the BLAS and its thread count, synthesis/blas_runtime.hpp)},
//    "commit": string, "keel_version": string,
//    "cases": [{"name": string, "suite": string, "controller_order": integer,
//               "plant_order": integer, "sample_time": number >= 0 (0 = continuous),
//               "realizations": [{"name": string, "psi_total": number (or null),
//                                 "real_radius": number (or null)}],
//               "bounds" (optional): {"psi_lower_bound": number (or null),
//                                     "real_radius_upper_bound": number (or null), ...}}],
//    "records": [{"case": string (a name in "cases"), "problem": string, "solver": string,
//                 "start": string, "status": string, "message": string, "accepted": boolean,
//                 "objective_start", "objective", "psi_total", "real_radius": number (or null),
//                 "iterations", "objective_evaluations", "gradient_evaluations": integer >= 0,
//                 "wall_time_s": number >= 0, "evaluation_time_s": number >= 0 (or null),
//                 "history": [number (or null), ...] (best-so-far objective per evaluation)}]}
// Objectives are minimized (the runner records what the solver minimized). Malformed input
// gives keel::InvalidArgument with one line naming the field, e.g.
// "results.records[3].status: missing".
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace keel::bench {

/// A Dolan-More performance profile (Dolan & More 2002, Math. Programming 91:201-213) of the
/// solvers over a set P of instances. An instance is a (case, problem, start) triple; the cost of
/// solver s on instance p is t_{p,s} = the metric of its record there if that record is a success
/// (status "converged" and accepted), +inf otherwise (a failure, a refusal, or no record at all);
/// r_{p,s} = t_{p,s} / min_s t_{p,s}; rho_s(tau) = |{p : r_{p,s} <= tau}| / |P|. Instances that no
/// solver succeeded on stay in P (every r there is +inf), so they lower every curve: rho_s(tau)
/// tends to (successes of s) / |P|, not to 1.
struct PerformanceProfile {
  /// Solver names, sorted.
  std::vector<std::string> solvers;
  /// The sorted distinct finite ratios r_{p,s}, always starting with 1 (just {1} when nothing
  /// succeeded). rho is a right-continuous step function of tau that is constant between
  /// consecutive taus, so these points describe it exactly.
  std::vector<double> taus;
  /// rho[s][i] = rho_{solvers[s]}(taus[i]), a fraction in [0, 1], non-decreasing in i.
  std::vector<std::vector<double>> rho;
  /// |P|, the number of instances (0 gives rho = 0 everywhere).
  std::size_t instances = 0;
};

/// The floor below which a metric value is raised before the ratios are formed, so that a 0 s
/// timing (below the clock's resolution) or a 0-evaluation success does not divide by zero:
/// 1e-6 s for "wall_time_s", 1 evaluation for "objective_evaluations". Values at or above the
/// floor are unchanged, so the profile is invariant under scaling every metric value by a
/// constant as long as the scaled values stay above the floor. InvalidArgument for any other
/// metric.
double profile_metric_floor(const std::string& metric);

/// The performance profile of `records` (the results' "records" array) for `metric`
/// ("wall_time_s" or "objective_evaluations"), over the records whose "problem" equals
/// `problem_filter` (all records when it is empty). The solvers are every solver named in the
/// selected records. If several records share (case, problem, start, solver), the cheapest
/// success among them counts. InvalidArgument for an unknown metric or a malformed record (the
/// message names the field, e.g. "records[3].status: missing").
PerformanceProfile performance_profile(const nlohmann::json& records, const std::string& metric,
                                       const std::string& problem_filter = "");

/// rho_s(tau) of profile `p` for solver index `s` at any tau >= 0: the value at the largest
/// p.taus[i] <= tau (0 for tau < 1).
double profile_value(const PerformanceProfile& p, std::size_t s, double tau);

/// Counts of one solver's records.
struct SuccessRate {
  std::size_t attempts = 0;   ///< every record of the solver, refusals included
  std::size_t successes = 0;  ///< status "converged" and accepted
  std::size_t refused = 0;    ///< status "refused" (the solver declined the problem)
  /// successes / attempts (0 when there are no attempts).
  double rate() const {
    return attempts ? static_cast<double>(successes) / static_cast<double>(attempts) : 0.0;
  }
};

/// True when `record` is a success: "status" is "converged" and "accepted" is true. Does not
/// validate the rest of the record.
bool is_success(const nlohmann::json& record);

/// Per solver (key: solver name), the attempts, successes and refusals over the records whose
/// "problem" equals `problem_filter` (all when empty). InvalidArgument for a malformed record.
std::map<std::string, SuccessRate> success_rates(const nlohmann::json& records,
                                                 const std::string& problem_filter = "");

/// Checks the whole results JSON against the format above; InvalidArgument naming the first bad
/// field ("results.cases[1].controller_order: expected an integer >= 0, got string").
void validate_bench_results(const nlohmann::json& results);

/// CSV of the records, one row per record (history left out, its length in "history_length"),
/// header: case,problem,solver,start,status,accepted,objective_start,objective,psi_total,
/// real_radius,iterations,objective_evaluations,gradient_evaluations,wall_time_s,
/// evaluation_time_s,psi_certified_gap,real_radius_certified_ratio,history_length,message. The
/// certified gaps (psi_total / bound - 1, real_radius / bound, against the case's "bounds") are
/// given for realization problems only (not lqr-*, which change the loop). RFC 4180 quoting (fields
/// with a comma, a quote or a line break are quoted, quotes doubled); null numbers are empty
/// fields; numbers round-trip.
std::string bench_results_csv(const nlohmann::json& results);

/// The fields of the results that depend on the machine, the load and the schedule rather than
/// on the seed and the build: at the top "jobs", "total_time_s", "machine", "resumed_entries" and
/// "mpi_ranks" (processes of a distributed run, benchmarks/bench_mpi.hpp); in each record
/// "wall_time_s", "evaluation_time_s", "median_of" and "mpi_rank" (the rank that solved it); in
/// each row of the suite sections (`sections`, one table): "riccati" rows "solves" and
/// "median_time_s"; "scaling" rows (the large suite, benchmarks/bench_scaling.hpp)
/// "median_time_s" and "runs"; "reference" rows (benchmarks/bench_reference.hpp) the times,
/// solve counts, ratio, speed goal and note.
struct BenchTimingSection {
  std::string key;                  ///< the results field holding the rows, e.g. "riccati"
  std::vector<std::string> ids;     ///< fields naming a row in timings.json
  std::vector<std::string> fields;  ///< its timing fields
};
struct BenchTimingFields {
  std::vector<std::string> top, record;
  std::vector<BenchTimingSection> sections;
};
const BenchTimingFields& bench_timing_fields();

/// `results` without the timing fields: what results.json holds. Byte-identical (as dumped) for
/// two runs of the same suite, seed and build, whatever --jobs, the machine load or an
/// interrupted and resumed run (unless a solve hits its time limit, whose iterate depends on
/// speed).
nlohmann::json bench_results_without_timings(const nlohmann::json& results);

/// The timing fields alone: what timings.json holds. {top fields..., "records": [{"case",
/// "problem", "solver", "start", record timing fields...}] and, for each section present
/// (BenchTimingFields::sections), KEY: [{its ids..., its timing fields...}]}, records and rows in
/// the order of the results.
nlohmann::json bench_timings(const nlohmann::json& results);

/// The report as files (name -> contents), a pure function of `results` apart from running
/// gnuplot for the PNGs:
///   report.md     header (suite, seed, machine, commit, jobs, total time); per case the
///                 realization table; per problem kind the solver table (successes / attempts,
///                 refusals, median time and evaluations of successes, other outcomes) and the
///                 best objective per case; the performance profiles; convergence; scaling
///   results.json  bench_results_without_timings(results), pretty-printed
///   timings.json  bench_timings(results), pretty-printed
///   results.csv   bench_results_csv
///   profiles.csv  metric,problems,solver,instances,tau,rho: every profile drawn ("(all)" = all
///                 problems together, else one problem kind)
///   plots.gp      the gnuplot script (data inline), for re-rendering
///   profile_time.png, profile_evaluations.png   rho_s(tau), log2 tau, one panel for all
///                 problems plus one per problem kind when there are several
///   convergence.png   best-so-far objective against evaluations, every solver, on the first
///                 instance of each problem kind that has a history (at most 4 panels; log y
///                 when all plotted values are > 0); histories thinned to <= 400 points
///   scaling.png   median evaluation_time_s and wall_time_s of successes against
///                 controller_order, log-log, one curve per solver; only with >= 2 distinct
///                 controller orders among the successes (else report.md says why)
/// The profile and convergence PNGs are left out, with a note in report.md, when there are no
/// records / no histories. InvalidArgument (validate_bench_results) for malformed input;
/// std::runtime_error if gnuplot fails.
std::map<std::string, std::string> bench_report_files(const nlohmann::json& results);

}  // namespace keel::bench
