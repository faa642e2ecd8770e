#include "benchmarks/bench_scaling.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "benchmarks/bench_limits.hpp"
#include "models/large_plants.hpp"
#include "studies/gnuplot.hpp"
#include "synthesis/nyquist.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel::bench {

namespace {

using json = nlohmann::json;

// Median wall time of up to `repetitions` runs of f (1 run when the first takes > 1 s); the last
// run's value.
template <class F>
std::pair<double, double> timed(int repetitions, F&& f, int& runs) {
  std::vector<double> t;
  double value = 0.0;
  for (int r = 0; r < repetitions; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    value = f();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (t.front() > 1.0) break;
  }
  std::sort(t.begin(), t.end());
  runs = static_cast<int>(t.size());
  const std::size_t k = t.size() / 2;
  return {t.size() % 2 ? t[k] : 0.5 * (t[k - 1] + t[k]), value};
}

std::string sci(double v, int digits = 3) {
  std::ostringstream os;
  os << std::setprecision(digits) << v;
  return os.str();
}

}  // namespace

json scaling_benchmark(const ScalingOptions& o) {
  if (o.sizes.empty()) throw InvalidArgument("large suite: no sizes");
  for (Eigen::Index n : o.sizes) {
    if (n < 4) {
      throw InvalidArgument("large suite: size " + std::to_string(n) + ", expected >= 4 states");
    }
  }
  if (o.frequencies < 2) throw InvalidArgument("large suite: frequencies must be >= 2");
  check_repetitions(o.repetitions);
  std::vector<double> w(static_cast<std::size_t>(o.frequencies));
  for (int i = 0; i < o.frequencies; ++i) {
    w[static_cast<std::size_t>(i)] = 1e-3 * std::pow(10.0, 5.0 * i / (o.frequencies - 1));
  }
  json rows = json::array();
  for (const models::LargeLoop& l : models::large_suite_loops(o.sizes, 3)) {
    const SparseClosedLoop sl = form_sparse_closed_loop(l.plant, l.controller);
    const bool dense = l.plant.order() <= std::max(o.dense_limit, o.nyquist_dense_limit);
    const ClosedLoop dl = dense ? to_dense(sl) : ClosedLoop{};
    const StateSpace dp =
        dense ? l.plant.to_dense() : StateSpace::gain(Eigen::MatrixXd::Zero(1, 1));
    auto row = [&](const std::string& path, const std::string& measure, auto&& f) {
      int runs = 0;
      const auto [t, v] = timed(o.repetitions, f, runs);
      rows.push_back({{"family", l.family},
                      {"name", l.name},
                      {"n", l.plant.order()},
                      {"nonzeros", sl.A_cl.nonZeros()},
                      {"path", path},
                      {"measure", measure},
                      {"value", v},
                      {"median_time_s", t},
                      {"runs", runs}});
    };
    row("sparse", "r_R", [&] { return real_stability_radius(sl).radius; });
    if (l.plant.order() <= o.dense_limit) {
      row("dense", "r_R", [&] { return real_stability_radius(dl).radius; });
    }
    row("sparse", "nyquist", [&] { return nyquist_sweep(sl, w).min_abs_det; });
    if (dense && l.plant.order() <= o.nyquist_dense_limit)
      row("dense", "nyquist", [&] { return nyquist_sweep(dp, l.controller, w).min_abs_det; });
  }
  return rows;
}

std::string scaling_markdown(const json& rows, std::map<std::string, std::string>& files) {
  struct Cell {
    double value = std::numeric_limits<double>::quiet_NaN(), time = -1.0;
  };
  // (name) -> (measure, path) -> cell; names in row order.
  std::vector<std::string> names;
  std::map<std::string, std::map<std::string, Cell>> cells;
  std::map<std::string, std::pair<std::string, long>> info;  // name -> (family, n)
  for (const json& r : rows) {
    const std::string name = r.at("name");
    if (!cells.count(name)) names.push_back(name);
    info[name] = {r.at("family").get<std::string>(), r.at("n").get<long>()};
    Cell& c =
        cells[name][r.at("measure").get<std::string>() + "/" + r.at("path").get<std::string>()];
    c.value = r.at("value").get<double>();
    c.time = r.value("median_time_s", -1.0);
  }
  auto t = [&](const std::string& name, const std::string& key) {
    const auto it = cells[name].find(key);
    return it == cells[name].end() || it->second.time < 0 ? std::string("-") : sci(it->second.time);
  };
  std::ostringstream m;
  m << "\n## Scaling: sparse and dense paths\n\n"
       "r_R (real stability radius, controller coefficients) and a Nyquist sweep of det(I + L) "
       "at log-spaced frequencies, on the `large` loops (docs/large-plants.md): the sparse path "
       "(KLU with the controller as a Schur complement, shift-invert Arnoldi for the eigenvalues "
       "near the boundary) and the dense one (full eigen-decomposition, dense LU per frequency) "
       "where it runs. Median wall time in seconds.\n\n"
       "| loop | n | r_R sparse | r_R dense | Nyquist sparse | Nyquist dense | r_R | r_R "
       "sparse/dense - 1 | min abs det sparse/dense - 1 |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& name : names) {
    auto& c = cells[name];
    auto rel = [&](const std::string& measure) {
      const auto s = c.find(measure + "/sparse"), d = c.find(measure + "/dense");
      if (s == c.end() || d == c.end()) return std::string("-");
      return sci((s->second.value - d->second.value) / d->second.value, 2);
    };
    m << "| " << name << " | " << info[name].second << " | " << t(name, "r_R/sparse") << " | "
      << t(name, "r_R/dense") << " | " << t(name, "nyquist/sparse") << " | "
      << t(name, "nyquist/dense") << " | " << sci(c["r_R/sparse"].value, 6) << " | " << rel("r_R")
      << " | " << rel("nyquist") << " |\n";
  }
  // Where the sparse path wins, and its growth per decade, per family and measure.
  std::ostringstream plot, csv;
  csv << "family,name,n,measure,path,value,median_time_s\n";
  for (const json& r : rows) {
    csv << r.at("family").get<std::string>() << "," << r.at("name").get<std::string>() << ","
        << r.at("n") << "," << r.at("measure").get<std::string>() << ","
        << r.at("path").get<std::string>() << "," << std::setprecision(12)
        << r.at("value").get<double>() << "," << r.value("median_time_s", -1.0) << "\n";
  }
  m << "\n";
  std::vector<std::string> series;
  for (const std::string family : {"chain", "heat"}) {
    for (const std::string measure : {"r_R", "nyquist"}) {
      std::vector<std::pair<long, Cell>> sp, de;
      for (const std::string& name : names) {
        if (info[name].first != family) continue;
        if (cells[name].count(measure + "/sparse"))
          sp.push_back({info[name].second, cells[name][measure + "/sparse"]});
        if (cells[name].count(measure + "/dense"))
          de.push_back({info[name].second, cells[name][measure + "/dense"]});
      }
      if (sp.empty()) continue;
      std::string wins = "not at any size measured";
      for (const auto& entry : sp) {
        const long n = entry.first;
        const Cell& c = entry.second;
        const auto d = std::find_if(de.begin(), de.end(), [&](auto& x) { return x.first == n; });
        if (d == de.end()) {
          wins = "from n = " + std::to_string(n) + " at the latest (no dense run there)";
          break;
        }
        if (c.time >= 0 && d->second.time >= 0 && c.time < d->second.time) {
          wins = "from n = " + std::to_string(n) + " (" + sci(d->second.time / c.time, 3) +
                 "x faster there)";
          break;
        }
      }
      m << "- " << family << ", " << (measure == "r_R" ? "r_R" : "Nyquist") << ": the sparse path "
        << "wins " << wins;
      if (sp.size() >= 2 && sp.front().second.time > 0 && sp.back().second.time > 0) {
        const double decades = std::log10(static_cast<double>(sp.back().first) / sp.front().first);
        const double slope =
            std::log10(sp.back().second.time / sp.front().second.time) / std::max(decades, 1e-12);
        m << "; sparse time grows as n^" << sci(slope, 2) << " from n = " << sp.front().first
          << " to " << sp.back().first;
      }
      m << ".\n";
      for (const auto* s : {&sp, &de}) {
        if (s->empty()) continue;
        const std::string label = family + " " + (measure == "r_R" ? "r_R" : "Nyquist") +
                                  (s == &sp ? " sparse" : " dense");
        plot << "$S" << series.size() << " << EOD\n";
        for (const auto& [n, c] : *s) {
          if (c.time > 0) plot << n << " " << c.time << "\n";
        }
        plot << "EOD\n";
        series.push_back(label);
      }
    }
  }
  std::ostringstream gp;
  gp << "# keel bench large: scaling plot; data inline. Redraw: gnuplot scaling.gp\n"
     << plot.str()
     << "set terminal pngcairo size 760,520 noenhanced font ',10'\nset output 'scaling.png'\n"
        "set logscale xy\nset xlabel 'plant states n'\nset ylabel 'median wall time, s'\n"
        "set key outside right\nset grid\nplot ";
  for (std::size_t i = 0; i < series.size(); ++i) {
    const bool dense = series[i].find("dense") != std::string::npos;
    gp << (i ? ", " : "") << "$S" << i << " using 1:2 with linespoints lt " << (i / 2 + 1) << " dt "
       << (dense ? 2 : 1) << " pt " << (dense ? 6 : 7) << " title '" << series[i] << "'";
  }
  gp << "\n";
  files["scaling.gp"] = gp.str();
  files["scaling.csv"] = csv.str();
  studies::render_gnuplot(files, "scaling.gp", {"scaling.png"});
  m << "\n![time against plant order, log-log](scaling.png)\n";
  return m.str();
}

}  // namespace keel::bench
