// The keel command line (cli/app.hpp): argument parsing and dispatch to the studies (studies/) and
// the benchmark library (benchmarks/).
#include "cli/app.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>

#include "base/error.hpp"
#include "base/hash.hpp"
#include "benchmarks/bench_limits.hpp"
#include "benchmarks/bench_mpi.hpp"
#include "benchmarks/bench_reference.hpp"
#include "benchmarks/bench_report.hpp"
#include "benchmarks/bench_riccati.hpp"
#include "benchmarks/bench_scaling.hpp"
#include "benchmarks/bench_suite.hpp"
#include "benchmarks/embedded_data.hpp"
#include "benchmarks/slicot.hpp"
#include "problems/case_file.hpp"
#include "solvers/registry.hpp"
#include "studies/case_run.hpp"
#include "studies/certify.hpp"
#include "studies/finite_precision.hpp"
#include "studies/fwl_pareto.hpp"
#include "studies/fwl_table.hpp"
#include "studies/implementation_responses.hpp"
#include "studies/quadrotor.hpp"
#include "studies/quadrotor_envelope.hpp"
#include "studies/quadrotor_realize.hpp"
#include "studies/realize.hpp"
#include "studies/report.hpp"
#include "studies/stability_analysis.hpp"
#include "studies/time_delay.hpp"
#include "studies/tune.hpp"
#include "synthesis/blas_runtime.hpp"

namespace {

// The default of --solver: keel::default_solver(), or empty (then --solver is needed) in a build
// with none of its solvers.
std::string default_solver_name() {
  try {
    return keel::default_solver();
  } catch (const keel::InvalidArgument&) {
    return "";
  }
}

// A solver name as part of a folder name: ':' written '-'.
std::string in_name(std::string solver) {
  std::replace(solver.begin(), solver.end(), ':', '-');
  return solver;
}

// OUT/NAME for a report, checked before any work (studies::check_report_target): keel refuses a
// target it did not write, with exit 2.
// The target is locked until keel exits (studies::ReportLock): a second run into the same folder
// meanwhile is refused. Under mpirun only rank 0 writes, so only it locks and checks (writer =
// false on the others: their check, which creates and removes missing parent folders to test
// them, raced with rank 0's and could refuse a new --out).
std::filesystem::path report_dir(const std::string& out_dir, const std::string& name,
                                 bool writer = true) {
  static std::vector<std::unique_ptr<keel::studies::ReportLock>> held;
  std::filesystem::path dir = std::filesystem::path(out_dir) / name;
  if (!writer) return dir;
  held.push_back(std::make_unique<keel::studies::ReportLock>(dir));
  keel::studies::check_report_target(dir);
  return dir;
}

// --starts: false (after the one-line error) for a count outside 0..100000 (the range of a
// case file's "starts").
bool starts_ok(int random_starts) {
  if (random_starts >= 0 && random_starts <= 100000) return true;
  std::cerr << "keel: --starts: " << random_starts << ", expected 0 to 100000 random starts\n";
  return false;
}

// An option given on the command line that the input has no use for is an error naming it.
void refuse_if_given(const CLI::Option* option, const std::string& why) {
  if (option->count() > 0) {
    throw keel::InvalidArgument(option->get_name() + ": does not apply " + why);
  }
}

std::optional<keel::models::Uh60Variant> parse_case(const std::string& name) {
  if (name == "uh60") return keel::models::Uh60Variant::RadianConsistent;
  if (name == "uh60-deg") return keel::models::Uh60Variant::Tabulated;
  return std::nullopt;
}

// Writes report.md (`md`) and the JSON `j` (as json_name) into dir atomically, then prints the
// JSON (--json) or `text` (the Markdown when empty) followed by the report's path.
void write_report(const std::filesystem::path& dir, const std::string& md, const nlohmann::json& j,
                  bool json_stdout, const std::string& json_name = "report.json",
                  const std::string& text = "") {
  keel::studies::write_files_atomically(dir, {{"report.md", md}, {json_name, j.dump(2) + "\n"}});
  if (json_stdout) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << (text.empty() ? md : text) << "report: " << (dir / "report.md").string() << "\n";
  }
}

// Writes a study's `files` into dir atomically, then prints files[json_name] (--json) or
// files[md_name] up to its first plot, followed by the report's path.
void write_report_files(const std::filesystem::path& dir,
                        const std::map<std::string, std::string>& files, const std::string& md_name,
                        const std::string& json_name, bool json_stdout) {
  keel::studies::write_files_atomically(dir, files);
  if (json_stdout) {
    const std::string& j = files.at(json_name);
    std::cout << j << (j.empty() || j.back() != '\n' ? "\n" : "");
    return;
  }
  const std::string& md = files.at(md_name);
  std::cout << md.substr(0, md.find("\n![")) << "\nreport: " << (dir / md_name).string() << "\n";
}

int run_uh60(const std::string& variant_name, const std::string& out_dir, bool json_stdout) {
  const auto variant = parse_case(variant_name);
  if (!variant) {
    std::cerr << "keel: overview: unknown case '" << variant_name
              << "', expected uh60 or uh60-deg\n";
    return 2;
  }
  const std::filesystem::path dir = report_dir(out_dir, variant_name);
  const nlohmann::json overview = keel::studies::uh60_overview(*variant);
  write_report(dir, keel::studies::uh60_overview_markdown(overview), overview, json_stdout,
               "report.json", keel::studies::uh60_overview_text(overview));
  return 0;
}

// A case argument names a case file when it ends in ".json" or contains a '/'.
bool is_case_file(const std::string& name) {
  if (name.find('/') != std::string::npos) return true;
  if (name.size() <= 5) return false;
  std::string suffix = name.substr(name.size() - 5);
  std::transform(suffix.begin(), suffix.end(), suffix.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return suffix == ".json";  // FILE.JSON too
}

keel::CaseFile load_case_file(const std::string& path) {
  keel::CaseFileOptions o;
  o.known_solvers = keel::solver_names();
  return keel::parse_case_file(path, o);
}

// Exit status 3 (after the report is written) when the loop's stability is not established: the
// report's numbers are then not margins of a loop known to be stable (docs/case-format.md).
int stability_exit_code(const nlohmann::json& stability) {
  if (!stability.is_object() || stability["verdict"].get<std::string>() != "not established") {
    return 0;
  }
  std::cerr << "keel: stability not established: " << stability["reason"].get<std::string>()
            << "\n";
  return 3;
}

// A sparse plant of more than 10^5 states: one line up front with the measured costs, and a
// refusal above the cap (studies/case_run.hpp, sparse_work_check).
void announce_sparse_work(const keel::CaseFile& c, const std::string& command) {
  const std::string line = keel::studies::sparse_work_check(c, command);
  if (!line.empty()) std::cerr << "keel: " << command << ": " << line << "\n";
}

// `keel realize FILE`: the realize tasks of a case file; --objective / --solver, when given,
// replace the tasks' lists. With both given every realize task would be the same run, so only the
// first one (with its other options) is kept.
int run_realize_file(const std::string& path, const std::optional<std::string>& objective,
                     const std::optional<std::string>& solver, const std::string& out_dir,
                     bool json_stdout) {
  keel::CaseFile c = load_case_file(path);
  keel::require_runnable_tasks(c);  // before the task lists are edited: its run[k] is the file's
  // The folder says what ran: realize-NAME for the file's tasks, with -OBJECTIVE and -SOLVER
  // (':' as '-') when the command line replaced them, so that runs do not replace each other.
  std::string folder = "realize-" + c.name;
  if (objective) folder += "-" + *objective;
  if (solver) folder += "-" + in_name(*solver);
  if (objective || solver) {
    for (keel::CaseTask& t : c.tasks) {
      if (auto* r = std::get_if<keel::RealizeTask>(&t)) {
        if (objective) r->objectives = {keel::parse_realization_objective(*objective)};
        if (solver) r->solvers = {keel::solver_info(*solver).name};
      }
    }
    if (objective && solver) {
      bool first = true;
      std::erase_if(c.tasks, [&](const keel::CaseTask& t) {
        if (!std::holds_alternative<keel::RealizeTask>(t)) return false;
        const bool drop = !first;
        first = false;
        return drop;
      });
    }
  }
  keel::studies::require_fitting_case_solvers(c, objective.has_value(), solver.has_value());
  const std::filesystem::path dir = report_dir(out_dir, folder);
  announce_sparse_work(c, "realize");
  const nlohmann::json report = keel::studies::realize_case(
      c, [](const std::string& line) { std::cerr << "realize: " << line << "\n"; });
  const std::string text = keel::studies::realize_case_text(report);
  write_report(dir, "# keel realize " + path + "\n\n```\n" + text + "```\n", report, json_stdout,
               "report.json", text);
  bool any = false;
  for (const nlohmann::json& r : report["runs"]) any = any || !r["best"].is_null();
  if (!any) return 1;
  return stability_exit_code(report["stability"]);
}

// The sample time of a study of a discrete loop on a case file: a discrete case's own (--h, when
// given, must equal it); a continuous case is discretized at --h.
double case_sample_time(const keel::CaseFile& c, double h, bool h_given) {
  return keel::study_sample_time(c, h_given ? std::optional<double>(h) : std::nullopt, h, "--h");
}

// `keel analyze CASE`: the fragility table of a case file's loop, of its sampled loop at --h (a
// continuous file without a sample_time), and the file's published figures. A built-in case is its
// case file. Exit 3 (after the report) when a loop's stability is not established.
int run_analyze(const std::string& case_name, double h, bool h_given, const std::string& out_dir,
                bool json_stdout) {
  const bool builtin = case_name == "uh60" || case_name == "uh60-deg";
  if (!builtin && !is_case_file(case_name)) {
    std::cerr << "keel: analyze: unknown case '" << case_name
              << "', expected uh60, uh60-deg or a case file (FILE.json)\n";
    return 2;
  }
  // CaseFileError: exit 2, nothing written
  const keel::CaseFile c =
      builtin ? keel::bench::builtin_case(case_name) : load_case_file(case_name);
  const keel::studies::AnalyzeOptions o =
      keel::studies::analyze_options(c, h_given ? std::optional<double>(h) : std::nullopt, "--h");
  const std::filesystem::path dir = report_dir(out_dir, "analyze-" + c.name);
  announce_sparse_work(c, "analyze");
  const nlohmann::json a = keel::studies::analyze_case(c, o);
  write_report(dir, keel::studies::analyze_case_markdown(a), a, json_stdout, "table.json");
  int rc = 0;
  for (const nlohmann::json& loop : a["loops"])
    rc = std::max(rc, stability_exit_code(loop["stability"]));
  return rc;
}

// `keel realize CASE --objective pareto`: the Pareto front of Psi_total, M_L2 and the noise gain
// (studies/fwl_pareto.hpp) of a built-in case at --h (default 0.01 s) or a case file's loop (its
// sample time, or --h for a continuous file).
int run_realize_pareto(const std::string& case_name, const std::string& solver_name,
                       int random_starts, int grid_steps, double h, bool h_given,
                       const std::string& out_dir, bool json_stdout) {
  if (!starts_ok(random_starts)) return 2;
  if (grid_steps < 1 || grid_steps > 20) {
    std::cerr << "keel: --grid-steps: " << grid_steps << ", expected 1..20\n";
    return 2;
  }
  keel::studies::FwlParetoOptions o;
  o.grid_steps = grid_steps;
  o.solver = solver_name;
  o.search.random_starts = random_starts;
  o.progress = [](const std::string& line) { std::cerr << line << "\n"; };
  keel::studies::FwlParetoResult r;
  std::filesystem::path dir;
  if (is_case_file(case_name)) {
    const keel::CaseFile c = load_case_file(case_name);
    h = case_sample_time(c, h, h_given);
    dir = report_dir(out_dir, "pareto-" + c.name);
    r = keel::studies::case_fwl_pareto(c, h, o);
  } else {
    const auto variant = parse_case(case_name);
    if (!variant) {
      std::cerr << "keel: realize: unknown case '" << case_name
                << "', expected uh60, uh60-deg or a case file (FILE.json)\n";
      return 2;
    }
    if (!h_given) h = 0.01;
    dir = report_dir(out_dir, "pareto-" + case_name);
    r = keel::studies::uh60_fwl_pareto(*variant, h, o);
  }
  write_report_files(dir, keel::studies::fwl_pareto_files(r), "pareto.md", "pareto.json",
                     json_stdout);
  return std::any_of(r.points.begin(), r.points.end(),
                     [](const keel::studies::FwlParetoPoint& p) { return p.swept && p.accepted; })
             ? 0
             : 1;
}

// `keel fwl CASE`: the finite-word-length table (studies/fwl_table.hpp) of a built-in case at --h
// (default 0.01 s) or a case file's loop (its sample time, or --h for a continuous file).
int run_fwl(const std::string& case_name, double h, bool h_given, int word_length,
            const std::string& out_dir, bool json_stdout) {
  keel::studies::FwlTableOptions o;
  o.word_length = word_length;
  keel::studies::FwlTableResult r;
  std::filesystem::path dir;
  if (is_case_file(case_name)) {
    const keel::CaseFile c = load_case_file(case_name);
    h = case_sample_time(c, h, h_given);
    if (!(h > 0.0) || !std::isfinite(h)) {
      throw keel::InvalidArgument("--h: the case is continuous; give a sample time > 0 s");
    }
    dir = report_dir(out_dir, "fwl-" + c.name);
    r = keel::studies::case_fwl_table(c, h, o);
  } else {
    const auto variant = parse_case(case_name);
    if (!variant) {
      std::cerr << "keel: fwl: unknown case '" << case_name
                << "', expected uh60, uh60-deg or a case file (FILE.json)\n";
      return 2;
    }
    if (!(h > 0.0) || !std::isfinite(h)) {
      throw keel::InvalidArgument("--h: " + std::to_string(h) + ", expected a sample time > 0 s");
    }
    dir = report_dir(out_dir, "fwl-" + case_name);
    r = keel::studies::uh60_fwl_table(*variant, h, o);
  }
  write_report_files(dir, keel::studies::fwl_table_files(r), "fwl.md", "fwl.json", json_stdout);
  return 0;
}

int run_realize(const std::string& case_name, const std::string& objective,
                const std::string& solver_name, int random_starts, double h,
                const std::string& out_dir, bool json_stdout) {
  const auto variant = parse_case(case_name);
  if (!variant) {
    std::cerr << "keel: realize: unknown case '" << case_name << "', expected uh60 or uh60-deg\n";
    return 2;
  }
  if (!starts_ok(random_starts)) return 2;
  keel::RealizationSearchOptions o;
  o.objective = keel::parse_realization_objective(objective);
  o.random_starts = random_starts;
  if (h == 0.0 && keel::needs_discrete_loop(o.objective)) {
    std::cerr << "keel: --h: objective " << objective
              << " needs a discrete loop (give the sample time, e.g. --h 0.01)\n";
    return 2;
  }
  const std::unique_ptr<keel::Solver> solver = keel::make_solver(solver_name);
  const keel::RealizationSearch search = keel::studies::uh60_realization_search(*variant, h, o);
  keel::studies::require_fitting_solver(solver_name, search, "--solver");
  const std::filesystem::path dir = report_dir(out_dir, "realize-" + case_name + "-" + objective);
  const keel::SolverOptions so =
      keel::studies::realization_solver_options(solver_name, search, 1e-10);
  const nlohmann::json report = keel::studies::realize(case_name, search, *solver, so);
  const std::string text = keel::studies::realize_text(report);
  write_report(dir,
               "# keel realize " + case_name + " --objective " + objective + " --solver " +
                   solver_name + "\n\n```\n" + text + "```\n",
               report, json_stdout, "report.json", text);
  return report["best"].is_null() ? 1 : 0;
}

// "all" or a comma-separated list of registry names (unknown names throw InvalidArgument here,
// before any work).
std::vector<std::string> parse_solver_list(const std::string& solvers_csv) {
  if (solvers_csv == "all") return keel::solver_names();
  std::vector<std::string> solvers;
  std::string item;
  for (char c : solvers_csv + ",") {
    if (c != ',') {
      item += c;
    } else if (!item.empty()) {
      keel::solver_info(item);
      solvers.push_back(item);
      item.clear();
    }
  }
  if (solvers.empty()) {
    throw keel::InvalidArgument("--solvers: '" + solvers_csv +
                                "' names no solver (a comma-separated list, or all)");
  }
  return solvers;
}

// Raised by SIGINT/SIGTERM during `keel bench`: no new entry starts, the running ones finish
// into the results cache, and no report is written.
std::atomic<bool> bench_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);
bool bench_signal_quiet = false;  // no message (under mpirun; set before the handler)

void on_bench_signal(int sig) {
  bench_stop.store(true);
  static const char msg[] =
      "\nkeel bench: interrupted: finishing the running entries (again to quit at once)\n";
  if (!bench_signal_quiet) {
    [[maybe_unused]] const ssize_t n = write(STDERR_FILENO, msg, sizeof msg - 1);
  }
  std::signal(sig, SIG_DFL);  // a second signal ends the process
}

// The seed of the random suite when --seed is not given.
constexpr unsigned kDefaultBenchSeed = 1;

// `keel bench SUITE|FILE`: every (case, problem, solver, start) entry of a suite or a case file,
// on --jobs threads; the report (profiles, tables, plots, CSV/JSON) under out/bench-NAME. Each
// finished entry goes to out/bench-NAME.cache.jsonl at once, so an interrupted run resumes.
// Under mpirun the entries are shared among the ranks (benchmarks/bench_mpi.hpp): only rank 0
// touches the cache, prints and writes the report.
int run_bench(const keel::bench::BenchMpi& mpi, const std::string& target,
              std::optional<int> repetitions_option, const std::string& solvers_csv, int jobs,
              unsigned seed, const std::string& out_dir, bool quiet, bool fresh,
              const keel::bench::ScalingOptions& scaling_options,
              const keel::bench::ReferenceOptions& reference_options,
              const std::string& sizes_csv) {
  if (jobs < 1) throw keel::InvalidArgument("--jobs: " + std::to_string(jobs) + ", expected >= 1");
  // --repetitions applies to every part; when not given: 1 solve per entry, 5 per CAREX/DAREX
  // equation, 3 timed runs per large-suite measurement and per side of a reference row.
  const int repetitions = repetitions_option.value_or(1);
  keel::bench::check_repetitions(repetitions);
  std::vector<keel::bench::BenchCase> cases = is_case_file(target)
                                                  ? keel::bench::case_file_cases(target)
                                                  : keel::bench::suite_cases(target, seed);
  // The report folder (and its cache) says which entries ran: bench-NAME for the whole suite or
  // file, with -SOLVERS (the solvers kept, ':' as '-', joined by '+'), -seed-N, -sizes-N+N... and
  // -dense-N / -nyquist-dense-N when those options select other entries than the defaults, so
  // that runs of different entries into one --out do not replace each other's report.
  std::string variant;
  if (solvers_csv != "all") {
    const std::vector<std::string> keep = parse_solver_list(solvers_csv);
    std::set<std::string> kept_names, all_names;
    for (keel::bench::BenchCase& c : cases) {
      for (keel::bench::BenchProblem& p : c.problems) {
        std::vector<std::string> kept;
        for (const std::string& s : p.solvers) {
          all_names.insert(s);
          if (std::find(keep.begin(), keep.end(), s) != keep.end()) kept.push_back(s);
        }
        kept_names.insert(kept.begin(), kept.end());
        p.solvers = kept;
      }
    }
    if (kept_names != all_names) {
      for (const std::string& s : kept_names) variant += (variant.empty() ? "-" : "+") + in_name(s);
    }
    if (all_names.empty()) {
      throw keel::InvalidArgument("--solvers: does not apply to " + target +
                                  ", which runs no solver");
    }
    if (kept_names.empty()) {
      throw keel::InvalidArgument("--solvers: none of " + solvers_csv +
                                  " is among the solvers of " + target);
    }
  }
  keel::bench::BenchRunOptions o;
  o.jobs = jobs;
  o.repetitions = repetitions;
  o.seed = seed;
  o.suite = is_case_file(target) ? cases.front().name : target;
  if (seed != kDefaultBenchSeed) variant += "-seed-" + std::to_string(seed);
  if (!is_case_file(target) && keel::bench::suite_has_scaling(target)) {
    const keel::bench::ScalingOptions defaults;
    if (scaling_options.sizes != defaults.sizes) {
      const char* separator = "-sizes-";
      for (const Eigen::Index n : scaling_options.sizes) {
        variant += separator + std::to_string(n);
        separator = "+";
      }
    }
    if (scaling_options.dense_limit != defaults.dense_limit) {
      variant += "-dense-" + std::to_string(scaling_options.dense_limit);
    }
    if (scaling_options.nyquist_dense_limit != defaults.nyquist_dense_limit) {
      variant += "-nyquist-dense-" + std::to_string(scaling_options.nyquist_dense_limit);
    }
  }
  if (!is_case_file(target) && keel::bench::suite_has_reference(target) &&
      reference_options.sizes != keel::bench::ReferenceOptions().sizes) {
    const char* separator = "-sizes-";
    for (const Eigen::Index n : reference_options.sizes) {
      variant += separator + std::to_string(n);
      separator = "+";
    }
  }
  // A long selection becomes its hash (a folder name stays well under the file system's 255).
  if (variant.size() > 80) {
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx",
                  static_cast<unsigned long long>(keel::fnv1a(variant.data(), variant.size())));
    variant = std::string("-selection-") + hex;
  }
  const std::string name = "bench-" + o.suite + variant;
  const bool root = mpi.rank() == 0;
  const std::filesystem::path dir = report_dir(out_dir, name, root);
  if (!quiet && root) o.progress = keel::bench::stderr_progress();
  o.cache_path = (std::filesystem::path(out_dir) / (name + ".cache.jsonl")).string();
  if (!root) o.cache_path.clear();
  if (root) keel::bench::prepare_results_cache(o.cache_path, fresh);  // keel's own only
  o.distribute = mpi.distributor();
  o.mpi_ranks = mpi.size();
  o.mpi_rank = mpi.rank();
  o.stop = &bench_stop;
  bench_stop.store(false);
  // Under mpirun a stop also comes as the SIGTERM of an MPI_Abort, or from mpirun forwarding
  // Ctrl-C to every rank: no message then (rank 0 reports the interrupt if it gets that far).
  bench_signal_quiet = mpi.size() > 1;
  std::signal(SIGINT, on_bench_signal);
  std::signal(SIGTERM, on_bench_signal);
  nlohmann::json results;
  try {
    results = keel::bench::run_bench(cases, o);
  } catch (const keel::bench::BenchInterrupted& e) {
    if (!root) return 130;
    std::cerr << "keel bench: " << e.what() << "; no report written; the finished entries are in "
              << o.cache_path << ": rerun the same command to resume\n";
    return 130;
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (!root) return 0;  // rank 0 has the results
  const std::size_t resumed = results["resumed_entries"].get<std::size_t>();
  if (resumed > 0) {  // also with --quiet: the report mixes earlier solves in
    std::cerr << "keel bench: " << resumed << " of " << results["records"].size()
              << " entries from the results cache " << o.cache_path << " (--fresh to redo them)\n";
  }
  // The parts of a suite beside its solver entries, one row each: the CAREX/DAREX equations, the
  // large suite's scaling and keel against SLICOT. Each runs when its suite does, adds its rows
  // under results[key] (and its time to total_time_s), then its part of the report.
  using Files = std::map<std::string, std::string>;
  struct Section {
    const char* key;
    bool (*applies)(const std::string& suite);
    std::function<nlohmann::json()> run;
    std::function<void(const nlohmann::json& rows, Files& files)> report;
  };
  const std::vector<Section> sections{
      {"riccati", keel::bench::suite_has_riccati,
       [&] { return keel::bench::riccati_benchmark(repetitions_option.value_or(5)); },
       [](const nlohmann::json& rows, Files& files) {
         files["report.md"] += keel::bench::riccati_markdown(rows);
         files["riccati.csv"] = keel::bench::riccati_csv(rows);
       }},
      {"scaling", keel::bench::suite_has_scaling,
       [&] {
         if (!quiet) std::cerr << "bench: large suite, sizes " << sizes_csv << "\n";
         keel::bench::ScalingOptions run = scaling_options;
         run.repetitions = repetitions_option.value_or(run.repetitions);
         return keel::bench::scaling_benchmark(run);
       },
       [](const nlohmann::json& rows, Files& files) {
         files["report.md"] += keel::bench::scaling_markdown(rows, files);
       }},
      {"reference", keel::bench::suite_has_reference,
       [&] {
         if (!quiet) {
           std::cerr << "bench: reference suite (keel against SLICOT), sizes " << sizes_csv << "\n";
         }
         keel::bench::ReferenceOptions run = reference_options;
         run.repetitions = repetitions_option.value_or(run.repetitions);
         return keel::bench::reference_benchmark(run);
       },
       [](const nlohmann::json& rows, Files& files) {
         files["report.md"] += keel::bench::reference_markdown(rows, files);
         files["reference.csv"] = keel::bench::reference_csv(rows);
       }}};
  std::vector<const Section*> ran;
  for (const Section& section : sections) {
    if (is_case_file(target) || !section.applies(target)) continue;
    const auto t0 = std::chrono::steady_clock::now();
    results[section.key] = section.run();
    results["total_time_s"] =
        results["total_time_s"].get<double>() +
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ran.push_back(&section);
  }
  Files files = keel::bench::bench_report_files(results);
  for (const Section* section : ran) section->report(results[section->key], files);
  keel::studies::write_files_atomically(dir, files);
  std::size_t ok = 0;
  for (const nlohmann::json& r : results["records"]) ok += keel::bench::is_success(r);
  // The threads that ran: --jobs, or fewer when fewer entries were left to solve.
  const std::size_t solved =
      results["records"].size() - results["resumed_entries"].get<std::size_t>();
  const std::size_t threads =
      std::min<std::size_t>(static_cast<std::size_t>(jobs), std::max<std::size_t>(solved, 1));
  std::cout << "bench " << o.suite << ": " << results["records"].size() << " entries, " << ok
            << " converged and validated, " << std::fixed << std::setprecision(1)
            << results["total_time_s"].get<double>() << " s on " << threads << " thread"
            << (threads == 1 ? "" : "s");
  if (mpi.size() > 1) std::cout << " x " << mpi.size() << " MPI ranks";
  std::cout << "\nreport: " << (dir / "report.md").string() << "\n";
  return 0;
}

int run_quadrotor(double t_end, double max_omega, const std::string& out_dir, bool json_stdout) {
  const std::filesystem::path dir = report_dir(out_dir, "quadrotor-simulate");
  const auto files = keel::studies::quadrotor_simulation_report(t_end, max_omega);
  keel::studies::write_files_atomically(dir, files);
  if (json_stdout) {
    std::cout << files.at("report.json");
    return 0;
  }
  std::cout << files.at("report.md").substr(0, files.at("report.md").find("Closed-loop"))
            << "report: " << (dir / "report.md").string() << "\n";
  return 0;
}

// The part of a markdown report from the line starting with `heading` to the next "## " line.
std::string markdown_section(const std::string& md, const std::string& heading) {
  const std::size_t a = md.find("\n" + heading);
  if (a == std::string::npos) return "";
  const std::size_t b = md.find("\n## ", a + 1);
  return md.substr(a + 1, b == std::string::npos ? std::string::npos : b - a);
}

int run_envelope(const keel::studies::QuadrotorEnvelopeReportOptions& o, const std::string& out_dir,
                 bool json_stdout) {
  const std::filesystem::path dir = report_dir(out_dir, "quadrotor-envelope");
  const auto files = keel::studies::quadrotor_envelope_report(o);
  keel::studies::write_files_atomically(dir, files);
  if (json_stdout) {
    std::cout << files.at("envelope.json");
    return 0;
  }
  std::cout << markdown_section(files.at("envelope.md"), "## Comparison")
            << "report: " << (dir / "envelope.md").string() << "\n";
  return 0;
}

int run_quadrotor_realize(double h, int random_starts, const std::string& out_dir,
                          bool json_stdout) {
  if (!starts_ok(random_starts)) return 2;
  if (!(h >= 0.0) || !std::isfinite(h)) {
    std::cerr << "keel: --h: " << h << ", expected a sample time >= 0 s\n";
    return 2;
  }
  keel::studies::QuadrotorRealizeOptions o;
  o.sample_time = h;
  o.discrete_search = h > 0.0;
  o.random_starts = random_starts;
  const std::filesystem::path dir = report_dir(out_dir, "quadrotor-realize");
  const auto files = keel::studies::quadrotor_realization_report(o);
  keel::studies::write_files_atomically(dir, files);
  if (json_stdout) {
    std::cout << files.at("table.json");
    return 0;
  }
  std::cout << files.at("report.md") << "report: " << (dir / "report.md").string() << "\n";
  return 0;
}

// "10,12,16" -> {10, 12, 16}; a bad entry is a one-line InvalidArgument naming `option`.
std::vector<int> parse_int_list(const std::string& csv, const std::string& option, int lo, int hi) {
  std::vector<int> out;
  std::string item;
  for (char c : csv + ",") {
    if (c != ',') {
      item += c;
      continue;
    }
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || v < lo || v > hi) {
      throw keel::InvalidArgument(option + ": '" + item + "' is not an integer in [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    out.push_back(v);
    item.clear();
  }
  return out;
}

int run_simulate(const std::string& case_name, double h, bool h_given,
                 const std::string& word_lengths, const std::string& mantissas,
                 const std::string& out_dir, bool json_stdout) {
  if (case_name != "uh60" && !is_case_file(case_name)) {
    std::cerr << "keel: simulate: unknown case '" << case_name
              << "', expected uh60 or a case file (FILE.json)\n";
    return 2;
  }
  keel::studies::ImplementationResponseOptions o;
  o.word_lengths = parse_int_list(word_lengths, "--word-lengths", 2, 32);
  o.mantissa_bits = parse_int_list(mantissas, "--mantissa-bits", 1, 52);
  std::optional<keel::CaseFile> c;
  if (is_case_file(case_name)) {
    c = load_case_file(case_name);
    h = case_sample_time(*c, h, h_given);
  }
  if (!(h > 0.0) || !std::isfinite(h)) {
    throw keel::InvalidArgument("--h: " + std::to_string(h) + ", expected a sample time > 0 s");
  }
  const std::filesystem::path dir = report_dir(out_dir, "simulate-" + (c ? c->name : case_name));
  std::map<std::string, std::string> files;
  if (c) {
    keel::studies::CaseResponsesLoop loop = keel::studies::case_responses_loop(*c, h);
    loop.options.word_lengths = o.word_lengths;
    loop.options.mantissa_bits = o.mantissa_bits;
    files = keel::studies::implementation_responses_report(loop.plant, loop.forms, loop.options);
  } else {
    keel::studies::check_response_runs(o, h, true);  // before the min-Psi search
    files = keel::studies::implementation_responses_report(
        keel::models::uh60_plant(), keel::studies::uh60_implementation_forms(h), o);
  }
  write_report_files(dir, files, "responses.md", "responses.json", json_stdout);
  return 0;
}

int run_finite_precision(const std::string& case_name, double h, bool h_given,
                         const std::string& solver, const std::string& out_dir, bool json_stdout) {
  nlohmann::json report;
  std::filesystem::path dir;
  if (is_case_file(case_name)) {
    const keel::CaseFile c = load_case_file(case_name);
    h = case_sample_time(c, h, h_given);
    dir = report_dir(out_dir, "finite-precision-" + c.name);
    report = keel::studies::case_finite_precision(c, h, solver);
  } else {
    const auto variant = parse_case(case_name);
    if (!variant) {
      std::cerr << "keel: finite-precision: unknown case '" << case_name
                << "', expected uh60, uh60-deg or a case file (FILE.json)\n";
      return 2;
    }
    dir = report_dir(out_dir, "finite-precision-" + case_name);
    report = keel::studies::uh60_finite_precision(*variant, h, solver);
  }
  write_report(dir, keel::studies::finite_precision_markdown(report), report, json_stdout);
  return 0;
}

// `keel nyquist` and `keel circle`: one report holds both analyses, of a built-in loop or a case
// file's (its continuous loop and the loop sampled at --h, or at the file's sample_time; a
// discrete file's loop alone).
int run_stability(const std::string& command, const std::string& case_name,
                  keel::studies::StabilityAnalysisOptions o, bool h_given,
                  const std::string& out_dir, bool json_stdout) {
  const bool builtin = case_name == "uh60" || case_name == "uh60-deg" || case_name == "quadrotor";
  if (!builtin && !is_case_file(case_name)) {
    std::cerr << "keel: " << command << ": unknown case '" << case_name
              << "', expected uh60, uh60-deg, quadrotor or a case file (FILE.json)\n";
    return 2;
  }
  const keel::studies::StabilityLoop loop = [&] {
    if (builtin) return keel::studies::builtin_stability_loop(case_name);
    const keel::CaseFile c = load_case_file(case_name);
    keel::studies::StabilityLoop l = keel::studies::case_stability_loop(c);
    o.sample_time = case_sample_time(c, o.sample_time, h_given);
    if (l.plant.is_discrete()) o.sample_time = 0.0;  // its own loop, at that sample time, alone
    return l;
  }();
  const std::filesystem::path dir = report_dir(out_dir, "stability-" + loop.name);
  const auto files = keel::studies::stability_analysis_report(loop, o);
  write_report_files(dir, files, "report.md", "analysis.json", json_stdout);
  return 0;
}

// `keel delay`: delay margins, the effect of d samples of delay, predictor compensation.
int run_delay(const std::string& case_name, keel::studies::DelayReportOptions o, bool h_given,
              const std::string& delays, const std::string& compensate, const std::string& out_dir,
              bool json_stdout) {
  if (case_name != "uh60" && !is_case_file(case_name)) {
    std::cerr << "keel: delay: unknown case '" << case_name
              << "', expected uh60 or a case file (FILE.json)\n";
    return 2;
  }
  if (delays != "auto") o.delays = parse_int_list(delays, "--delays", 0, 1000);
  if (compensate != "auto") o.compensate = parse_int_list(compensate, "--compensate", 0, 1000);
  std::filesystem::path dir;
  std::map<std::string, std::string> files;
  if (is_case_file(case_name)) {
    const keel::CaseFile c = load_case_file(case_name);
    o.sample_time = case_sample_time(c, o.sample_time, h_given);
    keel::studies::check_delay_options(o);  // before the min-Psi search
    dir = report_dir(out_dir, "delay-" + c.name);
    const keel::studies::DelayLoop loop =
        keel::studies::case_delay_loop(c, o.sample_time, o.solver);
    files = keel::studies::delay_report_files(loop, keel::studies::with_step_run_for(loop, o));
  } else {
    dir = report_dir(out_dir, "delay-" + case_name);
    files = keel::studies::delay_report_files(o);
  }
  write_report_files(dir, files, "report.md", "report.json", json_stdout);
  return 0;
}

int run_tune(const std::string& objective, const std::string& solvers_csv, int random_starts,
             double cost_margin, const std::string& out_dir, bool json_stdout, bool quiet) {
  if (!starts_ok(random_starts)) return 2;
  keel::LqrTuningOptions o;
  o.objective = keel::parse_lqr_tuning_objective(objective);
  o.random_starts = random_starts;
  o.cost_margin = cost_margin;
  const std::vector<std::string> solvers = parse_solver_list(solvers_csv);
  const std::filesystem::path dir = report_dir(out_dir, "quadrotor-tune-" + objective);
  const keel::LqrWeightTuning problem = keel::studies::quadrotor_lqr_tuning(o);
  const nlohmann::json report = keel::studies::lqr_tuning_report(
      "quadrotor hover", problem, solvers, [quiet](const std::string& line) {
        if (!quiet) std::cerr << "tune: " << line << "\n";
      });
  keel::studies::write_files_atomically(dir,
                                        {{"report.md", keel::studies::lqr_tuning_markdown(report)},
                                         {"runs.csv", keel::studies::lqr_tuning_csv(report)},
                                         {"report.json", report.dump(2) + "\n"}});
  if (json_stdout) {
    std::cout << report.dump(2) << "\n";
  } else if (report["best"].is_null()) {
    std::cout << "no accepted run: " << keel::studies::why_no_accepted_run(report) << "\n";
  } else {
    const nlohmann::json& b = report["best"];
    auto num = [](const nlohmann::json& v) {
      std::ostringstream os;
      os << std::setprecision(4) << v.get<double>();
      return os.str();
    };
    std::cout << "best: " << b["solver"].get<std::string>() << " from "
              << b["start"].get<std::string>() << ", improvement x" << num(b["improvement"])
              << " (Psi_total " << num(report["nominal"]["psi_total"]) << " -> "
              << num(b["design"]["psi_total"]) << ", r_R " << num(report["nominal"]["real_radius"])
              << " -> " << num(b["design"]["real_radius"]) << ", cost ratio "
              << num(b["design"]["cost_ratio"]) << ")\n";
  }
  std::cout << "report: " << (dir / "report.md").string() << "\n";
  return report["best"].is_null() ? 1 : 0;
}

// Largest closed loop (states) keel certify takes from a case file.
constexpr long kCertifyMaxOrder = 30;

// `keel certify CASE [--bits N] [--realization FILE]`: exact stability of the implemented loop.
int run_certify(const std::string& case_name, double h, bool h_given, int bits,
                const std::string& realization_file, const std::string& out_dir, bool json_stdout) {
  const auto load = [&]() -> keel::studies::CertifyCase {
    if (!is_case_file(case_name)) return keel::studies::builtin_certify_case(case_name);
    const keel::CaseFile f = load_case_file(case_name);
    if (!f.controller) throw keel::InvalidArgument(case_name + ": the case defines no controller");
    // Exact rational arithmetic grows steeply with the order (a 23-state loop takes about 5 s per
    // realization, a 43-state one over a minute): refuse rather than appear to hang.
    const long order = static_cast<long>(
        (f.sparse_plant ? f.sparse_plant->order() : f.plant.order()) + f.controller->order());
    if (order > kCertifyMaxOrder) {
      throw keel::InvalidArgument(
          case_name + ": plant: the closed loop has " + std::to_string(order) +
          " states; keel certify works in exact rational arithmetic and takes loops of at most " +
          std::to_string(kCertifyMaxOrder) + " states");
    }
    // A discrete case keeps its own sample time; a continuous one is discretized at --h with
    // the case's methods (the realization forms are those of the discretized controller).
    h = case_sample_time(f, h, h_given);
    const auto [plant, controller] = keel::case_models_at(f, h);
    return {f.name, plant, keel::studies::case_controller_forms(controller)};
  };
  keel::studies::CertifyCase c = load();
  if (!realization_file.empty()) {
    c.forms = {keel::studies::realization_form(c, realization_file)};
  }
  const std::filesystem::path dir = report_dir(out_dir, "certify-" + c.name);
  const nlohmann::json report = keel::studies::certify_report(c, h, bits);
  const std::string md = keel::studies::certify_markdown(report);
  write_report(dir, md, report, json_stdout);
  bool all_stable = true;
  for (const nlohmann::json& r : report["rows"])
    all_stable = all_stable && r["verdict"] == "stable";
  return all_stable ? 0 : 1;
}

// What every subcommand shares: the output folder (--out, on the top-level command) and the MPI
// ranks (one process unless started by mpirun).
struct Context {
  const keel::bench::BenchMpi& mpi;
  std::string out_dir = "out";
};

// A registered subcommand and what it runs once the command line is parsed into its options.
struct Command {
  CLI::App* app;
  std::function<int()> action;
};

// A CLI11 check that parses the option's value at once: the parser's InvalidArgument becomes the
// option's one-line error, "--NAME: what" (with the parser's own "drop" prefix left out).
CLI::Validator parsed_by(std::function<void(const std::string&)> parse, std::string drop = "") {
  return CLI::Validator(
      [parse = std::move(parse), drop = std::move(drop)](std::string& value) -> std::string {
        try {
          parse(value);
          return "";
        } catch (const keel::InvalidArgument& e) {
          std::string what = e.what();
          if (!drop.empty() && what.rfind(drop, 0) == 0) what = what.substr(drop.size());
          return what;
        }
      },
      "");
}

const CLI::Validator kSolverName = parsed_by([](const std::string& s) { keel::solver_info(s); });
const CLI::Validator kSolverList =
    parsed_by([](const std::string& s) { parse_solver_list(s); }, "--solvers: ");
const CLI::Validator kRealizationObjective = parsed_by(
    [](const std::string& s) {
      if (s == "pareto") return;
      try {
        keel::parse_realization_objective(s);
      } catch (const keel::InvalidArgument&) {
        throw keel::InvalidArgument(
            "objective: unknown '" + s +
            "', expected psi, rs, mix, l2, noise, weighted, delta-psi or pareto");
      }
    },
    "objective: ");
const CLI::Validator kTuningObjective =
    parsed_by([](const std::string& s) { keel::parse_lqr_tuning_objective(s); }, "objective: ");

Command add_uh60(CLI::App& app, const Context& ctx) {
  struct Args {
    std::string variant = "uh60";
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "overview",
      "UH-60 pitch-hold loop: plant poles, controller realizations, closed-loop poles "
      "(the default when no subcommand is given; also `keel uh60`)");
  sub->alias("uh60");
  sub->add_option("case", a->variant, "uh60 (radian-consistent, default) or uh60-deg")
      ->capture_default_str();
  sub->add_flag("--json", a->json, "print the JSON report on stdout instead of the summary");
  return {sub, [a, &ctx] { return run_uh60(a->variant, ctx.out_dir, a->json); }};
}

Command add_analyze(CLI::App& app, const Context& ctx) {
  struct Args {
    std::string case_name = "uh60";
    double h = 0.01;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "analyze", "fragility table of a built-in case or a case file: Psi_total, r_R, r_C per form");
  sub->add_option("case", a->case_name, "uh60, uh60-deg or a case file (FILE.json)")
      ->capture_default_str();
  CLI::Option* h = sub->add_option("--h", a->h,
                                   "sample time of the sampled loop beside the continuous one, s "
                                   "(a discrete case file: must equal its sample_time)")
                       ->capture_default_str();
  sub->add_flag("--json", a->json, "print the table as JSON on stdout");
  return {sub, [a, h, &ctx] {
            return run_analyze(a->case_name, a->h, h->count() > 0, ctx.out_dir, a->json);
          }};
}

Command add_realize(CLI::App& app, const Context& ctx) {
  struct Args {
    std::string case_name = "uh60", objective = "psi", solver = default_solver_name();
    int random_starts = 2, grid_steps = 4;
    double h = 0.0;
    bool json = false;
    CLI::Option* objective_option = nullptr;
    CLI::Option* solver_option = nullptr;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "realize", "search a realization of the controller: min Psi_total, max r_R, or a mix");
  sub->add_option("case", a->case_name, "uh60, uh60-deg or a case file (FILE.json)")
      ->capture_default_str();
  a->objective_option =
      sub->add_option("--objective", a->objective,
                      "psi, rs (max r_R), mix, l2 (L2 sensitivity), noise (roundoff noise gain), "
                      "weighted (their geometric mean), delta-psi (Psi of the delta-operator form; "
                      "derivative-free solvers) or pareto (the front of psi, l2, noise)")
          ->check(kRealizationObjective)
          ->capture_default_str();
  a->solver_option = sub->add_option("--solver", a->solver, "solver name (keel bench lists them)")
                         ->check(kSolverName)
                         ->capture_default_str();
  CLI::Option* starts =
      sub->add_option("--starts", a->random_starts, "seeded random starts besides the named ones")
          ->capture_default_str();
  CLI::Option* h =
      sub->add_option("--h", a->h, "sample time, s (0 = continuous loop; built-in cases)")
          ->capture_default_str();
  CLI::Option* grid =
      sub->add_option("--grid-steps", a->grid_steps,
                      "pareto: the weights' simplex grid has step 1/N (1..20; (N+1)(N+2)/2 "
                      "searches)")
          ->capture_default_str();
  sub->add_flag("--json", a->json, "print the JSON report on stdout");
  return {sub, [a, starts, h, grid, &ctx] {
            if (a->objective == "pareto") {
              return run_realize_pareto(a->case_name, a->solver, a->random_starts, a->grid_steps,
                                        a->h, h->count() > 0, ctx.out_dir, a->json);
            }
            refuse_if_given(grid, "to the objective " + a->objective + " (pareto only)");
            if (is_case_file(a->case_name)) {
              refuse_if_given(starts, "to a case file (its realize tasks' \"starts\" decide)");
              refuse_if_given(h, "to a case file (its sample_time is the loop's)");
              return run_realize_file(
                  a->case_name,
                  a->objective_option->count() ? std::optional(a->objective) : std::nullopt,
                  a->solver_option->count() ? std::optional(a->solver) : std::nullopt, ctx.out_dir,
                  a->json);
            }
            return run_realize(a->case_name, a->objective, a->solver, a->random_starts, a->h,
                               ctx.out_dir, a->json);
          }};
}

Command add_fwl(CLI::App& app, const Context& ctx) {
  struct Args {
    std::string case_name = "uh60";
    double h = 0.01;
    int word_length = 16;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "fwl",
      "finite-word-length table: every realization x structure (shift, delta, DFIIt, "
      "rho-DFIIt) with Psi_total, FWL bits, M_L2, noise gain, min stable W, MAEs, certificate");
  sub->add_option("case", a->case_name, "uh60, uh60-deg or a case file (FILE.json)")
      ->capture_default_str();
  CLI::Option* h = sub->add_option("--h", a->h, "sample time, s (a discrete case file has its own)")
                       ->capture_default_str();
  sub->add_option("--word-length", a->word_length,
                  "fixed-point word length of the checks and certified formats, bits")
      ->check(CLI::Range(2, 32))
      ->capture_default_str();
  sub->add_flag("--json", a->json, "print the table as JSON (fwl.json) on stdout");
  return {sub, [a, h, &ctx] {
            return run_fwl(a->case_name, a->h, h->count() > 0, a->word_length, ctx.out_dir,
                           a->json);
          }};
}

Command add_bench(CLI::App& app, const Context& ctx) {
  struct Args {
    std::string suite = "default", solvers = "all", sizes = "100,400,1000,4000,10000";
    int repetitions = 1, jobs = 1;
    unsigned seed = kDefaultBenchSeed;
    bool quiet = false, fresh = false;
    long dense_limit = 1000, nyquist_dense_limit = 400;
    std::vector<CLI::Option*> large_only;  // --dense-limit, --nyquist-dense-limit
    CLI::Option* sizes_option = nullptr;   // large and reference suites
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "bench",
      "every (case, problem, solver, start) of a suite or a case file; solver comparison report");
  sub->add_option("suite", a->suite,
                  "uh60, quadrotor, random, carex, large, reference (keel against SLICOT), default "
                  "(uh60 + quadrotor), all, or a case file")
      ->capture_default_str();
  sub->add_option("--jobs", a->jobs, "worker threads")->capture_default_str();
  CLI::Option* seed =
      sub->add_option("--seed", a->seed, "seed of the random suite")->capture_default_str();
  CLI::Option* repetitions = sub->add_option(
      "--repetitions", a->repetitions,
      "solves per entry, median time (default 1; carex: 5 per equation; large: 3 timed runs; "
      "reference: 3 per side and row)");
  sub->add_option("--solvers", a->solvers, "comma-separated solver names, or all")
      ->check(kSolverList)
      ->capture_default_str();
  a->sizes_option = sub->add_option(
      "--sizes", a->sizes,
      "comma-separated orders: large suite, plant states (default 100,400,1000,4000,10000); "
      "reference suite, the random equations and chain/heat loops (default 10,50,200,500,1000)");
  a->large_only = {
      sub->add_option("--dense-limit", a->dense_limit,
                      "large suite: the dense r_R runs up to this plant order")
          ->capture_default_str(),
      sub->add_option("--nyquist-dense-limit", a->nyquist_dense_limit,
                      "large suite: the dense Nyquist sweep runs up to this plant order")
          ->capture_default_str()};
  sub->add_flag("--quiet", a->quiet, "no progress bar on stderr");
  sub->add_flag(
      "--fresh", a->fresh,
      "ignore and clear the results cache beside the report folder, OUT/FOLDER.cache.jsonl "
      "(solve every entry)");
  return {sub, [a, seed, repetitions, &ctx] {
            if (a->suite != "random" && a->suite != "all") {
              refuse_if_given(seed, "to " + a->suite +
                                        " (only the random suite, alone or in all, is seeded; a "
                                        "case file's tasks have their own seed)");
            }
            const auto large_option_given =
                std::find_if(a->large_only.begin(), a->large_only.end(),
                             [](const CLI::Option* o) { return o->count() > 0; });
            const bool large = !is_case_file(a->suite) && keel::bench::suite_has_scaling(a->suite);
            const bool reference =
                !is_case_file(a->suite) && keel::bench::suite_has_reference(a->suite);
            if (large_option_given != a->large_only.end() && !large) {
              throw keel::InvalidArgument((*large_option_given)->get_name() +
                                          " applies to the large suite only");
            }
            if (a->sizes_option->count() > 0 && !large && !reference) {
              throw keel::InvalidArgument("--sizes applies to the large and reference suites only");
            }
            keel::bench::ScalingOptions scaling;
            keel::bench::ReferenceOptions reference_options;
            std::string sizes_csv = a->sizes;
            if (reference && a->sizes_option->count() > 0) {
              reference_options.sizes.clear();
              for (int n : parse_int_list(a->sizes, "--sizes", 1, 100000)) {
                reference_options.sizes.push_back(n);
              }
            } else if (reference) {
              sizes_csv.clear();
              for (Eigen::Index n : reference_options.sizes) {
                sizes_csv += (sizes_csv.empty() ? "" : ",") + std::to_string(n);
              }
            }
            // After the option checks (exit 2): a build without SLICOT fails with one line.
            if (reference && !keel::bench::slicot_built_in()) throw keel::bench::SlicotNotBuilt();
            if (large) {
              scaling.sizes.clear();
              for (int n : parse_int_list(a->sizes, "--sizes", 4, 1000000)) {
                scaling.sizes.push_back(n);
              }
            }
            if (a->dense_limit < 0) {
              throw keel::InvalidArgument("--dense-limit: " + std::to_string(a->dense_limit) +
                                          ", expected >= 0 states");
            }
            if (a->nyquist_dense_limit < 0) {
              throw keel::InvalidArgument(
                  "--nyquist-dense-limit: " + std::to_string(a->nyquist_dense_limit) +
                  ", expected >= 0 states");
            }
            scaling.dense_limit = a->dense_limit;
            scaling.nyquist_dense_limit = a->nyquist_dense_limit;
            return ::run_bench(
                ctx.mpi, a->suite,
                repetitions->count() > 0 ? std::optional(a->repetitions) : std::nullopt, a->solvers,
                a->jobs, a->seed, ctx.out_dir, a->quiet, a->fresh, scaling, reference_options,
                sizes_csv);
          }};
}

Command add_simulate(CLI::App& app, const Context& ctx) {
  struct Args {
    std::string case_name = "uh60", word_lengths = "10,12,16", mantissas = "8,12,16";
    double h = 0.01;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "implemented (quantized) realizations: open-loop chirp/random and closed-loop "
      "step errors per form and word length");
  sub->add_option("case", a->case_name, "uh60 or a case file (FILE.json)")->capture_default_str();
  CLI::Option* h =
      sub->add_option("--h", a->h, "sample time, s (a case file with a sample_time has its own)")
          ->capture_default_str();
  sub->add_option("--word-lengths", a->word_lengths, "fixed-point word lengths, bits")
      ->capture_default_str();
  sub->add_option("--mantissa-bits", a->mantissas, "floating-point mantissa bits")
      ->capture_default_str();
  sub->add_flag("--json", a->json, "print the JSON report (responses.json) on stdout");
  return {sub, [a, h, &ctx] {
            return run_simulate(a->case_name, a->h, h->count() > 0, a->word_lengths, a->mantissas,
                                ctx.out_dir, a->json);
          }};
}

Command add_finite_precision(CLI::App& app, const Context& ctx) {
  struct Args {
    std::string case_name = "uh60", solver = default_solver_name();
    double h = 0.01;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "finite-precision",
      "smallest stable fixed-point word length and float mantissa per realization");
  sub->add_option("case", a->case_name, "uh60, uh60-deg or a case file (FILE.json)")
      ->capture_default_str();
  CLI::Option* h = sub->add_option("--h", a->h, "sample time, s (a discrete case file has its own)")
                       ->capture_default_str();
  sub->add_option("--solver", a->solver, "solver of the min-Psi search")
      ->check(kSolverName)
      ->capture_default_str();
  sub->add_flag("--json", a->json, "print the JSON report on stdout");
  return {sub, [a, h, &ctx] {
            return run_finite_precision(a->case_name, a->h, h->count() > 0, a->solver, ctx.out_dir,
                                        a->json);
          }};
}

Command add_certify(CLI::App& app, const Context& ctx) {
  struct Args {
    std::string case_name = "uh60", realization;
    double h = 0.01;
    int bits = 0;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "certify",
      "exact stability of the implemented (quantized) loop: rational Jury / Routh test and a "
      "rigorous eigenvalue margin per realization");
  sub->add_option("case", a->case_name, "uh60, uh60-deg, quadrotor or a case file (FILE.json)")
      ->capture_default_str();
  CLI::Option* h =
      sub->add_option("--h", a->h, "sample time, s (0 = continuous loop, Routh-Hurwitz)")
          ->capture_default_str();
  sub->add_option("--bits", a->bits,
                  "fixed-point word length of the controller coefficients (0 = doubles)")
      ->capture_default_str();
  sub->add_option(
      "--realization", a->realization,
      "one realization to certify instead of the standard forms: {A,B,C,D,sample_time} JSON or "
      "a keel realize report.json");
  sub->add_flag("--json", a->json, "print the JSON report on stdout");
  return {sub, [a, h, &ctx] {
            return run_certify(a->case_name, a->h, h->count() > 0, a->bits, a->realization,
                               ctx.out_dir, a->json);
          }};
}

// `keel nyquist` and `keel circle`: one study (stability_analysis_report), two names.
std::vector<Command> add_stability(CLI::App& app, const Context& ctx) {
  struct Args {
    keel::studies::StabilityAnalysisOptions options;
    std::string case_name = "uh60";
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* nyquist = app.add_subcommand(
      "nyquist", "generalized Nyquist (encirclements vs closed-loop poles), margins, circle test");
  CLI::App* circle = app.add_subcommand(
      "circle", "circle criterion: largest certified sector, simulations inside/outside it");
  std::vector<Command> commands;
  for (CLI::App* sub : {nyquist, circle}) {
    sub->add_option("case", a->case_name, "uh60, uh60-deg, quadrotor or a case file (FILE.json)")
        ->capture_default_str();
    CLI::Option* h = sub->add_option("--h", a->options.sample_time,
                                     "sample time of the sampled loop, s (0 = continuous only; a "
                                     "case file with a sample_time has its own)")
                         ->capture_default_str();
    sub->add_option("--t-end", a->options.t_end, "length of the simulations, s")
        ->capture_default_str();
    sub->add_flag("--json", a->json, "print the JSON analysis on stdout");
    const std::string name = sub->get_name();
    commands.push_back({sub, [a, h, name, &ctx] {
                          return run_stability(name, a->case_name, a->options, h->count() > 0,
                                               ctx.out_dir, a->json);
                        }});
  }
  return commands;
}

Command add_delay(CLI::App& app, const Context& ctx) {
  struct Args {
    keel::studies::DelayReportOptions options;
    std::string case_name = "uh60", delays = "auto", compensate = "auto";
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "delay", "computational delay: margins, effect on poles/Psi/r_R, predictor compensation");
  sub->add_option("case", a->case_name, "uh60 or a case file (FILE.json, continuous models)")
      ->capture_default_str();
  CLI::Option* h = sub->add_option("--h", a->options.sample_time,
                                   "sample time, s (a case file with a sample_time has its own)")
                       ->capture_default_str();
  sub->add_option("--delays", a->delays,
                  "delays of the effect table, samples (auto: 0 .. integer margin + 1)")
      ->capture_default_str();
  sub->add_option("--compensate", a->compensate,
                  "delays to compensate, samples (auto: margin / 2 and margin + 1)")
      ->capture_default_str();
  sub->add_option("--solver", a->options.solver, "solver of the min-Psi searches")
      ->check(kSolverName)
      ->capture_default_str();
  sub->add_flag("--json", a->json, "print the JSON report on stdout");
  return {sub, [a, h, &ctx] {
            return run_delay(a->case_name, a->options, h->count() > 0, a->delays, a->compensate,
                             ctx.out_dir, a->json);
          }};
}

// `keel quadrotor simulate | envelope | realize | tune`.
std::vector<Command> add_quadrotor(CLI::App& app, const Context& ctx) {
  CLI::App* quadrotor = app.add_subcommand("quadrotor", "quadrotor attitude loop");
  quadrotor->require_subcommand(1);
  std::vector<Command> commands;

  CLI::App* simulate = quadrotor->add_subcommand(
      "simulate", "hover LQR from the seed's initial condition: CSV, PNG plots, report");
  struct SimulateArgs {
    double t_end = 10.0, max_omega = 0.0;
    bool json = false;
  };
  auto sim = std::make_shared<SimulateArgs>();
  simulate->add_option("--t-end", sim->t_end, "simulated time, s")->capture_default_str();
  simulate->add_option("--max-omega", sim->max_omega, "rotor speed limit, rad/s (0 = none)")
      ->capture_default_str();
  simulate->add_flag("--json", sim->json, "print report.json on stdout");
  commands.push_back({simulate, [sim, &ctx] {
                        return run_quadrotor(sim->t_end, sim->max_omega, ctx.out_dir, sim->json);
                      }});

  CLI::App* envelope = quadrotor->add_subcommand(
      "envelope", "one-state-at-a-time LQR envelope sweep, gain schedule, hover vs scheduled runs");
  auto env = std::make_shared<keel::studies::QuadrotorEnvelopeReportOptions>();
  envelope->add_option("--t-end", env->t_end, "simulated time per run, s")->capture_default_str();
  envelope
      ->add_option("--max-omega", env->max_omega,
                   "rotor speed limit of the clamped runs, rad/s (0 = no clamped runs)")
      ->capture_default_str();
  envelope
      ->add_option("--attitude", env->attitude,
                   "phi = theta = psi of the large initial condition, rad")
      ->capture_default_str();
  envelope->add_option("--rate", env->rate, "angular rates of the large initial condition, rad/s")
      ->capture_default_str();
  envelope->add_option("--points", env->points, "grid points per swept state (odd)")
      ->capture_default_str();
  auto env_json = std::make_shared<bool>(false);
  envelope->add_flag("--json", *env_json, "print envelope.json on stdout");
  commands.push_back(
      {envelope, [env, env_json, &ctx] { return run_envelope(*env, ctx.out_dir, *env_json); }});

  CLI::App* realize = quadrotor->add_subcommand(
      "realize", "realization table of the hover LQG controller: standard forms and optima");
  struct RealizeArgs {
    double h = 0.01;
    int starts = 0;
    bool json = false;
  };
  auto real = std::make_shared<RealizeArgs>();
  realize->add_option("--h", real->h, "sample time of the discrete columns, s (0 = none)")
      ->capture_default_str();
  realize->add_option("--starts", real->starts, "seeded random starts besides the named ones")
      ->capture_default_str();
  realize->add_flag("--json", real->json, "print table.json on stdout");
  commands.push_back({realize, [real, &ctx] {
                        return run_quadrotor_realize(real->h, real->starts, ctx.out_dir,
                                                     real->json);
                      }});

  struct TuneArgs {
    std::string objective = "psi", solvers = "all";
    int starts = 0;
    double cost_margin = 0.1;
    bool json = false, quiet = false;
  };
  auto t = std::make_shared<TuneArgs>();
  CLI::App* tune = quadrotor->add_subcommand(
      "tune", "LQR weight tuning at hover (min Psi or max r_R wrt K), every solver");
  tune->add_option("--objective", t->objective, "psi or rs (max r_R)")
      ->check(kTuningObjective)
      ->capture_default_str();
  tune->add_option("--solvers", t->solvers, "comma-separated solver names, or all")
      ->check(kSolverList)
      ->capture_default_str();
  tune->add_option("--starts", t->starts, "seeded random starts besides the nominal weights")
      ->capture_default_str();
  tune->add_option("--cost-margin", t->cost_margin,
                   "allowed cost increase over the nominal LQR from the seed state (fraction)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  tune->add_flag("--json", t->json, "print the JSON report on stdout");
  tune->add_flag("--quiet", t->quiet, "no progress lines on stderr");
  commands.push_back({tune, [t, &ctx] {
                        return run_tune(t->objective, t->solvers, t->starts, t->cost_margin,
                                        ctx.out_dir, t->json, t->quiet);
                      }});
  return commands;
}

}  // namespace

int keel::cli::run(int argc, char** argv) {
  const keel::bench::BenchMpi mpi(&argc, &argv);
  if (!mpi.startup_error().empty()) {
    std::cerr << mpi.startup_error() << std::endl;
    return 1;
  }
  if (mpi.launched_without_mpi()) {
    return mpi.fail("keel: started by an MPI launcher, but built without -DKEEL_WITH_MPI=ON", 2);
  }
  // One BLAS thread unless the user chose a count (OPENBLAS_NUM_THREADS): keel's dense matrices
  // are small, and with a second OpenBLAS thread on a loaded 2-core machine the order-200 CARE
  // took 15 times as long (docs/benchmarks.md, keel on each BLAS).
  if (std::getenv("OPENBLAS_NUM_THREADS") == nullptr) keel::set_blas_threads(1);
  Context ctx{mpi};
  CLI::App app{"keel: non-fragile controller synthesis"};
  app.require_subcommand(0, 1);
  app.fallthrough();  // `keel analyze uh60 --out DIR` as well as `keel --out DIR analyze uh60`
  app.add_option("--out", ctx.out_dir, "output folder for reports")->capture_default_str();
  app.set_version_flag("--version", keel::bench::version_string(),
                       "print the version, commit and build type and exit");

  // The order of registration is the order of `keel --help`.
  const Command uh60 = add_uh60(app, ctx);
  std::vector<Command> commands = {uh60,
                                   add_analyze(app, ctx),
                                   add_realize(app, ctx),
                                   add_fwl(app, ctx),
                                   add_bench(app, ctx),
                                   add_simulate(app, ctx),
                                   add_finite_precision(app, ctx),
                                   add_certify(app, ctx)};
  for (const Command& c : add_stability(app, ctx)) commands.push_back(c);
  commands.push_back(add_delay(app, ctx));
  for (const Command& c : add_quadrotor(app, ctx)) commands.push_back(c);

  // Subcommand help shows the options of the top-level command, which every subcommand takes.
  const std::string global =
      "Global options (before or after the subcommand): --out DIR (output folder for reports, "
      "default out), --version";
  for (const Command& c : commands) c.app->footer(global);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (mpi.rank() != 0) {  // the same arguments on every rank, usually: rank 0 prints
      return e.get_exit_code() == 0 ? 0 : mpi.fail("keel: " + std::string(e.what()), 2);
    }
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    // One line, as every other error: CLI11's message and where the usage is.
    return mpi.fail("keel: " + std::string(e.what()) + " (keel --help, or keel SUBCOMMAND --help)",
                    2);
  }
  try {
    const auto parsed = std::find_if(commands.begin(), commands.end(),
                                     [](const Command& c) { return c.app->parsed(); });
    if (mpi.size() > 1 && (parsed == commands.end() || parsed->app->get_name() != "bench")) {
      return mpi.fail("keel: only `keel bench` runs under mpirun with more than one process", 2);
    }
    return parsed == commands.end() ? uh60.action() : parsed->action();
  } catch (const keel::InvalidArgument& e) {
    return mpi.fail("keel: " + std::string(e.what()), 2);
  } catch (const std::exception& e) {
    return mpi.fail("keel: error: " + std::string(e.what()), 1);
  }
}
