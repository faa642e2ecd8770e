#include "benchmarks/bench_suite.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>
#include <unordered_map>
#include <variant>

#include "base/error.hpp"
#include "base/hash.hpp"
#include "base/interrupt.hpp"
#include "benchmarks/bench_limits.hpp"
#include "benchmarks/embedded_data.hpp"
#include "models/quadrotor.hpp"
#include "models/quadrotor_control.hpp"
#include "models/random_loops.hpp"
#include "models/uh60.hpp"
#include "problems/case_file.hpp"
#include "problems/input_file.hpp"
#include "solvers/multistart.hpp"
#include "solvers/registry.hpp"
#include "studies/bounds.hpp"
#include "studies/case_run.hpp"
#include "studies/json_util.hpp"
#include "studies/quadrotor_realize.hpp"
#include "studies/realize.hpp"
#include "studies/report.hpp"
#include "studies/tune.hpp"
#include "synthesis/blas_runtime.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/stability_radius.hpp"

#ifndef KEEL_GIT_COMMIT
#define KEEL_GIT_COMMIT "unknown"
#endif
#ifndef KEEL_BUILD_TYPE
#define KEEL_BUILD_TYPE "unknown"
#endif
#ifndef KEEL_VERSION
#define KEEL_VERSION "unknown"
#endif

namespace keel::bench {

using json = nlohmann::json;
using Eigen::MatrixXd;

namespace {

// Every registered solver that needs no finite box (global methods are left out of the suites:
// their budgets, not their answers, decide the comparison).
std::vector<std::string> local_solvers() {
  std::vector<std::string> out;
  for (const std::string& name : solver_names()) {
    if (!solver_info(name).requirements.global) out.push_back(name);
  }
  return out;
}

// The suites' solver lists name the built-in backends; a build without one of them runs the rest.
std::vector<std::string> radius_solvers() {
  return registered_solvers(
      {"ipopt", "nlopt:slsqp", "nlopt:mma", "nlopt:ccsaq", "nlopt:bobyqa", "nlopt:cobyla"});
}

BenchCase uh60_case() {
  const CaseFile f = builtin_case("uh60");
  BenchCase c("uh60", "uh60", f.plant, *f.controller);
  c.search.fragility = f.fragility;
  c.forms = studies::uh60_controller_forms();
  c.search.random_starts = 2;
  c.problems = {{"min-psi", local_solvers()}, {"max-rs", radius_solvers()}};
  return c;
}

BenchCase quadrotor_case() {
  const CaseFile f = builtin_case("quadrotor");
  BenchCase c("quadrotor", "quadrotor", f.plant, *f.controller);
  c.search.fragility = f.fragility;
  c.forms = studies::quadrotor_controller_forms();
  c.problems = {
      {"min-psi", local_solvers()},
      {"max-rs", registered_solvers({"ipopt", "nlopt:slsqp", "nlopt:mma", "nlopt:ccsaq"})},
      {"lqr-psi", local_solvers()}};
  c.lqr = BenchLqr{f.plant, f.lqr->q, f.lqr->r, f.lqr->x0, {}};
  return c;
}

std::vector<BenchCase> random_cases(unsigned seed) {
  std::vector<BenchCase> out;
  for (const models::RandomLoop& l : models::random_suite_loops(seed)) {
    BenchCase c(l.name, "random", l.plant, l.controller);
    c.forms = studies::case_controller_forms(l.controller);
    c.time_limit = 10.0;
    c.problems = {
        {"min-psi", registered_solvers({"ipopt", "nlopt:lbfgs", "nlopt:slsqp", "ceres:lbfgs"})}};
    out.push_back(std::move(c));
  }
  return out;
}

std::string objective_kind(RealizationObjective o) {
  switch (o) {
    case RealizationObjective::Psi:
      return "min-psi";
    case RealizationObjective::RealRadius:
      return "max-rs";
    case RealizationObjective::Mixed:
      return "mix";
    case RealizationObjective::L2:
      return "min-l2";
    case RealizationObjective::Noise:
      return "min-noise";
    case RealizationObjective::Weighted:
      return "weighted";
    case RealizationObjective::DeltaPsi:
      return "min-delta-psi";
  }
  return "min-psi";
}

RealizationObjective kind_objective(const std::string& kind) {
  if (kind == "max-rs") return RealizationObjective::RealRadius;
  if (kind == "mix") return RealizationObjective::Mixed;
  return RealizationObjective::Psi;
}

bool is_lqr(const std::string& kind) {
  return kind.rfind("lqr-", 0) == 0;
}

LqrWeightTuning make_lqr(const BenchCase& c, const std::string& kind) {
  LqrTuningOptions o = c.lqr->options;
  o.objective = kind == "lqr-rs" ? LqrTuningObjective::RealRadius : LqrTuningObjective::Psi;
  return LqrWeightTuning(c.lqr->plant, c.lqr->q, c.lqr->r, c.lqr->x0, o);
}

RealizationSearch make_search(const BenchCase& c, const std::string& kind) {
  RealizationSearchOptions o = c.search;
  o.objective = kind_objective(kind);
  return RealizationSearch(c.plant, c.controller, o);
}

struct Entry {
  std::size_t case_index;
  std::string kind, solver, start;
  std::size_t start_index;
  std::string key;                            ///< results-cache key (compact JSON)
  std::shared_ptr<const PosedProblem> posed;  ///< a registered kind's problem, else null
};

// 64-bit FNV-1a over the bytes of the doubles and strings that define an entry.
class Fingerprint {
 public:
  void add(const std::string& s) {
    bytes(s.data(), s.size());
    bytes("\0", 1);
  }
  void add(double v) { bytes(&v, sizeof v); }
  void add(const Eigen::Ref<const MatrixXd>& M) {
    add(static_cast<double>(M.rows()));
    add(static_cast<double>(M.cols()));
    for (Eigen::Index j = 0; j < M.cols(); ++j)
      for (Eigen::Index i = 0; i < M.rows(); ++i) add(M(i, j));
  }
  void add(const StateSpace& s) {
    add(s.A());
    add(s.B());
    add(s.C());
    add(s.D());
    add(s.sample_time());
  }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h_));
    return buf;
  }

 private:
  void bytes(const void* p, std::size_t n) { h_ = fnv1a(p, n, h_); }
  std::uint64_t h_ = kFnv1aOffset;
};

// What the problem itself fixes beyond its starts: variable and constraint bounds (they carry
// e.g. the LQR log range, the decay and cost limits, max_condition).
void add_problem(Fingerprint& fp, const Problem& problem) {
  fp.add(problem.name());
  fp.add(problem.lower_bounds());
  fp.add(problem.upper_bounds());
  fp.add(problem.constraint_lower_bounds());
  fp.add(problem.constraint_upper_bounds());
}

// The objective at a start, for the fingerprint (NaN when it cannot be evaluated).
double start_objective(const Problem& problem, const StartingPoint& s) {
  try {
    return problem.objective(s.x);
  } catch (const std::exception&) {
    return std::nan("");
  }
}

// How every line keel appends to a results cache starts (compact JSON, keys sorted): a file at
// the cache's path that starts otherwise is not keel's.
constexpr const char* kCacheSignature = "{\"key\":{\"case\":";

// The appending side of the results cache: one JSON line per finished entry, flushed at once so
// that a killed process loses at most the entry being written.
class CacheWriter {
 public:
  explicit CacheWriter(const std::string& path) {
    if (path.empty()) return;
    const std::filesystem::path p(path);
    std::error_code ec;
    if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
    check_results_cache(path);
    // Never through a symbolic link (O_NOFOLLOW), and only into a regular file of one link: one
    // swapped in since the check is refused here.
    const int fd = ::open(path.c_str(),
                          O_RDWR | O_APPEND | O_CREAT | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK, 0644);
    struct stat st;
    if (fd < 0 || ::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_nlink != 1) {
      const std::string why = fd < 0 ? std::strerror(errno) : "not a regular file of its own";
      if (fd >= 0) ::close(fd);
      throw InvalidArgument("--out: results cache " + path + ": cannot open for appending: " + why);
    }
    // A line cut short by a kill would swallow the next record: start on a fresh line.
    char last = '\n';
    const bool needs_newline =
        st.st_size > 0 && ::pread(fd, &last, 1, st.st_size - 1) == 1 && last != '\n';
    f_ = ::fdopen(fd, "ab");
    if (!f_) {
      ::close(fd);
      throw InvalidArgument("--out: results cache " + path +
                            ": cannot open for appending: " + std::strerror(errno));
    }
    if (needs_newline) std::fputc('\n', f_);
  }
  CacheWriter(const CacheWriter&) = delete;
  CacheWriter& operator=(const CacheWriter&) = delete;
  ~CacheWriter() {
    if (f_) std::fclose(f_);
  }
  // A failed write (a full disk, a file size limit) is kept, not thrown from the worker thread
  // that stores the record: the run checks error() when the entries are done.
  void append(const std::string& key, const json& record) {
    if (!f_ || !error_.empty()) return;
    const std::string line = json{{"key", json::parse(key)}, {"record", record}}.dump() + "\n";
    errno = 0;
    if (std::fwrite(line.data(), 1, line.size(), f_) != line.size() || std::fflush(f_) != 0) {
      error_ = std::strerror(errno != 0 ? errno : EIO);
    }
  }
  /// Empty, or why a record could not be appended (then every later one was skipped).
  const std::string& error() const { return error_; }

 private:
  std::string error_;
  std::FILE* f_ = nullptr;
};

// The largest results cache read_cache reads (a record is about 2 KB: room for 10^5 entries).
constexpr std::uintmax_t kMaxCacheFileBytes = 256u << 20;

// The readable records of a results cache, by key (a later line wins).
std::unordered_map<std::string, json> read_cache(const std::string& path) {
  std::unordered_map<std::string, json> out;
  std::error_code ec;
  if (path.empty() || !std::filesystem::exists(path, ec)) return out;
  // A device, FIFO or directory at the cache's path is refused by type, an oversized file by
  // size, before anything is read (problems/input_file.hpp).
  const std::string text =
      read_input_file(path, kMaxCacheFileBytes, "bench: results cache", "a results cache");
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const json j = json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("key") || !j.contains("record") ||
        !j["record"].is_object()) {
      continue;
    }
    out[j["key"].dump()] = j["record"];
  }
  return out;
}

}  // namespace

void check_results_cache(const std::string& path) {
  if (path.empty()) return;
  studies::check_own_file(path, kCacheSignature, "a results cache");
  // Read whole at the start of a run: bounded (a record is about 1.3 kB, a cache of the whole
  // "all" suite a few MB).
  constexpr std::uintmax_t kMaxCacheBytes = std::uintmax_t{256} << 20;
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > kMaxCacheBytes) {
    throw InvalidArgument("--out: results cache " + path + " has " + std::to_string(bytes) +
                          " bytes, more than 256 MiB (not a cache keel wrote); move it away, "
                          "rerun with --fresh or choose another --out");
  }
}

void prepare_results_cache(const std::string& path, bool fresh) {
  if (!fresh || path.empty()) return check_results_cache(path);
  studies::check_own_file(path, kCacheSignature, "a results cache");  // of any size
  std::error_code ec;
  std::filesystem::remove(path, ec);
  if (ec) {
    throw InvalidArgument("--fresh: cannot remove the results cache " + path + ": " + ec.message());
  }
}

namespace {

// Held while a solver that is not thread-safe (SolverInfo::thread_safe) runs an entry.
std::mutex& serial_solver_mutex() {
  static std::mutex m;
  return m;
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The record of one solve (the fields bench_report.hpp reads), psi and rr those of the design
// found (null when there is none).
json solve_record(const Solver& solver, const MultiStartRun& run, json psi, json rr) {
  const SolverResult& r = run.result;
  json history = json::array();
  for (double v : r.history) history.push_back(studies::number_or_null(v));
  return {{"solver", solver.name()},
          {"start", run.start},
          {"status", to_string(r.status)},
          {"message", r.message},
          {"accepted", run.accepted},
          {"objective_start", studies::number_or_null(run.start_objective)},
          {"objective", studies::number_or_null(r.objective)},
          {"psi_total", psi},
          {"real_radius", rr},
          {"iterations", r.iterations},
          {"objective_evaluations", r.objective_evaluations},
          {"gradient_evaluations", r.gradient_evaluations},
          {"wall_time_s", r.wall_time_seconds},
          {"evaluation_time_s",
           r.objective_evaluations > 0
               ? json(r.wall_time_seconds / static_cast<double>(r.objective_evaluations))
               : json(nullptr)},
          {"history", history}};
}

json lqr_record(const LqrWeightTuning& problem, const Solver& solver, const StartingPoint& start,
                const SolverOptions& so) {
  const MultiStartResult ms =
      multi_start(solver, problem, {start}, so, studies::lqr_tuning_validator(problem));
  const MultiStartRun& run = ms.runs.front();
  const SolverResult& r = run.result;
  json psi = nullptr, rr = nullptr;
  if (r.x.size() == problem.dimension() && r.x.allFinite() && r.status != SolverStatus::Refused) {
    try {
      const LqrTunedDesign d = problem.design(r.x);
      psi = studies::number_or_null(d.psi_total);
      rr = studies::number_or_null(d.real_radius);
    } catch (const std::exception&) {
    }
  }
  return solve_record(solver, run, psi, rr);
}

// A registered kind's solve: validated by the kind, Psi_total and r_R of its design if it has one.
json posed_record(const PosedProblem& posed, const Problem& problem, const Solver& solver,
                  const StartingPoint& start, const SolverOptions& so) {
  const MultiStartResult ms =
      multi_start(solver, problem, {start}, so,
                  [&](const Eigen::VectorXd& x) { return posed.validate(problem, x); });
  const MultiStartRun& run = ms.runs.front();
  const SolverResult& r = run.result;
  json psi = nullptr, rr = nullptr;
  if (r.x.size() == problem.dimension() && r.x.allFinite() && r.status != SolverStatus::Refused) {
    try {
      const auto [p, q] = posed.fragility_at(problem, r.x);
      psi = studies::number_or_null(p);
      rr = studies::number_or_null(q);
    } catch (const std::exception&) {
    }
  }
  return solve_record(solver, run, psi, rr);
}

json run_entry(const BenchCase& c, const Entry& e, int repetitions) {
  const std::unique_ptr<Solver> solver = make_solver(e.solver);
  std::unique_lock<std::mutex> lock(serial_solver_mutex(), std::defer_lock);
  if (!solver_info(e.solver).thread_safe) lock.lock();
  std::vector<double> times;
  json rec;
  double spent = 0.0;
  for (int k = 0; k < repetitions; ++k) {
    if (e.posed) {
      const std::unique_ptr<Problem> problem = e.posed->make_problem();
      SolverOptions so = e.posed->solver_options(e.solver, *problem);
      so.time_limit = std::min(so.time_limit, c.time_limit);
      rec =
          posed_record(*e.posed, *problem, *solver, problem->starting_points()[e.start_index], so);
    } else if (is_lqr(e.kind)) {
      const LqrWeightTuning problem = make_lqr(c, e.kind);
      SolverOptions so = studies::lqr_tuning_solver_options(e.solver, problem);
      so.time_limit = std::min(so.time_limit, c.time_limit);
      rec = lqr_record(problem, *solver, problem.starting_points()[e.start_index], so);
    } else {
      const RealizationSearch search = make_search(c, e.kind);
      SolverOptions so = studies::realization_solver_options(e.solver, search, 1e-10);
      so.max_evaluations = 20000;
      so.time_limit = c.time_limit;
      rec =
          studies::realization_record(search, *solver, search.starting_points()[e.start_index], so);
    }
    times.push_back(rec["wall_time_s"].get<double>());
    spent += times.back();
    if (rec["status"] == "refused" || spent > 1.0) break;
  }
  rec["wall_time_s"] = median_of(times);
  rec["median_of"] = static_cast<int>(times.size());
  const long evals = rec["objective_evaluations"].get<long>();
  rec["evaluation_time_s"] =
      evals > 0 ? json(rec["wall_time_s"].get<double>() / static_cast<double>(evals))
                : json(nullptr);
  json out = {{"case", c.name}, {"problem", e.kind}};
  out.update(rec);
  return out;
}

json case_json(const BenchCase& c) {
  json forms = json::array();
  const double h = c.plant.sample_time();
  for (const studies::ControllerForm& f : c.forms) {
    const StateSpace k = f.system;
    json psi = nullptr, rr = nullptr;
    try {
      const ClosedLoop cl = form_closed_loop(c.plant, k);
      psi = studies::number_or_null(psi_total(cl, c.search.fragility));
      rr = studies::number_or_null(real_stability_radius(cl, c.search.radius).radius);
    } catch (const std::exception&) {
    }
    forms.push_back({{"name", f.name}, {"psi_total", psi}, {"real_radius", rr}});
  }
  json out = {{"name", c.name},
              {"suite", c.suite},
              {"controller_order", c.has_controller ? c.controller.order() : 0},
              {"plant_order", c.plant.order()},
              {"sample_time", h},
              {"realizations", forms}};
  if (!c.has_controller) {
    out["controller"] = "none";
    return out;
  }
  try {
    out["bounds"] = studies::realization_bounds_json(form_closed_loop(c.plant, c.controller),
                                                     c.search.fragility);
  } catch (const std::exception&) {
    // no loop to bound (the case defines only an LQR problem on another plant): no "bounds"
  }
  return out;
}

std::string cpu_name() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  }
  return "unknown";
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

}  // namespace

CaseFile builtin_case(const std::string& name) {
  CaseFileOptions po;  // solver names checked for form only: the suites name their own solvers
  return parse_case_json(std::string(builtin_case_json(name)), "problems/cases/" + name + ".json",
                         po);
}

std::vector<std::string> suite_names() {
  return {"uh60", "quadrotor", "random", "carex", "large", "reference", "default", "all"};
}

std::vector<BenchCase> suite_cases(const std::string& suite, unsigned seed) {
  if (suite == "uh60") return {uh60_case()};
  if (suite == "quadrotor") return {quadrotor_case()};
  if (suite == "random") return random_cases(seed);
  if (suite == "carex") return {};      // Riccati solvers only: see suite_has_riccati
  if (suite == "large") return {};      // scaling measurements only: see suite_has_scaling
  if (suite == "reference") return {};  // keel against SLICOT only: see suite_has_reference
  if (suite == "default") return {uh60_case(), quadrotor_case()};
  if (suite == "all") {
    std::vector<BenchCase> out{uh60_case(), quadrotor_case()};
    for (BenchCase& c : random_cases(seed)) out.push_back(std::move(c));
    return out;
  }
  std::string known;
  for (const std::string& n : suite_names()) known += (known.empty() ? "" : ", ") + n;
  throw InvalidArgument("bench: unknown suite '" + suite + "' (known: " + known +
                        ", or a case file FILE.json)");
}

bool suite_has_riccati(const std::string& suite) {
  return suite == "carex" || suite == "all";
}

bool suite_has_scaling(const std::string& suite) {
  return suite == "large";
}

bool suite_has_reference(const std::string& suite) {
  return suite == "reference";
}

std::vector<BenchCase> case_file_cases(const std::string& path) {
  CaseFileOptions po;
  po.known_solvers = solver_names();
  const CaseFile f = parse_case_file(path, po);
  require_runnable_tasks(f);
  const StateSpace& plant = dense_case_plant(f, "keel bench");
  BenchCase c(f.name, "file", plant, f.controller.value_or(plant));
  c.has_controller = f.controller.has_value();
  if (f.controller) c.forms = studies::case_controller_forms(*f.controller);
  for (const CaseTask& t : f.tasks) {
    if (const auto* r = std::get_if<RealizeTask>(&t)) {
      c.search = r->options;
      for (const RealizationObjective o : r->objectives) {
        c.problems.push_back({objective_kind(o), r->solvers});
      }
    } else if (const auto* k = std::get_if<PosedTask>(&t)) {
      for (const std::shared_ptr<const PosedProblem>& p : k->problems) {
        c.problems.push_back({p->kind(), p->solvers(), p});
      }
    } else if (const auto* q = std::get_if<LqrTuningTask>(&t)) {
      // The parser guarantees the "lqr" section and a continuous plant (the file's own, or its
      // continuous version when the loop is sampled).
      if (!f.lqr) throw InvalidArgument(path + ": lqr_tuning without an \"lqr\" section");
      c.lqr =
          BenchLqr{f.continuous_plant.value_or(f.plant), f.lqr->q, f.lqr->r, f.lqr->x0, q->options};
      c.problems.push_back(
          {q->options.objective == LqrTuningObjective::RealRadius ? "lqr-rs" : "lqr-psi",
           q->solvers});
    }
  }
  if (c.problems.empty()) {
    throw InvalidArgument(path + ": run: no task to benchmark (realize, lqr_tuning" +
                          std::string(problem_kind_names().empty() ? "" : " or a registered kind") +
                          ")");
  }
  return {c};
}

json run_bench(const std::vector<BenchCase>& cases, const BenchRunOptions& o) {
  if (o.jobs < 1) throw InvalidArgument("--jobs: " + std::to_string(o.jobs) + ", expected >= 1");
  check_repetitions(o.repetitions);
  check_results_cache(o.cache_path);  // before any solve: never append to what keel did not write
  const auto t0 = std::chrono::steady_clock::now();
  // The entries run in parallel (o.jobs threads): one BLAS thread each, not one per core each.
  const ScopedBlasThreads blas_threads(o.jobs > 1 ? 1 : 0);
  const std::string blas = blas_runtime().description();
  std::vector<Entry> entries;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const BenchCase& c = cases[i];
    for (const BenchProblem& p : c.problems) {
      std::vector<StartingPoint> starts;
      std::vector<double> f0;
      Fingerprint base;
      if (p.posed) {
        const std::unique_ptr<Problem> problem = p.posed->make_problem();
        starts = problem->starting_points();
        for (const StartingPoint& s : starts) f0.push_back(start_objective(*problem, s));
        add_problem(base, *problem);
      } else if (is_lqr(p.kind)) {
        if (!c.lqr)
          throw InvalidArgument("bench: case " + c.name + ": " + p.kind + " without LQR data");
        const LqrWeightTuning problem = make_lqr(c, p.kind);
        starts = problem.starting_points();
        for (const StartingPoint& s : starts) f0.push_back(start_objective(problem, s));
        add_problem(base, problem);
      } else {
        const RealizationSearch problem = make_search(c, p.kind);
        starts = problem.starting_points();
        for (const StartingPoint& s : starts) f0.push_back(start_objective(problem, s));
        add_problem(base, problem);
      }
      for (const std::string& solver : p.solvers) {
        for (std::size_t k = 0; k < starts.size(); ++k) {
          Fingerprint fp = base;
          fp.add(c.plant);
          fp.add(c.controller);
          if (c.lqr) fp.add(c.lqr->plant);
          fp.add(starts[k].x);
          fp.add(f0[k]);
          fp.add(c.time_limit);
          fp.add(static_cast<double>(o.repetitions));
          const json key = {{"case", c.name},          {"problem", p.kind},
                            {"solver", solver},        {"start", starts[k].name},
                            {"version", KEEL_VERSION}, {"commit", KEEL_GIT_COMMIT},
                            {"fingerprint", fp.hex()}};
          entries.push_back({i, p.kind, solver, starts[k].name, k, key.dump(), p.posed});
        }
      }
    }
  }
  std::vector<json> records(entries.size());
  std::vector<std::size_t> todo;
  {
    const std::unordered_map<std::string, json> cached = read_cache(o.cache_path);
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const auto it = cached.find(entries[i].key);
      if (it != cached.end()) {
        records[i] = it->second;
      } else {
        todo.push_back(i);
      }
    }
  }
  const std::size_t resumed = entries.size() - todo.size();
  CacheWriter cache(o.cache_path);
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  auto stopped = [&] { return o.stop != nullptr && o.stop->load(); };
  auto solve = [&](std::size_t i) {
    json rec = run_entry(cases[entries[i].case_index], entries[i], o.repetitions);
    rec["mpi_rank"] = o.mpi_rank;
    return rec;
  };
  auto store = [&](std::size_t i, json rec) {
    const Entry& e = entries[i];
    const std::size_t d = done.fetch_add(1) + 1;
    std::lock_guard<std::mutex> lock(progress_mutex);
    cache.append(e.key, rec);
    records[i] = std::move(rec);
    if (o.progress) {
      o.progress(d, todo.size(),
                 cases[e.case_index].name + " " + e.kind + " " + e.solver + " " + e.start);
    }
  };
  if (o.distribute) {
    std::vector<std::string> keys;
    for (const Entry& e : entries) keys.push_back(e.key);
    if (!o.distribute(keys, todo, o.jobs, solve, store, stopped)) return nullptr;
  } else {
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    const std::atomic<bool>* interrupt_flag = current_interrupt_flag();  // the caller's, if any
    auto worker = [&] {
      const InterruptScope interrupt_scope(interrupt_flag);
      for (;;) {
        if (stopped() || interrupted()) return;
        const std::size_t t = next.fetch_add(1);
        if (t >= todo.size()) return;
        json rec;
        try {
          rec = solve(todo[t]);
        } catch (...) {
          std::lock_guard<std::mutex> lock(progress_mutex);
          if (!failure) failure = std::current_exception();
          next = todo.size();
          return;
        }
        store(todo[t], std::move(rec));
      }
    };
    std::vector<std::thread> pool;
    for (int j = 0;
         j < std::min<int>(o.jobs, static_cast<int>(std::max<std::size_t>(1, todo.size()))); ++j) {
      pool.emplace_back(worker);
    }
    for (std::thread& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
  }
  if (!cache.error().empty()) {
    throw std::runtime_error("bench: results cache " + o.cache_path + ": write failed (" +
                             cache.error() + "); the results of this run are not all cached");
  }
  if (done.load() < todo.size()) throw BenchInterrupted(resumed + done.load(), entries.size());

  json cases_json = json::array();
  for (const BenchCase& c : cases) cases_json.push_back(case_json(c));
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {{"suite", o.suite},
          {"seed", o.seed},
          {"jobs", o.jobs},
          {"total_time_s", total},
          {"machine",
           {{"hostname", host_name()},
            {"cores", static_cast<int>(std::thread::hardware_concurrency())},
            {"cpu", cpu_name()},
            {"blas", blas}}},
          {"commit", KEEL_GIT_COMMIT},
          {"keel_version", KEEL_VERSION},
          {"resumed_entries", resumed},
          {"mpi_ranks", o.mpi_ranks},
          {"cases", cases_json},
          {"records", records}};
}

std::string version_string() {
  const std::string type = std::string(KEEL_BUILD_TYPE).empty() ? "unknown" : KEEL_BUILD_TYPE;
  return std::string("keel ") + KEEL_VERSION + " (commit " + KEEL_GIT_COMMIT + ", " + type +
         " build)";
}

std::function<void(std::size_t, std::size_t, const std::string&)> stderr_progress() {
  const bool tty = isatty(STDERR_FILENO) != 0;
  const auto start = std::chrono::steady_clock::now();
  auto last_decile = std::make_shared<std::size_t>(0);
  return [tty, start, last_decile](std::size_t done, std::size_t total, const std::string& label) {
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (t < 1.0 && done < total) return;
    if (tty) {
      const int width = 30;
      const int filled = static_cast<int>(width * done / std::max<std::size_t>(total, 1));
      std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, '.') << "] "
                << done << "/" << total << " " << std::fixed << std::setprecision(1) << t << " s "
                << label.substr(0, 40) << "\033[K" << std::defaultfloat;
      if (done == total) std::cerr << "\n";
    } else {
      const std::size_t decile = 10 * done / std::max<std::size_t>(total, 1);
      if (decile > *last_decile || done == total) {
        *last_decile = decile;
        std::cerr << "bench: " << done << "/" << total << " entries, " << std::fixed
                  << std::setprecision(1) << t << " s\n"
                  << std::defaultfloat;
      }
    }
  };
}

}  // namespace keel::bench
