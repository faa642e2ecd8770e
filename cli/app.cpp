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
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>

#include "base/error.hpp"
#include "benchmarks/bench_mpi.hpp"
#include "benchmarks/bench_report.hpp"
#include "benchmarks/bench_riccati.hpp"
#include "benchmarks/bench_scaling.hpp"
#include "benchmarks/bench_suite.hpp"
#include "problems/case_file.hpp"
#include "solvers/registry.hpp"
#include "studies/analyze.hpp"
#include "studies/case_run.hpp"
#include "studies/certify.hpp"
#include "studies/finite_precision.hpp"
#include "studies/implementation_responses.hpp"
#include "studies/quadrotor.hpp"
#include "studies/quadrotor_envelope.hpp"
#include "studies/quadrotor_realize.hpp"
#include "studies/realize.hpp"
#include "studies/report.hpp"
#include "studies/stability_analysis.hpp"
#include "studies/time_delay.hpp"
#include "studies/tune.hpp"

namespace {

// --starts: false (after the one-line error) for a negative count.
bool starts_ok(int random_starts) {
  if (random_starts >= 0) return true;
  std::cerr << "keel: --starts: " << random_starts << ", expected >= 0 random starts\n";
  return false;
}

int run_uh60(const std::string& variant_name, const std::string& out_dir, bool json_stdout) {
  keel::models::Uh60Variant variant;
  if (variant_name == "uh60") {
    variant = keel::models::Uh60Variant::RadianConsistent;
  } else if (variant_name == "uh60-deg") {
    variant = keel::models::Uh60Variant::Tabulated;
  } else {
    std::cerr << "keel: --variant: unknown case '" << variant_name
              << "', expected uh60 or uh60-deg\n";
    return 2;
  }
  const nlohmann::json overview = keel::studies::uh60_overview(variant);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / variant_name;
  keel::studies::write_files_atomically(
      dir, {{"report.md", keel::studies::uh60_overview_markdown(overview)},
            {"report.json", overview.dump(2) + "\n"}});
  if (json_stdout) {
    std::cout << overview.dump(2) << "\n";
  } else {
    std::cout << keel::studies::uh60_overview_text(overview);
    std::cout << "report: " << (dir / "report.md").string() << "\n";
  }
  return 0;
}

// Writes report.md and the JSON (as json_name) into dir atomically, then prints the JSON
// (--json) or the Markdown followed by the report's path.
void write_report(const std::filesystem::path& dir, const std::string& md, const nlohmann::json& j,
                  bool json_stdout, const std::string& json_name = "report.json") {
  keel::studies::write_files_atomically(dir, {{"report.md", md}, {json_name, j.dump(2) + "\n"}});
  if (json_stdout) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << md << "report: " << (dir / "report.md").string() << "\n";
  }
}

std::optional<keel::models::Uh60Variant> parse_case(const std::string& name) {
  if (name == "uh60") return keel::models::Uh60Variant::RadianConsistent;
  if (name == "uh60-deg") return keel::models::Uh60Variant::Tabulated;
  return std::nullopt;
}

// A case argument names a case file when it ends in ".json" or contains a '/'.
bool is_case_file(const std::string& name) {
  return name.find('/') != std::string::npos ||
         (name.size() > 5 && name.compare(name.size() - 5, 5, ".json") == 0);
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

// `keel analyze FILE`: the fragility table of the loop a case file defines.
int run_analyze_file(const std::string& path, const std::string& out_dir, bool json_stdout) {
  const keel::CaseFile c = load_case_file(path);  // CaseFileError: exit 2, nothing written
  const nlohmann::json a = keel::studies::analyze_case(c);
  const std::string md = keel::studies::analyze_case_markdown(a);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / ("analyze-" + c.name);
  write_report(dir, md, a, json_stdout, "table.json");
  return stability_exit_code(a["stability"]);
}

// `keel realize FILE`: the realize tasks of a case file; --objective / --solver, when given,
// replace the tasks' lists. With both given every realize task would be the same run, so only the
// first one (with its other options) is kept.
int run_realize_file(const std::string& path, const std::optional<std::string>& objective,
                     const std::optional<std::string>& solver, const std::string& out_dir,
                     bool json_stdout) {
  keel::CaseFile c = load_case_file(path);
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
  const nlohmann::json report = keel::studies::realize_case(
      c, [](const std::string& line) { std::cerr << "realize: " << line << "\n"; });
  const std::string text = keel::studies::realize_case_text(report);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / ("realize-" + c.name);
  keel::studies::write_files_atomically(
      dir, {{"report.md", "# keel realize " + path + "\n\n```\n" + text + "```\n"},
            {"report.json", report.dump(2) + "\n"}});
  if (json_stdout) {
    std::cout << report.dump(2) << "\n";
  } else {
    std::cout << text << "report: " << (dir / "report.md").string() << "\n";
  }
  bool any = false;
  for (const nlohmann::json& r : report["runs"]) any = any || !r["best"].is_null();
  if (!any) return 1;
  return stability_exit_code(report["stability"]);
}

int run_analyze(const std::string& case_name, double h, const std::string& out_dir,
                bool json_stdout) {
  if (is_case_file(case_name)) return run_analyze_file(case_name, out_dir, json_stdout);
  const auto variant = parse_case(case_name);
  if (!variant) {
    std::cerr << "keel: analyze: unknown case '" << case_name << "', expected uh60 or uh60-deg\n";
    return 2;
  }
  const nlohmann::json table = keel::studies::uh60_fragility_table(*variant, h);
  const std::string text = keel::studies::fragility_table_text(table);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / ("analyze-" + case_name);
  keel::studies::write_files_atomically(
      dir, {{"report.md", "# keel analyze " + case_name +
                              "\n\nFragility of each controller realization "
                              "(docs/fragility.md).\n\n```\n" +
                              text + "```\n"},
            {"table.json", table.dump(2) + "\n"}});
  if (json_stdout) {
    std::cout << table.dump(2) << "\n";
  } else {
    std::cout << text << "report: " << (dir / "report.md").string() << "\n";
  }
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
  const std::unique_ptr<keel::Solver> solver = keel::make_solver(solver_name);
  const keel::RealizationSearch search = keel::studies::uh60_realization_search(*variant, h, o);
  const keel::SolverOptions so =
      keel::studies::realization_solver_options(solver_name, search, 1e-10);
  const nlohmann::json report = keel::studies::realize(case_name, search, *solver, so);
  const std::string text = keel::studies::realize_text(report);
  const std::filesystem::path dir =
      std::filesystem::path(out_dir) / ("realize-" + case_name + "-" + objective);
  keel::studies::write_files_atomically(
      dir, {{"report.md", "# keel realize " + case_name + " --objective " + objective +
                              " --solver " + solver_name + "\n\n```\n" + text + "```\n"},
            {"report.json", report.dump(2) + "\n"}});
  if (json_stdout) {
    std::cout << report.dump(2) << "\n";
  } else {
    std::cout << text << "report: " << (dir / "report.md").string() << "\n";
  }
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

// `keel bench SUITE|FILE`: every (case, problem, solver, start) entry of a suite or a case file,
// on --jobs threads; the report (profiles, tables, plots, CSV/JSON) under out/bench-NAME. Each
// finished entry goes to out/bench-NAME.cache.jsonl at once, so an interrupted run resumes.
// Under mpirun the entries are shared among the ranks (benchmarks/bench_mpi.hpp): only rank 0
// touches the cache, prints and writes the report.
int run_bench(const keel::bench::BenchMpi& mpi, const std::string& target, int repetitions,
              const std::string& solvers_csv, int jobs, unsigned seed, const std::string& out_dir,
              bool quiet, bool fresh, const keel::bench::ScalingOptions& scaling_options,
              const std::string& sizes_csv) {
  if (jobs < 1) throw keel::InvalidArgument("--jobs: " + std::to_string(jobs) + ", expected >= 1");
  if (repetitions < 1) {
    throw keel::InvalidArgument("--repetitions: " + std::to_string(repetitions) +
                                ", expected >= 1");
  }
  std::vector<keel::bench::BenchCase> cases = is_case_file(target)
                                                  ? keel::bench::case_file_cases(target)
                                                  : keel::bench::suite_cases(target, seed);
  if (solvers_csv != "all") {
    const std::vector<std::string> keep = parse_solver_list(solvers_csv);
    for (keel::bench::BenchCase& c : cases) {
      for (keel::bench::BenchProblem& p : c.problems) {
        std::vector<std::string> kept;
        for (const std::string& s : p.solvers) {
          if (std::find(keep.begin(), keep.end(), s) != keep.end()) kept.push_back(s);
        }
        p.solvers = kept;
      }
    }
  }
  keel::bench::BenchRunOptions o;
  o.jobs = jobs;
  o.repetitions = repetitions;
  o.seed = seed;
  o.suite = is_case_file(target) ? cases.front().name : target;
  const bool root = mpi.rank() == 0;
  if (!quiet && root) o.progress = keel::bench::stderr_progress();
  const std::filesystem::path dir = std::filesystem::path(out_dir) / ("bench-" + o.suite);
  o.cache_path = (std::filesystem::path(out_dir) / ("bench-" + o.suite + ".cache.jsonl")).string();
  if (!root) o.cache_path.clear();
  if (fresh && root) std::filesystem::remove(o.cache_path);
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
  nlohmann::json riccati;
  if (!is_case_file(target) && keel::bench::suite_has_riccati(target)) {
    const auto t0 = std::chrono::steady_clock::now();
    riccati = keel::bench::riccati_benchmark(5);
    results["riccati"] = riccati;
    results["total_time_s"] =
        results["total_time_s"].get<double>() +
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  nlohmann::json scaling;
  if (!is_case_file(target) && keel::bench::suite_has_scaling(target)) {
    const auto t0 = std::chrono::steady_clock::now();
    if (!quiet) std::cerr << "bench: large suite, sizes " << sizes_csv << "\n";
    scaling = keel::bench::scaling_benchmark(scaling_options);
    results["scaling"] = scaling;
    results["total_time_s"] =
        results["total_time_s"].get<double>() +
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  auto files = keel::bench::bench_report_files(results);
  if (!riccati.is_null()) {
    files["report.md"] += keel::bench::riccati_markdown(riccati);
    files["riccati.csv"] = keel::bench::riccati_csv(riccati);
  }
  if (!scaling.is_null()) files["report.md"] += keel::bench::scaling_markdown(scaling, files);
  keel::studies::write_files_atomically(dir, files);
  std::size_t ok = 0;
  for (const nlohmann::json& r : results["records"]) ok += keel::bench::is_success(r);
  std::cout << "bench " << o.suite << ": " << results["records"].size() << " entries, " << ok
            << " converged and validated, " << std::fixed << std::setprecision(1)
            << results["total_time_s"].get<double>() << " s on " << jobs << " thread"
            << (jobs == 1 ? "" : "s");
  if (mpi.size() > 1) std::cout << " x " << mpi.size() << " MPI ranks";
  std::cout << "\nreport: " << (dir / "report.md").string() << "\n";
  return 0;
}

int run_quadrotor(double t_end, double max_omega, const std::string& out_dir) {
  const auto files = keel::studies::quadrotor_simulation_report(t_end, max_omega);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / "quadrotor-simulate";
  keel::studies::write_files_atomically(dir, files);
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

int run_envelope(const keel::studies::QuadrotorEnvelopeReportOptions& o,
                 const std::string& out_dir) {
  const auto files = keel::studies::quadrotor_envelope_report(o);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / "quadrotor-envelope";
  keel::studies::write_files_atomically(dir, files);
  std::cout << markdown_section(files.at("envelope.md"), "## Comparison")
            << "report: " << (dir / "envelope.md").string() << "\n";
  return 0;
}

int run_quadrotor_realize(double h, int random_starts, const std::string& out_dir) {
  if (!starts_ok(random_starts)) return 2;
  if (!(h >= 0.0) || !std::isfinite(h)) {
    std::cerr << "keel: --h: " << h << ", expected a sample time >= 0 s\n";
    return 2;
  }
  keel::studies::QuadrotorRealizeOptions o;
  o.sample_time = h;
  o.discrete_search = h > 0.0;
  o.random_starts = random_starts;
  const auto files = keel::studies::quadrotor_realization_report(o);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / "quadrotor-realize";
  keel::studies::write_files_atomically(dir, files);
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

int run_simulate(const std::string& case_name, double h, const std::string& word_lengths,
                 const std::string& mantissas, const std::string& out_dir) {
  if (case_name != "uh60") {
    std::cerr << "keel: simulate: unknown case '" << case_name << "', expected uh60\n";
    return 2;
  }
  if (!(h > 0.0) || !std::isfinite(h)) {
    std::cerr << "keel: --h: " << h << ", expected a sample time > 0 s\n";
    return 2;
  }
  keel::studies::ImplementationResponseOptions o;
  o.word_lengths = parse_int_list(word_lengths, "--word-lengths", 2, 32);
  o.mantissa_bits = parse_int_list(mantissas, "--mantissa-bits", 1, 52);
  const auto forms = keel::studies::uh60_implementation_forms(h);
  const auto files =
      keel::studies::implementation_responses_report(keel::models::uh60_plant(), forms, o);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / ("simulate-" + case_name);
  keel::studies::write_files_atomically(dir, files);
  const std::string& md = files.at("responses.md");
  std::cout << md.substr(0, md.find("\n![")) << "\nreport: " << (dir / "responses.md").string()
            << "\n";
  return 0;
}

int run_finite_precision(const std::string& case_name, double h, const std::string& solver,
                         const std::string& out_dir, bool json_stdout) {
  const auto variant = parse_case(case_name);
  if (!variant) {
    std::cerr << "keel: finite-precision: unknown case '" << case_name
              << "', expected uh60 or uh60-deg\n";
    return 2;
  }
  keel::solver_info(solver);  // an unknown name fails here, before any work
  const nlohmann::json report = keel::studies::uh60_finite_precision(*variant, h, solver);
  const std::string md = keel::studies::uh60_finite_precision_markdown(report);
  const std::filesystem::path dir =
      std::filesystem::path(out_dir) / ("finite-precision-" + case_name);
  write_report(dir, md, report, json_stdout);
  return 0;
}

// `keel nyquist` and `keel circle`: one report holds both analyses.
int run_stability(const keel::studies::StabilityAnalysisOptions& o, const std::string& out_dir) {
  const auto files = keel::studies::stability_analysis_report(o);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / ("stability-" + o.case_name);
  keel::studies::write_files_atomically(dir, files);
  const std::string& md = files.at("report.md");
  std::cout << md.substr(0, md.find("\n![")) << "\nreport: " << (dir / "report.md").string()
            << "\n";
  return 0;
}

// `keel delay`: delay margins, the effect of d samples of delay, predictor compensation.
int run_delay(const std::string& case_name, keel::studies::DelayReportOptions o,
              const std::string& delays, const std::string& compensate,
              const std::string& out_dir) {
  if (case_name != "uh60") {
    std::cerr << "keel: delay: unknown case '" << case_name << "', expected uh60\n";
    return 2;
  }
  if (delays != "auto") o.delays = parse_int_list(delays, "--delays", 0, 1000);
  if (compensate != "auto") o.compensate = parse_int_list(compensate, "--compensate", 0, 1000);
  const auto files = keel::studies::delay_report_files(o);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / ("delay-" + case_name);
  keel::studies::write_files_atomically(dir, files);
  const std::string& md = files.at("report.md");
  std::cout << md.substr(0, md.find("\n![")) << "\nreport: " << (dir / "report.md").string()
            << "\n";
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
  const keel::LqrWeightTuning problem = keel::studies::quadrotor_lqr_tuning(o);
  const nlohmann::json report = keel::studies::lqr_tuning_report(
      "quadrotor hover", problem, solvers, [quiet](const std::string& line) {
        if (!quiet) std::cerr << "tune: " << line << "\n";
      });
  const std::filesystem::path dir =
      std::filesystem::path(out_dir) / ("quadrotor-tune-" + objective);
  keel::studies::write_files_atomically(dir,
                                        {{"report.md", keel::studies::lqr_tuning_markdown(report)},
                                         {"runs.csv", keel::studies::lqr_tuning_csv(report)},
                                         {"report.json", report.dump(2) + "\n"}});
  if (json_stdout) {
    std::cout << report.dump(2) << "\n";
  } else if (report["best"].is_null()) {
    std::cout << "no accepted run\n";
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
int run_certify(const std::string& case_name, double h, int bits,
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
    if (f.sample_time > 0.0) h = f.sample_time;
    const auto [plant, controller] = keel::case_models_at(f, h);
    return {f.name, plant, keel::studies::case_controller_forms(controller)};
  };
  keel::studies::CertifyCase c = load();
  if (!realization_file.empty()) {
    c.forms = {
        {"file " + realization_file, keel::studies::read_realization_file(realization_file), 0.0}};
  }
  const nlohmann::json report = keel::studies::certify_report(c, h, bits);
  const std::string md = keel::studies::certify_markdown(report);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / ("certify-" + c.name);
  write_report(dir, md, report, json_stdout);
  bool all_stable = true;
  for (const nlohmann::json& r : report["rows"])
    all_stable = all_stable && r["verdict"] == "stable";
  return all_stable ? 0 : 1;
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
  CLI::App app{"keel: non-fragile controller synthesis"};
  app.require_subcommand(0, 1);
  app.fallthrough();  // `keel analyze uh60 --out DIR` as well as `keel --out DIR analyze uh60`
  std::string out_dir = "out";
  std::string variant = "uh60";
  bool json_stdout = false;
  app.add_option("--out", out_dir, "output folder for reports")->capture_default_str();

  CLI::App* uh60 = app.add_subcommand(
      "uh60",
      "UH-60 pitch-hold loop: plant poles, controller realizations, closed-loop poles "
      "(the default when no subcommand is given)");
  uh60->add_option("--variant", variant, "uh60 (radian-consistent, default) or uh60-deg")
      ->capture_default_str();
  uh60->add_flag("--json", json_stdout, "print the JSON report on stdout instead of the summary");

  CLI::App* analyze = app.add_subcommand(
      "analyze", "fragility table of a built-in case or a case file: Psi_total, r_R, r_C per form");
  std::string analyze_case = "uh60";
  double sample_time = 0.01;
  bool analyze_json = false;
  analyze->add_option("case", analyze_case, "uh60, uh60-deg or a case file (FILE.json)")
      ->capture_default_str();
  analyze->add_option("--h", sample_time, "sample time of the discrete loop, s")
      ->capture_default_str();
  analyze->add_flag("--json", analyze_json, "print the table as JSON on stdout");

  CLI::App* realize = app.add_subcommand(
      "realize", "search a realization of the controller: min Psi_total, max r_R, or a mix");
  std::string realize_case = "uh60", objective = "psi", solver = "nlopt:lbfgs";
  int random_starts = 2;
  double realize_h = 0.0;
  bool realize_json = false;
  realize->add_option("case", realize_case, "uh60, uh60-deg or a case file (FILE.json)")
      ->capture_default_str();
  CLI::Option* objective_option =
      realize->add_option("--objective", objective, "psi, rs (max r_R) or mix")
          ->capture_default_str();
  CLI::Option* solver_option =
      realize->add_option("--solver", solver, "solver name (keel bench lists them)")
          ->capture_default_str();
  realize->add_option("--starts", random_starts, "seeded random starts besides the named ones")
      ->capture_default_str();
  realize->add_option("--h", realize_h, "sample time, s (0 = continuous loop)")
      ->capture_default_str();
  realize->add_flag("--json", realize_json, "print the JSON report on stdout");

  CLI::App* bench = app.add_subcommand(
      "bench",
      "every (case, problem, solver, start) of a suite or a case file; solver comparison report");
  std::string bench_case = "default", bench_solvers = "all";
  int repetitions = 1, jobs = 1;
  unsigned bench_seed = 1;
  bool quiet = false, fresh = false;
  bench
      ->add_option(
          "suite", bench_case,
          "uh60, quadrotor, random, carex, large, default (uh60 + quadrotor), all, or a case "
          "file")
      ->capture_default_str();
  bench->add_option("--jobs", jobs, "worker threads")->capture_default_str();
  bench->add_option("--seed", bench_seed, "seed of the random suite")->capture_default_str();
  bench->add_option("--repetitions", repetitions, "solves per entry (median time)")
      ->capture_default_str();
  bench->add_option("--solvers", bench_solvers, "comma-separated solver names, or all")
      ->capture_default_str();
  std::string bench_sizes = "100,400,1000,4000,10000";
  long dense_limit = 1000, nyquist_dense_limit = 400;
  CLI::Option* sizes_option =
      bench->add_option("--sizes", bench_sizes, "large suite: plant orders, comma-separated")
          ->capture_default_str();
  CLI::Option* dense_limit_option =
      bench
          ->add_option("--dense-limit", dense_limit,
                       "large suite: the dense r_R runs up to this plant order")
          ->capture_default_str();
  CLI::Option* nyquist_dense_option =
      bench
          ->add_option("--nyquist-dense-limit", nyquist_dense_limit,
                       "large suite: the dense Nyquist sweep runs up to this plant order")
          ->capture_default_str();
  bench->add_flag("--quiet", quiet, "no progress bar on stderr");
  bench->add_flag(
      "--fresh", fresh,
      "ignore and clear the results cache OUT/bench-NAME.cache.jsonl (solve every entry)");

  CLI::App* simulate_fp = app.add_subcommand(
      "simulate",
      "implemented (quantized) realizations: open-loop chirp/random and closed-loop "
      "step errors per form and word length");
  std::string simulate_case = "uh60", word_lengths = "10,12,16", mantissas = "8,12,16";
  double simulate_h = 0.01;
  simulate_fp->add_option("case", simulate_case, "uh60")->capture_default_str();
  simulate_fp->add_option("--h", simulate_h, "sample time, s")->capture_default_str();
  simulate_fp->add_option("--word-lengths", word_lengths, "fixed-point word lengths, bits")
      ->capture_default_str();
  simulate_fp->add_option("--mantissa-bits", mantissas, "floating-point mantissa bits")
      ->capture_default_str();

  CLI::App* finite = app.add_subcommand(
      "finite-precision",
      "smallest stable fixed-point word length and float mantissa per realization");
  std::string finite_case = "uh60", finite_solver = "nlopt:lbfgs";
  double finite_h = 0.01;
  bool finite_json = false;
  finite->add_option("case", finite_case, "uh60 or uh60-deg")->capture_default_str();
  finite->add_option("--h", finite_h, "sample time, s")->capture_default_str();
  finite->add_option("--solver", finite_solver, "solver of the min-Psi search")
      ->capture_default_str();
  finite->add_flag("--json", finite_json, "print the JSON report on stdout");

  CLI::App* certify = app.add_subcommand(
      "certify",
      "exact stability of the implemented (quantized) loop: rational Jury / Routh test and a "
      "rigorous eigenvalue margin per realization");
  std::string certify_case = "uh60", certify_realization;
  double certify_h = 0.01;
  int certify_bits = 0;
  bool certify_json = false;
  certify->add_option("case", certify_case, "uh60, uh60-deg, quadrotor or a case file (FILE.json)")
      ->capture_default_str();
  certify->add_option("--h", certify_h, "sample time, s (0 = continuous loop, Routh-Hurwitz)")
      ->capture_default_str();
  certify
      ->add_option("--bits", certify_bits,
                   "fixed-point word length of the controller coefficients (0 = doubles)")
      ->capture_default_str();
  certify->add_option(
      "--realization", certify_realization,
      "one realization to certify instead of the standard forms: {A,B,C,D,sample_time} JSON or "
      "a keel realize report.json");
  certify->add_flag("--json", certify_json, "print the JSON report on stdout");

  keel::studies::StabilityAnalysisOptions stability_options;
  CLI::App* nyquist = app.add_subcommand(
      "nyquist", "generalized Nyquist (encirclements vs closed-loop poles), margins, circle test");
  CLI::App* circle = app.add_subcommand(
      "circle", "circle criterion: largest certified sector, simulations inside/outside it");
  for (CLI::App* sub : {nyquist, circle}) {
    sub->add_option("case", stability_options.case_name, "uh60, uh60-deg or quadrotor")
        ->capture_default_str();
    sub->add_option("--h", stability_options.sample_time,
                    "sample time of the sampled loop, s (0 = continuous only)")
        ->capture_default_str();
    sub->add_option("--t-end", stability_options.t_end, "length of the simulations, s")
        ->capture_default_str();
  }

  CLI::App* delay = app.add_subcommand(
      "delay", "computational delay: margins, effect on poles/Psi/r_R, predictor compensation");
  keel::studies::DelayReportOptions delay_options;
  std::string delay_case = "uh60", delay_list = "auto", compensate_list = "auto";
  delay->add_option("case", delay_case, "uh60")->capture_default_str();
  delay->add_option("--h", delay_options.sample_time, "sample time, s")->capture_default_str();
  delay
      ->add_option("--delays", delay_list,
                   "delays of the effect table, samples (auto: 0 .. integer margin + 1)")
      ->capture_default_str();
  delay
      ->add_option("--compensate", compensate_list,
                   "delays to compensate, samples (auto: margin / 2 and margin + 1)")
      ->capture_default_str();
  delay->add_option("--solver", delay_options.solver, "solver of the min-Psi searches")
      ->capture_default_str();

  CLI::App* quadrotor = app.add_subcommand("quadrotor", "quadrotor attitude loop");
  quadrotor->require_subcommand(1);
  CLI::App* simulate = quadrotor->add_subcommand(
      "simulate", "hover LQR from the seed's initial condition: CSV, PNG plots, report");
  double t_end = 10.0, max_omega = 0.0;
  simulate->add_option("--t-end", t_end, "simulated time, s")->capture_default_str();
  simulate->add_option("--max-omega", max_omega, "rotor speed limit, rad/s (0 = none)")
      ->capture_default_str();

  CLI::App* envelope = quadrotor->add_subcommand(
      "envelope", "one-state-at-a-time LQR envelope sweep, gain schedule, hover vs scheduled runs");
  keel::studies::QuadrotorEnvelopeReportOptions envelope_options;
  envelope->add_option("--t-end", envelope_options.t_end, "simulated time per run, s")
      ->capture_default_str();
  envelope
      ->add_option("--max-omega", envelope_options.max_omega,
                   "rotor speed limit of the clamped runs, rad/s (0 = no clamped runs)")
      ->capture_default_str();
  envelope
      ->add_option("--attitude", envelope_options.attitude,
                   "phi = theta = psi of the large initial condition, rad")
      ->capture_default_str();
  envelope
      ->add_option("--rate", envelope_options.rate,
                   "angular rates of the large initial condition, rad/s")
      ->capture_default_str();
  envelope->add_option("--points", envelope_options.points, "grid points per swept state (odd)")
      ->capture_default_str();

  CLI::App* quad_realize = quadrotor->add_subcommand(
      "realize", "realization table of the hover LQG controller: standard forms and optima");
  double quad_h = 0.01;
  int quad_starts = 0;
  quad_realize->add_option("--h", quad_h, "sample time of the discrete columns, s (0 = none)")
      ->capture_default_str();
  quad_realize->add_option("--starts", quad_starts, "seeded random starts besides the named ones")
      ->capture_default_str();

  CLI::App* tune = quadrotor->add_subcommand(
      "tune", "LQR weight tuning at hover (min Psi or max r_R wrt K), every solver");
  std::string tune_objective = "psi", tune_solvers = "all";
  int tune_starts = 0;
  double cost_margin = 0.1;
  bool tune_json = false, tune_quiet = false;
  tune->add_option("--objective", tune_objective, "psi or rs (max r_R)")->capture_default_str();
  tune->add_option("--solvers", tune_solvers, "comma-separated solver names, or all")
      ->capture_default_str();
  tune->add_option("--starts", tune_starts, "seeded random starts besides the nominal weights")
      ->capture_default_str();
  tune->add_option("--cost-margin", cost_margin,
                   "allowed cost increase over the nominal LQR from the seed state (fraction)")
      ->capture_default_str();
  tune->add_flag("--json", tune_json, "print the JSON report on stdout");
  tune->add_flag("--quiet", tune_quiet, "no progress lines on stderr");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (mpi.rank() != 0) {  // the same arguments on every rank, usually: rank 0 prints
      return e.get_exit_code() == 0 ? 0 : mpi.fail("keel: " + std::string(e.what()), 2);
    }
    const int rc = app.exit(e);  // prints help, or the one-line parse error
    return rc == 0 ? 0 : mpi.fail("", 2);
  }
  try {
    if (mpi.size() > 1 && !bench->parsed()) {
      return mpi.fail("keel: only `keel bench` runs under mpirun with more than one process", 2);
    }
    if (analyze->parsed()) return run_analyze(analyze_case, sample_time, out_dir, analyze_json);
    if (realize->parsed() && is_case_file(realize_case)) {
      return run_realize_file(
          realize_case,
          objective_option->count() ? std::optional<std::string>(objective) : std::nullopt,
          solver_option->count() ? std::optional<std::string>(solver) : std::nullopt, out_dir,
          realize_json);
    }
    if (realize->parsed()) {
      return run_realize(realize_case, objective, solver, random_starts, realize_h, out_dir,
                         realize_json);
    }
    if (bench->parsed()) {
      keel::bench::ScalingOptions scaling;
      if (sizes_option->count() || dense_limit_option->count() || nyquist_dense_option->count()) {
        if (is_case_file(bench_case) || !keel::bench::suite_has_scaling(bench_case)) {
          throw keel::InvalidArgument(
              "--sizes, --dense-limit and --nyquist-dense-limit apply to the large suite only");
        }
      }
      scaling.sizes.clear();
      for (int n : parse_int_list(bench_sizes, "--sizes", 4, 1000000)) scaling.sizes.push_back(n);
      if (dense_limit < 0) {
        throw keel::InvalidArgument("--dense-limit: " + std::to_string(dense_limit) +
                                    ", expected >= 0 states");
      }
      if (nyquist_dense_limit < 0) {
        throw keel::InvalidArgument("--nyquist-dense-limit: " +
                                    std::to_string(nyquist_dense_limit) + ", expected >= 0 states");
      }
      scaling.dense_limit = dense_limit;
      scaling.nyquist_dense_limit = nyquist_dense_limit;
      return ::run_bench(mpi, bench_case, repetitions, bench_solvers, jobs, bench_seed, out_dir,
                         quiet, fresh, scaling, bench_sizes);
    }
    if (certify->parsed()) {
      return run_certify(certify_case, certify_h, certify_bits, certify_realization, out_dir,
                         certify_json);
    }
    if (simulate->parsed()) return run_quadrotor(t_end, max_omega, out_dir);
    if (nyquist->parsed() || circle->parsed()) return run_stability(stability_options, out_dir);
    if (delay->parsed()) {
      return run_delay(delay_case, delay_options, delay_list, compensate_list, out_dir);
    }
    if (finite->parsed()) {
      return run_finite_precision(finite_case, finite_h, finite_solver, out_dir, finite_json);
    }
    if (simulate_fp->parsed()) {
      return run_simulate(simulate_case, simulate_h, word_lengths, mantissas, out_dir);
    }
    if (envelope->parsed()) return run_envelope(envelope_options, out_dir);
    if (quad_realize->parsed()) return run_quadrotor_realize(quad_h, quad_starts, out_dir);
    if (tune->parsed()) {
      return run_tune(tune_objective, tune_solvers, tune_starts, cost_margin, out_dir, tune_json,
                      tune_quiet);
    }
    return run_uh60(variant, out_dir, json_stdout);
  } catch (const keel::InvalidArgument& e) {
    return mpi.fail("keel: " + std::string(e.what()), 2);
  } catch (const std::exception& e) {
    return mpi.fail("keel: error: " + std::string(e.what()), 1);
  }
}
