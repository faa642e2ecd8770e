#include "benchmarks/bench_report.hpp"
#include "base/numbers.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "base/error.hpp"
#include "studies/bounds.hpp"
#include "studies/gnuplot.hpp"

namespace keel::bench {

using json = nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaxHistoryPoints = 400;
constexpr std::size_t kMaxConvergencePanels = 4;
const char* const kAllProblems = "(all)";

// ---------------------------------------------------------------------------------------------
// Validation: every accessor names the field in its error.

[[noreturn]] void bad(const std::string& path, const std::string& what) {
  throw InvalidArgument(path + ": " + what);
}

const json& member(const json& obj, const std::string& path, const char* key) {
  const auto it = obj.find(key);
  if (it == obj.end()) bad(path + "." + key, "missing");
  return *it;
}

void expect_object(const json& v, const std::string& path) {
  if (!v.is_object()) bad(path, std::string("expected an object, got ") + v.type_name());
}

const json& expect_array(const json& v, const std::string& path) {
  if (!v.is_array()) bad(path, std::string("expected an array, got ") + v.type_name());
  return v;
}

std::string get_string(const json& obj, const std::string& path, const char* key) {
  const json& v = member(obj, path, key);
  if (!v.is_string()) {
    bad(path + "." + key, std::string("expected a string, got ") + v.type_name());
  }
  return v.get<std::string>();
}

bool get_bool(const json& obj, const std::string& path, const char* key) {
  const json& v = member(obj, path, key);
  if (!v.is_boolean()) {
    bad(path + "." + key, std::string("expected a boolean, got ") + v.type_name());
  }
  return v.get<bool>();
}

// A non-negative integer (JSON integer, not 3.0).
long long get_count(const json& obj, const std::string& path, const char* key) {
  const json& v = member(obj, path, key);
  if (v.is_number_unsigned()) return static_cast<long long>(v.get<unsigned long long>());
  if (v.is_number_integer() && v.get<long long>() >= 0) return v.get<long long>();
  bad(path + "." + key,
      std::string("expected an integer >= 0, got ") + (v.is_number() ? v.dump() : v.type_name()));
}

// A finite number (>= 0 when `non_negative`); NaN for null when `nullable`.
double number_value(const json& v, const std::string& path, bool nullable, bool non_negative) {
  if (v.is_null() && nullable) return kNaN;
  const std::string want = std::string(non_negative ? "a finite number >= 0" : "a finite number") +
                           (nullable ? " or null" : "");
  if (!v.is_number()) bad(path, "expected " + want + ", got " + v.type_name());
  const double x = v.get<double>();
  if (!std::isfinite(x) || (non_negative && x < 0.0)) {
    bad(path, "expected " + want + ", got " + v.dump());
  }
  return x;
}

double get_number(const json& obj, const std::string& path, const char* key, bool nullable,
                  bool non_negative) {
  return number_value(member(obj, path, key), path + "." + key, nullable, non_negative);
}

std::string index_path(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// One record, checked and typed (null numbers as NaN).
struct Record {
  std::string case_name, problem, solver, start, status, message;
  bool accepted = false;
  double objective_start = kNaN, objective = kNaN, psi_total = kNaN, real_radius = kNaN;
  long long iterations = 0, objective_evaluations = 0, gradient_evaluations = 0;
  double wall_time_s = 0.0, evaluation_time_s = kNaN;
  std::vector<double> history;

  bool success() const { return status == "converged" && accepted; }
  bool refused() const { return status == "refused"; }
};

Record parse_record(const json& r, const std::string& path) {
  expect_object(r, path);
  Record x;
  x.case_name = get_string(r, path, "case");
  x.problem = get_string(r, path, "problem");
  x.solver = get_string(r, path, "solver");
  x.start = get_string(r, path, "start");
  x.status = get_string(r, path, "status");
  x.message = get_string(r, path, "message");
  x.accepted = get_bool(r, path, "accepted");
  x.objective_start = get_number(r, path, "objective_start", true, false);
  x.objective = get_number(r, path, "objective", true, false);
  x.psi_total = get_number(r, path, "psi_total", true, false);
  x.real_radius = get_number(r, path, "real_radius", true, false);
  x.iterations = get_count(r, path, "iterations");
  x.objective_evaluations = get_count(r, path, "objective_evaluations");
  x.gradient_evaluations = get_count(r, path, "gradient_evaluations");
  x.wall_time_s = get_number(r, path, "wall_time_s", false, true);
  x.evaluation_time_s = get_number(r, path, "evaluation_time_s", true, true);
  const std::string hpath = path + ".history";
  const json& h = expect_array(member(r, path, "history"), hpath);
  x.history.reserve(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    x.history.push_back(number_value(h[i], index_path(hpath, i), true, false));
  }
  return x;
}

std::vector<Record> parse_records(const json& records, const std::string& path) {
  expect_array(records, path);
  std::vector<Record> out;
  out.reserve(records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    out.push_back(parse_record(records[i], index_path(path, i)));
  }
  return out;
}

struct Realization {
  std::string name;
  double psi_total = kNaN, real_radius = kNaN;
};

struct Case {
  std::string name, suite;
  long long controller_order = 0, plant_order = 0;
  bool has_controller = true;  ///< false when the case records "controller": "none"
  double sample_time = 0.0;
  std::vector<Realization> realizations;
  bool has_bounds = false;
  double psi_bound = kNaN, radius_bound = kNaN;  ///< bounds over all realizations (NaN: none)
  json bounds;                                   ///< as given, for the text
};

// Psi / bound - 1 and r_R / bound of a realization problem's record (NaN without a bound).
double psi_gap_of(const Case* c, double psi) {
  return c && std::isfinite(c->psi_bound) && c->psi_bound > 0.0 ? psi / c->psi_bound - 1.0 : kNaN;
}
double radius_ratio_of(const Case* c, double r) {
  return c && std::isfinite(c->radius_bound) && c->radius_bound > 0.0 ? r / c->radius_bound : kNaN;
}
// The realization searches of a case's controller (the kinds with certified gaps); the LQR
// kinds change the loop itself, and a registered kind poses a problem of its own.
bool is_realization_problem(const std::string& kind) {
  return kind == "min-psi" || kind == "max-rs" || kind == "mix";
}

struct Results {
  std::string suite, commit, keel_version, hostname, cpu, blas;
  long long seed = 0, jobs = 0, cores = 0;
  double total_time_s = 0.0;
  std::vector<Case> cases;
  std::vector<Record> records;
};

Results parse_results(const json& j) {
  const std::string root = "results";
  expect_object(j, root);
  Results r;
  r.suite = get_string(j, root, "suite");
  r.seed = get_count(j, root, "seed");
  r.jobs = get_count(j, root, "jobs");
  r.total_time_s = get_number(j, root, "total_time_s", false, true);
  const std::string mpath = root + ".machine";
  const json& m = member(j, root, "machine");
  expect_object(m, mpath);
  r.hostname = get_string(m, mpath, "hostname");
  r.cores = get_count(m, mpath, "cores");
  r.cpu = get_string(m, mpath, "cpu");
  // Results written before the BLAS was recorded have no "blas".
  if (m.contains("blas")) r.blas = get_string(m, mpath, "blas");
  r.commit = get_string(j, root, "commit");
  r.keel_version = get_string(j, root, "keel_version");
  const std::string cpath = root + ".cases";
  const json& cases = expect_array(member(j, root, "cases"), cpath);
  std::set<std::string> names;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string p = index_path(cpath, i);
    expect_object(cases[i], p);
    Case c;
    c.name = get_string(cases[i], p, "name");
    if (!names.insert(c.name).second) bad(p + ".name", "duplicate case name '" + c.name + "'");
    c.suite = get_string(cases[i], p, "suite");
    c.controller_order = get_count(cases[i], p, "controller_order");
    if (cases[i].contains("controller")) {
      if (cases[i]["controller"] != "none")
        bad(p + ".controller", "expected \"none\" when present");
      c.has_controller = false;
    }
    c.plant_order = get_count(cases[i], p, "plant_order");
    c.sample_time = get_number(cases[i], p, "sample_time", false, true);
    const std::string rpath = p + ".realizations";
    const json& real = expect_array(member(cases[i], p, "realizations"), rpath);
    for (std::size_t k = 0; k < real.size(); ++k) {
      const std::string q = index_path(rpath, k);
      expect_object(real[k], q);
      c.realizations.push_back({get_string(real[k], q, "name"),
                                get_number(real[k], q, "psi_total", true, false),
                                get_number(real[k], q, "real_radius", true, false)});
    }
    if (cases[i].contains("bounds")) {
      const std::string bpath = p + ".bounds";
      const json& b = cases[i]["bounds"];
      expect_object(b, bpath);
      c.has_bounds = true;
      c.psi_bound = get_number(b, bpath, "psi_lower_bound", true, true);
      c.radius_bound = get_number(b, bpath, "real_radius_upper_bound", true, true);
      c.bounds = b;
    }
    r.cases.push_back(std::move(c));
  }
  const std::string rpath = root + ".records";
  r.records = parse_records(member(j, root, "records"), rpath);
  for (std::size_t i = 0; i < r.records.size(); ++i) {
    if (!names.count(r.records[i].case_name)) {
      bad(index_path(rpath, i) + ".case",
          "'" + r.records[i].case_name + "' is not a case in results.cases");
    }
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// Statistics.

double metric_of(const Record& r, const std::string& metric) {
  if (metric == "wall_time_s") return r.wall_time_s;
  return static_cast<double>(r.objective_evaluations);
}

PerformanceProfile profile_of(const std::vector<Record>& records, const std::string& metric,
                              const std::string& problem_filter) {
  const double floor = profile_metric_floor(metric);
  using Instance = std::tuple<std::string, std::string, std::string>;
  std::map<Instance, std::size_t> instances;
  std::set<std::string> solver_set;
  for (const Record& r : records) {
    if (!problem_filter.empty() && r.problem != problem_filter) continue;
    instances.emplace(Instance{r.case_name, r.problem, r.start}, instances.size());
    solver_set.insert(r.solver);
  }
  PerformanceProfile p;
  p.solvers.assign(solver_set.begin(), solver_set.end());
  p.instances = instances.size();
  const std::size_t S = p.solvers.size(), P = p.instances;
  std::map<std::string, std::size_t> solver_index;
  for (std::size_t s = 0; s < S; ++s) solver_index[p.solvers[s]] = s;

  // t[p][s]: the cheapest success, +inf without one.
  std::vector<std::vector<double>> t(P, std::vector<double>(S, kInf));
  for (const Record& r : records) {
    if (!problem_filter.empty() && r.problem != problem_filter) continue;
    if (!r.success()) continue;
    double& cell =
        t[instances.at(Instance{r.case_name, r.problem, r.start})][solver_index.at(r.solver)];
    cell = std::min(cell, std::max(metric_of(r, metric), floor));
  }
  // ratios[s]: r_{p,s} over p (finite ones only; the rest never count).
  std::vector<std::vector<double>> ratios(S);
  std::vector<double> taus{1.0};
  for (std::size_t i = 0; i < P; ++i) {
    const double best = *std::min_element(t[i].begin(), t[i].end());
    if (!std::isfinite(best)) continue;  // nobody solved it: r = +inf for every solver
    for (std::size_t s = 0; s < S; ++s) {
      if (!std::isfinite(t[i][s])) continue;
      const double ratio = t[i][s] / best;
      ratios[s].push_back(ratio);
      taus.push_back(ratio);
    }
  }
  std::sort(taus.begin(), taus.end());
  taus.erase(std::unique(taus.begin(), taus.end()), taus.end());
  p.taus = taus;
  p.rho.assign(S, std::vector<double>(taus.size(), 0.0));
  for (std::size_t s = 0; s < S; ++s) {
    std::sort(ratios[s].begin(), ratios[s].end());
    std::size_t count = 0;
    for (std::size_t i = 0; i < taus.size(); ++i) {
      while (count < ratios[s].size() && ratios[s][count] <= taus[i]) ++count;
      p.rho[s][i] = P ? static_cast<double>(count) / static_cast<double>(P) : 0.0;
    }
  }
  return p;
}

std::map<std::string, SuccessRate> rates_of(const std::vector<Record>& records,
                                            const std::string& problem_filter) {
  std::map<std::string, SuccessRate> out;
  for (const Record& r : records) {
    if (!problem_filter.empty() && r.problem != problem_filter) continue;
    SuccessRate& s = out[r.solver];
    ++s.attempts;
    if (r.success()) ++s.successes;
    if (r.refused()) ++s.refused;
  }
  return out;
}

// Median of the finite values (NaN when there are none).
double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// ---------------------------------------------------------------------------------------------
// Formatting.

std::string fmt(double v, int digits = 4) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os << std::setprecision(digits) << v;
  return os.str();
}

// A number that parses back to the same double (nlohmann's shortest round-trip form).
std::string exact(double v) {
  return std::isfinite(v) ? json(v).dump() : "";
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

// A Markdown table cell: pipes escaped, line breaks as spaces.
std::string md(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

// A gnuplot single-quoted string (quotes doubled, line breaks as spaces).
std::string gp(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "''";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string percent(std::size_t num, std::size_t den) {
  if (!den) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(0) << 100.0 * static_cast<double>(num) / den << "%";
  return os.str();
}

// The problem kinds in order of first appearance.
std::vector<std::string> problem_kinds(const std::vector<Record>& records) {
  std::vector<std::string> kinds;
  for (const Record& r : records) {
    if (std::find(kinds.begin(), kinds.end(), r.problem) == kinds.end()) {
      kinds.push_back(r.problem);
    }
  }
  return kinds;
}

// Layout of n panels: columns, rows.
std::pair<std::size_t, std::size_t> layout(std::size_t n) {
  const std::size_t cols = n <= 1 ? 1 : (n <= 4 ? 2 : 3);
  return {cols, (n + cols - 1) / cols};
}

// A gnuplot data-block name, e.g. "P1_2" (built with a stream: GCC 12 at -O3 warns falsely
// (-Wrestrict) about "literal" + std::string).
template <class A, class B>
std::string block_name(const char* prefix, A a, B b) {
  std::ostringstream os;
  os << prefix << a << "_" << b;
  return os.str();
}

// A gnuplot datablock ($name << EOD ... EOD) of (x, y) rows.
void datablock(std::ostringstream& os, const std::string& name,
               const std::vector<std::pair<double, double>>& xy) {
  os << "$" << name << " << EOD\n" << std::setprecision(12);
  for (const auto& [x, y] : xy) os << x << " " << y << "\n";
  os << "EOD\n";
}

// One gnuplot linetype per solver (1-based, in sorted order), so that a solver has the same
// color in every panel and plot: 10 colors, dashed from the 11th solver on.
using SolverStyles = std::map<std::string, std::size_t>;

SolverStyles solver_styles(const std::vector<Record>& records, std::ostringstream& script) {
  static const char* const colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                       "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
  std::set<std::string> names;
  for (const Record& r : records) names.insert(r.solver);
  SolverStyles styles;
  for (const std::string& n : names) {
    const std::size_t k = styles.size();
    styles[n] = k + 1;
    script << "set linetype " << k + 1 << " lc rgb '" << colors[k % 10] << "' lw 2 dt "
           << 1 + (k / 10) % 5 << "\n";
  }
  return styles;
}

struct ProfilePanel {
  std::string problems;  // kAllProblems or a problem kind
  PerformanceProfile time, evaluations;
  std::size_t unsolved = 0;
};

std::size_t unsolved_instances(const std::vector<Record>& records, const std::string& filter) {
  using Instance = std::tuple<std::string, std::string, std::string>;
  std::set<Instance> all, solved;
  for (const Record& r : records) {
    if (!filter.empty() && r.problem != filter) continue;
    all.insert({r.case_name, r.problem, r.start});
    if (r.success()) solved.insert({r.case_name, r.problem, r.start});
  }
  return all.size() - solved.size();
}

// The gnuplot commands of one profile figure (multiplot of the panels) for `metric`.
void profile_plot(std::ostringstream& os, const std::vector<ProfilePanel>& panels, bool time,
                  const std::string& png, const SolverStyles& styles) {
  const auto [cols, rows] = layout(panels.size());
  os << "set terminal pngcairo size " << 640 * cols << "," << 460 * rows
     << " noenhanced font ',10'\nset output '" << png << "'\nset multiplot layout " << rows << ","
     << cols << " title "
     << gp(std::string("Dolan-More performance profile: ") +
           (time ? "wall time" : "objective evaluations") +
           " (ratio to the best solver on each instance; failures never reach the curve)")
     << "\nset logscale x 2\nset yrange [0:1.05]\nset grid\nset key bottom right\n"
     << "set xlabel 'tau (ratio to the best, log2)'\nset ylabel 'fraction of instances'\n";
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const ProfilePanel& panel = panels[k];
    const PerformanceProfile& p = time ? panel.time : panel.evaluations;
    const double xmax = std::max(2.0, 2.0 * p.taus.back());
    os << "set xrange [1:" << std::setprecision(12) << xmax << "]\nset title "
       << gp((panel.problems == kAllProblems ? std::string("all problems")
                                             : "problem " + panel.problems) +
             ": " + std::to_string(p.instances) + " instances, " + std::to_string(panel.unsolved) +
             " unsolved by every solver")
       << "\n";
    for (std::size_t s = 0; s < p.solvers.size(); ++s) {
      std::vector<std::pair<double, double>> xy;
      for (std::size_t i = 0; i < p.taus.size(); ++i) xy.push_back({p.taus[i], p.rho[s][i]});
      xy.push_back({xmax, p.rho[s].back()});
      datablock(os, block_name("P", k, s), xy);
    }
    os << "plot ";
    for (std::size_t s = 0; s < p.solvers.size(); ++s) {
      os << (s ? ", " : "") << "$P" << k << "_" << s << " u 1:2 w steps lt "
         << styles.at(p.solvers[s]) << " t " << gp(p.solvers[s]);
    }
    os << "\n";
  }
  os << "unset multiplot\nunset logscale x\nset autoscale\n";
}

// Thinned (evaluation, value) points of a best-so-far history: at most kMaxHistoryPoints,
// always the first and the last, nulls skipped.
std::vector<std::pair<double, double>> thin(const std::vector<double>& h) {
  std::vector<std::pair<double, double>> xy;
  const std::size_t n = h.size();
  if (!n) return xy;
  const std::size_t m = std::min(n, kMaxHistoryPoints);
  std::size_t last = n;  // no index yet
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t i = m == 1 ? n - 1 : (k * (n - 1) + (m - 1) / 2) / (m - 1);
    if (i == last) continue;
    last = i;
    if (std::isfinite(h[i])) xy.push_back({static_cast<double>(i + 1), h[i]});
  }
  return xy;
}

std::string instance_label(const Record& r) {
  return r.case_name + " / " + r.problem + " / start " + r.start;
}

}  // namespace

// -----------------------------------------------------------------------------------------------
// Public API.

double profile_metric_floor(const std::string& metric) {
  if (metric == "wall_time_s") return 1e-6;
  if (metric == "objective_evaluations") return 1.0;
  throw InvalidArgument("performance_profile: metric '" + metric +
                        "', expected wall_time_s or objective_evaluations");
}

PerformanceProfile performance_profile(const json& records, const std::string& metric,
                                       const std::string& problem_filter) {
  profile_metric_floor(metric);  // an unknown metric fails first
  return profile_of(parse_records(records, "records"), metric, problem_filter);
}

double profile_value(const PerformanceProfile& p, std::size_t s, double tau) {
  const auto it = std::upper_bound(p.taus.begin(), p.taus.end(), tau);
  if (it == p.taus.begin()) return 0.0;
  return p.rho.at(s).at(static_cast<std::size_t>(it - p.taus.begin()) - 1);
}

bool is_success(const json& record) {
  const auto st = record.find("status");
  const auto ac = record.find("accepted");
  return st != record.end() && ac != record.end() && st->is_string() && ac->is_boolean() &&
         st->get<std::string>() == "converged" && ac->get<bool>();
}

std::map<std::string, SuccessRate> success_rates(const json& records,
                                                 const std::string& problem_filter) {
  return rates_of(parse_records(records, "records"), problem_filter);
}

void validate_bench_results(const json& results) {
  parse_results(results);
}

namespace {

std::string records_csv(const std::vector<Record>& records, const std::vector<Case>& cases) {
  std::map<std::string, const Case*> case_by_name;
  for (const Case& c : cases) case_by_name[c.name] = &c;
  std::ostringstream os;
  os << "case,problem,solver,start,status,accepted,objective_start,objective,psi_total,"
        "real_radius,iterations,objective_evaluations,gradient_evaluations,wall_time_s,"
        "evaluation_time_s,psi_certified_gap,real_radius_certified_ratio,history_length,message\n";
  for (const Record& r : records) {
    const Case* c = is_realization_problem(r.problem) ? case_by_name.at(r.case_name) : nullptr;
    os << csv_field(r.case_name) << "," << csv_field(r.problem) << "," << csv_field(r.solver) << ","
       << csv_field(r.start) << "," << csv_field(r.status) << "," << (r.accepted ? "true" : "false")
       << "," << exact(r.objective_start) << "," << exact(r.objective) << "," << exact(r.psi_total)
       << "," << exact(r.real_radius) << "," << r.iterations << "," << r.objective_evaluations
       << "," << r.gradient_evaluations << "," << exact(r.wall_time_s) << ","
       << exact(r.evaluation_time_s) << "," << exact(psi_gap_of(c, r.psi_total)) << ","
       << exact(radius_ratio_of(c, r.real_radius)) << "," << r.history.size() << ","
       << csv_field(r.message) << "\n";
  }
  return os.str();
}

}  // namespace

std::string bench_results_csv(const json& results) {
  const Results r = parse_results(results);
  return records_csv(r.records, r.cases);
}

const BenchTimingFields& bench_timing_fields() {
  static const BenchTimingFields f{
      {"jobs", "total_time_s", "machine", "resumed_entries", "mpi_ranks"},
      {"wall_time_s", "evaluation_time_s", "median_of", "mpi_rank"},
      {{"riccati", {"equation", "name"}, {"solves", "median_time_s"}},
       {"scaling", {"name", "path", "measure"}, {"median_time_s", "runs"}},
       {"reference",
        {"kind", "case"},
        {"keel_time_s", "keel_solves", "ref_time_s", "ref_solves", "ratio", "speed_goal_met",
         "note"}}}};
  return f;
}

json bench_results_without_timings(const json& results) {
  const BenchTimingFields& f = bench_timing_fields();
  json out = results;
  for (const std::string& k : f.top) out.erase(k);
  if (out.contains("records") && out["records"].is_array()) {
    for (json& r : out["records"]) {
      for (const std::string& k : f.record) r.erase(k);
    }
  }
  for (const BenchTimingSection& section : f.sections) {
    if (!out.contains(section.key) || !out[section.key].is_array()) continue;
    for (json& r : out[section.key]) {
      for (const std::string& k : section.fields) r.erase(k);
    }
  }
  return out;
}

json bench_timings(const json& results) {
  const BenchTimingFields& f = bench_timing_fields();
  json out = json::object();
  for (const std::string& k : f.top) {
    if (results.contains(k)) out[k] = results[k];
  }
  auto pick = [](const json& from, const std::vector<std::string>& ids,
                 const std::vector<std::string>& keys) {
    json row = json::object();
    for (const std::vector<std::string>* list : {&ids, &keys}) {
      for (const std::string& k : *list) {
        if (from.contains(k)) row[k] = from[k];
      }
    }
    return row;
  };
  json recs = json::array();
  for (const json& r : results.value("records", json::array())) {
    recs.push_back(pick(r, {"case", "problem", "solver", "start"}, f.record));
  }
  out["records"] = recs;
  for (const BenchTimingSection& section : f.sections) {
    if (!results.contains(section.key) || !results[section.key].is_array()) continue;
    json rows = json::array();
    for (const json& r : results[section.key]) rows.push_back(pick(r, section.ids, section.fields));
    out[section.key] = rows;
  }
  return out;
}

std::map<std::string, std::string> bench_report_files(const json& results) {
  const Results res = parse_results(results);
  const std::vector<Record>& recs = res.records;
  std::map<std::string, std::string> files;
  files["results.json"] = bench_results_without_timings(results).dump(2) + "\n";
  files["timings.json"] = bench_timings(results).dump(2) + "\n";
  files["results.csv"] = records_csv(recs, res.cases);

  std::map<std::string, const Case*> case_by_name;
  for (const Case& c : res.cases) case_by_name[c.name] = &c;
  const std::vector<std::string> kinds = problem_kinds(recs);
  std::size_t successes = 0;
  for (const Record& r : recs) successes += r.success();

  std::ostringstream m;
  m << "# Benchmark report: suite " << res.suite << "\n\n"
    << "| | |\n|---|---|\n"
    << "| suite | " << md(res.suite) << " |\n"
    << "| seed | " << res.seed << " |\n"
    << "| machine | " << md(res.hostname) << ", " << res.cores << " cores, " << md(res.cpu)
    << " |\n"
    << (res.blas.empty() ? std::string() : "| BLAS | " + md(res.blas) + " |\n") << "| commit | "
    << md(res.commit) << " |\n"
    << "| keel version | " << md(res.keel_version) << " |\n"
    << "| jobs (threads) | " << res.jobs << " |\n"
    << "| total time | " << fmt(res.total_time_s) << " s |\n"
    << "| cases / records / successes | " << res.cases.size() << " / " << recs.size() << " / "
    << successes << " |\n\n"
    << "A record is one solver run on one instance, an instance one (case, problem, start). "
       "A run is a **success** when its status is `converged` and its result was accepted by "
       "the independent validation; every other status (max_iterations, max_time, failed, "
       "infeasible, refused, ...) is a failure, and `refused` (the solver declined the "
       "problem) is also counted separately. Objectives are minimized. How to read this "
       "report: docs/benchmarks.md. The data: results.csv (one row per record), results.json "
       "(everything, histories included), profiles.csv.\n\n";

  // Cases.
  m << "## Cases\n\n";
  if (res.cases.empty()) m << "No cases.\n\n";
  for (const Case& c : res.cases) {
    m << "### " << c.name << "\n\nSuite " << md(c.suite) << "; plant order " << c.plant_order
      << (c.has_controller ? ", controller order " + std::to_string(c.controller_order)
                           : std::string(", no controller"))
      << ", " << (c.sample_time > 0.0 ? "discrete, h = " + fmt(c.sample_time) + " s" : "continuous")
      << ".\n\n";
    if (c.realizations.empty()) {
      m << "No realization table.\n\n";
      continue;
    }
    m << "| realization | Psi_total | r_R | Psi / bound - 1 | r_R / bound "
         "|\n|---|---|---|---|---|\n";
    for (const Realization& r : c.realizations) {
      m << "| " << md(r.name) << " | " << fmt(r.psi_total) << " | " << fmt(r.real_radius) << " | "
        << fmt(psi_gap_of(&c, r.psi_total)) << " | " << fmt(radius_ratio_of(&c, r.real_radius))
        << " |\n";
    }
    m << "\n";
    if (c.has_bounds) m << md(studies::bounds_text(c.bounds)) << " (docs/certificates.md).\n\n";
  }

  // Certified gaps: the best accepted result per case and realization problem against the
  // bounds over all realizations.
  {
    std::ostringstream g;
    std::size_t rows = 0;
    for (const Case& c : res.cases) {
      if (!c.has_bounds) continue;
      for (const std::string& kind : kinds) {
        if (!is_realization_problem(kind)) continue;
        double best_psi = kInf, best_rr = 0.0;
        std::size_t accepted = 0;
        for (const Record& r : recs) {
          if (r.case_name != c.name || r.problem != kind || !r.accepted) continue;
          ++accepted;
          if (std::isfinite(r.psi_total)) best_psi = std::min(best_psi, r.psi_total);
          if (std::isfinite(r.real_radius)) best_rr = std::max(best_rr, r.real_radius);
        }
        if (accepted == 0) continue;
        ++rows;
        g << "| " << md(c.name) << " | " << md(kind) << " | " << accepted << " | "
          << fmt(c.psi_bound) << " | " << fmt(best_psi) << " | " << fmt(psi_gap_of(&c, best_psi))
          << " | " << fmt(c.radius_bound) << " | " << fmt(best_rr) << " | "
          << fmt(radius_ratio_of(&c, best_rr)) << " |\n";
      }
    }
    if (rows > 0) {
      m << "## Certified gaps\n\n"
           "Best accepted result per case and realization problem against the bounds over every "
           "realization of the controller (docs/certificates.md): Psi_total / bound - 1 (0 = no "
           "realization can do better) and r_R / bound (1 = optimal).\n\n"
           "| case | problem | accepted runs | Psi bound | best Psi_total | Psi / bound - 1 | "
           "r_R bound | best r_R | r_R / bound |\n|---|---|---|---|---|---|---|---|---|\n"
        << g.str() << "\n";
    }
  }

  // Solvers by problem kind.
  m << "## Solvers by problem\n\n";
  if (kinds.empty()) m << "No records.\n\n";
  for (const std::string& kind : kinds) {
    std::set<std::tuple<std::string, std::string>> inst;
    std::vector<std::string> kind_cases;
    std::map<std::string, std::vector<const Record*>> by_solver;
    for (const Record& r : recs) {
      if (r.problem != kind) continue;
      inst.insert({r.case_name, r.start});
      if (std::find(kind_cases.begin(), kind_cases.end(), r.case_name) == kind_cases.end()) {
        kind_cases.push_back(r.case_name);
      }
      by_solver[r.solver].push_back(&r);
    }
    const std::map<std::string, SuccessRate> rates = rates_of(recs, kind);
    m << "### " << md(kind) << "\n\n"
      << inst.size() << " instances (case x start) on " << kind_cases.size() << " case"
      << (kind_cases.size() == 1 ? "" : "s") << ", " << unsolved_instances(recs, kind)
      << " solved by no solver.\n\n"
      << "| solver | successes / attempts | rate | refused | median time of successes (s) | "
         "median evaluations of successes | other outcomes |\n"
         "|---|---|---|---|---|---|---|\n";
    for (const auto& [solver, list] : by_solver) {
      const SuccessRate& sr = rates.at(solver);
      std::vector<double> times, evals;
      std::map<std::string, std::size_t> other;
      for (const Record* r : list) {
        if (r->success()) {
          times.push_back(r->wall_time_s);
          evals.push_back(static_cast<double>(r->objective_evaluations));
        } else {
          ++other[r->status + (r->status == "converged" ? " (rejected)" : "")];
        }
      }
      std::string outcomes;
      for (const auto& [status, n] : other) {
        outcomes += (outcomes.empty() ? "" : ", ") + status + " " + std::to_string(n);
      }
      m << "| " << md(solver) << " | " << sr.successes << " / " << sr.attempts << " | "
        << percent(sr.successes, sr.attempts) << " | " << sr.refused << " | "
        << fmt(median(times), 3) << " | " << fmt(median(evals), 4) << " | "
        << (outcomes.empty() ? "-" : md(outcomes)) << " |\n";
    }
    m << "\nBest objective found per case (lowest objective of an accepted run, any status; "
         "**bold** = best of the solvers):\n\n| solver |";
    for (const std::string& c : kind_cases) m << " " << md(c) << " |";
    m << "\n|---|";
    for (std::size_t i = 0; i < kind_cases.size(); ++i) m << "---|";
    m << "\n";
    std::map<std::string, std::map<std::string, double>> best;  // solver -> case -> objective
    std::map<std::string, double> best_case;
    for (const Record& r : recs) {
      if (r.problem != kind || !r.accepted || !std::isfinite(r.objective)) continue;
      auto [it, fresh] = best[r.solver].emplace(r.case_name, r.objective);
      if (!fresh) it->second = std::min(it->second, r.objective);
      auto [bc, fresh_case] = best_case.emplace(r.case_name, r.objective);
      if (!fresh_case) bc->second = std::min(bc->second, r.objective);
    }
    for (const auto& entry : by_solver) {
      const std::string& solver = entry.first;
      m << "| " << md(solver) << " |";
      for (const std::string& c : kind_cases) {
        const auto s = best.find(solver);
        const bool has = s != best.end() && s->second.count(c);
        if (!has) {
          m << " - |";
          continue;
        }
        const double v = s->second.at(c);
        const bool top = v == best_case.at(c);
        m << " " << (top ? "**" : "") << fmt(v, 6) << (top ? "**" : "") << " |";
      }
      m << "\n";
    }
    m << "\n";
  }

  // Performance profiles.
  std::vector<ProfilePanel> panels;
  if (!recs.empty()) {
    std::vector<std::string> sets{""};
    if (kinds.size() > 1) sets.insert(sets.end(), kinds.begin(), kinds.end());
    for (const std::string& f : sets) {
      panels.push_back({f.empty() ? kAllProblems : f, profile_of(recs, "wall_time_s", f),
                        profile_of(recs, "objective_evaluations", f), unsolved_instances(recs, f)});
    }
  }
  std::ostringstream pcsv;
  pcsv << "metric,problems,solver,instances,tau,rho\n";
  for (const ProfilePanel& panel : panels) {
    for (const PerformanceProfile* p : {&panel.time, &panel.evaluations}) {
      const char* metric = p == &panel.time ? "wall_time_s" : "objective_evaluations";
      for (std::size_t s = 0; s < p->solvers.size(); ++s) {
        for (std::size_t i = 0; i < p->taus.size(); ++i) {
          pcsv << metric << "," << csv_field(panel.problems) << "," << csv_field(p->solvers[s])
               << "," << p->instances << "," << exact(p->taus[i]) << "," << exact(p->rho[s][i])
               << "\n";
        }
      }
    }
  }
  files["profiles.csv"] = pcsv.str();

  m << "## Performance profiles\n\n";
  std::ostringstream script;
  script << "# keel bench report plots; data inline. Redraw: gnuplot plots.gp\n";
  const SolverStyles styles = solver_styles(recs, script);
  std::vector<std::string> pngs;
  if (panels.empty()) {
    m << "No records, no profiles.\n\n";
  } else {
    m << "Dolan & More (2002): on each instance every successful solver's cost is divided by "
         "the best solver's cost there; rho_s(tau) is the fraction of all instances on which "
         "solver s succeeded within a factor tau of the best. rho_s(1) is the fraction it won "
         "(ties count for each), the right end the fraction it solved at all; instances no "
         "solver solved count in the denominator. Costs below 1e-6 s / 1 evaluation are raised "
         "to that floor. The first panel pools all problems, the others (if any) take one "
         "problem kind each. Data: profiles.csv.\n\n"
         "![performance profile, wall time](profile_time.png)\n\n"
         "![performance profile, objective evaluations](profile_evaluations.png)\n\n"
         "All problems: rho_s at tau = 1 (wins), 2, 10 and at the end (solved).\n\n"
         "| solver | time: 1 | 2 | 10 | end | evaluations: 1 | 2 | 10 | end |\n"
         "|---|---|---|---|---|---|---|---|---|\n";
    const ProfilePanel& all = panels.front();
    for (std::size_t s = 0; s < all.time.solvers.size(); ++s) {
      m << "| " << md(all.time.solvers[s]) << " |";
      for (const PerformanceProfile* p : {&all.time, &all.evaluations}) {
        for (double tau : {1.0, 2.0, 10.0, kInf})
          m << " " << fmt(profile_value(*p, s, tau), 3) << " |";
      }
      m << "\n";
    }
    m << "\n";
    profile_plot(script, panels, true, "profile_time.png", styles);
    profile_plot(script, panels, false, "profile_evaluations.png", styles);
    pngs.push_back("profile_time.png");
    pngs.push_back("profile_evaluations.png");
  }

  // Convergence: the first instance with a history of each problem kind.
  m << "## Convergence\n\n";
  std::vector<const Record*> shown;  // one record per chosen instance
  for (const std::string& kind : kinds) {
    if (shown.size() >= kMaxConvergencePanels) break;
    for (const Record& r : recs) {
      if (r.problem == kind && !thin(r.history).empty()) {
        shown.push_back(&r);
        break;
      }
    }
  }
  if (shown.empty()) {
    m << "No record has a history; no convergence plot.\n\n";
  } else {
    const auto [cols, rows] = layout(shown.size());
    script << "set terminal pngcairo size " << 640 * cols << "," << 460 * rows
           << " noenhanced font ',10'\nset output 'convergence.png'\nset multiplot layout " << rows
           << "," << cols
           << " title 'best objective so far against objective evaluations'\nset grid\n"
              "set key top right\nset xlabel 'objective evaluations'\n"
              "set ylabel 'best objective so far'\n";
    m << "Best-so-far objective against the number of objective evaluations, every solver, "
         "on the first instance of each problem kind (at most "
      << kMaxConvergencePanels << "; histories thinned to at most " << kMaxHistoryPoints
      << " points; log scale when every value is positive):\n\n";
    for (std::size_t k = 0; k < shown.size(); ++k) {
      const Record& pick = *shown[k];
      m << "- " << md(instance_label(pick)) << "\n";
      struct Curve {
        std::string title;
        std::size_t style;
        std::vector<std::pair<double, double>> xy;
      };
      std::vector<Curve> curves;
      bool positive = true;
      for (const Record& r : recs) {
        if (r.case_name != pick.case_name || r.problem != pick.problem || r.start != pick.start) {
          continue;
        }
        std::vector<std::pair<double, double>> xy = thin(r.history);
        if (xy.empty()) continue;
        for (const auto& pt : xy) positive = positive && pt.second > 0.0;
        curves.push_back(
            {r.solver + (r.success() ? "" : " (" + r.status + ")"), styles.at(r.solver), xy});
      }
      script << (positive ? "set logscale y\n" : "unset logscale y\n") << "set title "
             << gp(instance_label(pick)) << "\n";
      for (std::size_t c = 0; c < curves.size(); ++c) {
        datablock(script, block_name("C", k, c), curves[c].xy);
      }
      script << "plot ";
      for (std::size_t c = 0; c < curves.size(); ++c) {
        script << (c ? ", " : "") << "$C" << k << "_" << c << " u 1:2 w l lt " << curves[c].style
               << " t " << gp(curves[c].title);
      }
      script << "\n";
    }
    script << "unset multiplot\nunset logscale y\n";
    m << "\n![convergence](convergence.png)\n\n";
    pngs.push_back("convergence.png");
  }

  // Scaling against the controller order.
  m << "## Scaling with the controller order\n\n";
  std::map<long long, std::vector<const Record*>> by_order;  // successes with a controller only
  for (const Record& r : recs) {
    const Case* c = case_by_name.at(r.case_name);
    if (r.success() && c->has_controller) by_order[c->controller_order].push_back(&r);
  }
  if (by_order.empty()) {
    m << "No successes on a case with a controller, no scaling data.\n\n";
  } else {
    m << "Successes of all solvers by controller order (medians over the runs):\n\n"
         "| controller order | cases | successes | median time per evaluation (s) | median time "
         "per solve (s) |\n|---|---|---|---|---|\n";
    for (const auto& [order, list] : by_order) {
      std::set<std::string> cs;
      std::vector<double> per_eval, per_solve;
      for (const Record* r : list) {
        cs.insert(r->case_name);
        per_eval.push_back(r->evaluation_time_s);
        per_solve.push_back(r->wall_time_s);
      }
      m << "| " << order << " | " << cs.size() << " | " << list.size() << " | "
        << fmt(median(per_eval), 3) << " | " << fmt(median(per_solve), 3) << " |\n";
    }
    m << "\n";
    if (by_order.size() < 2) {
      m << "Only one controller order (" << by_order.begin()->first
        << ") among the successes, so no scaling plot; a suite with several orders (random) "
           "gives one.\n\n";
    } else {
      // Per solver: (order, median) of the positive values, one block per metric.
      std::set<std::string> solvers;
      for (const auto& entry : by_order) {
        for (const Record* r : entry.second) solvers.insert(r->solver);
      }
      script << "set terminal pngcairo size 1280,480 noenhanced font ',10'\n"
                "set output 'scaling.png'\nset multiplot layout 1,2 title 'cost against the "
                "controller order (medians of successes)'\nset logscale xy\nset grid\n"
                "set key top left\nset xlabel 'controller order'\n";
      const long long lo = by_order.begin()->first, hi = by_order.rbegin()->first;
      script << "set xrange [" << std::max(0.5, 0.8 * static_cast<double>(lo)) << ":"
             << 1.25 * static_cast<double>(hi) << "]\nset format y '%g'\nset xtics (";
      for (auto it = by_order.begin(); it != by_order.end(); ++it) {
        script << (it == by_order.begin() ? "" : ", ") << it->first;
      }
      script << ")\n";
      for (int metric = 0; metric < 2; ++metric) {
        script << "set title "
               << gp(metric == 0 ? "time per objective evaluation" : "time per solve")
               << "\nset ylabel 's'\n";
        std::vector<std::string> names;
        std::size_t b = 0;
        for (const std::string& s : solvers) {
          std::vector<std::pair<double, double>> xy;
          for (const auto& [order, list] : by_order) {
            std::vector<double> v;
            for (const Record* r : list) {
              const double x = metric == 0 ? r->evaluation_time_s : r->wall_time_s;
              if (r->solver == s && x > 0.0) v.push_back(x);
            }
            const double med = median(v);
            if (std::isfinite(med)) xy.push_back({static_cast<double>(order), med});
          }
          if (xy.empty()) continue;
          datablock(script, block_name("S", metric, b++), xy);
          names.push_back(s);
        }
        if (names.empty()) {
          // Nothing positive to draw on log axes: an empty panel that says so.
          script << "set label 1 'no positive timings' at graph 0.5,0.5 center\n"
                    "set yrange [1e-6:1]\nplot 1/0 notitle\nunset label 1\nset autoscale y\n";
          continue;
        }
        script << "plot ";
        for (std::size_t i = 0; i < names.size(); ++i) {
          script << (i ? ", " : "") << "$S" << metric << "_" << i << " u 1:2 w lp lt "
                 << styles.at(names[i]) << " pt 7 t " << gp(names[i]);
        }
        script << "\n";
      }
      script << "unset multiplot\nunset logscale xy\nset xtics autofreq\nset format y\n";
      m << "![scaling](scaling.png)\n\n";
      pngs.push_back("scaling.png");
    }
  }

  m << "---\n\nTotal time of the run: " << fmt(res.total_time_s) << " s with " << res.jobs << " job"
    << (res.jobs == 1 ? "" : "s") << " on " << md(res.hostname) << " (commit " << md(res.commit)
    << ").\n";
  files["report.md"] = m.str();

  if (!pngs.empty()) {
    files["plots.gp"] = script.str();
    studies::render_gnuplot(files, "plots.gp", pngs);
  }
  return files;
}

}  // namespace keel::bench
