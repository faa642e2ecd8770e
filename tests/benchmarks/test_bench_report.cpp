// The benchmark report writer: performance profiles worked out by hand from the Dolan-More
// definition, their invariances, success rates, the report's files and CSV, and the one-line
// errors for malformed results.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/error.hpp"
#include "benchmarks/bench_report.hpp"

namespace keel::bench {
namespace {

using json = nlohmann::json;

// A record with the runner's keys; a success unless status/accepted say otherwise.
json record(const std::string& case_name, const std::string& problem, const std::string& solver,
            const std::string& start, const std::string& status, bool accepted, double wall,
            long long evals) {
  const bool ok = status == "converged" && accepted;
  return {{"case", case_name},
          {"problem", problem},
          {"solver", solver},
          {"start", start},
          {"status", status},
          {"message", status},
          {"accepted", accepted},
          {"objective_start", 10.0},
          {"objective", ok ? json(1.0) : json(nullptr)},
          {"psi_total", ok ? json(2.0) : json(nullptr)},
          {"real_radius", ok ? json(0.5) : json(nullptr)},
          {"iterations", evals / 2},
          {"objective_evaluations", evals},
          {"gradient_evaluations", evals / 2},
          {"wall_time_s", wall},
          {"evaluation_time_s", evals > 0 ? json(wall / static_cast<double>(evals)) : json()},
          {"history", json::array({10.0, 5.0, 1.0})}};
}

json success(const std::string& start, const std::string& solver, double wall, long long evals,
             const std::string& case_name = "c1", const std::string& problem = "min-psi") {
  return record(case_name, problem, solver, start, "converged", true, wall, evals);
}

json results_with(const json& cases, const json& records) {
  return {{"suite", "test-suite"},
          {"seed", 1},
          {"jobs", 2},
          {"total_time_s", 12.5},
          {"machine", {{"hostname", "testhost"}, {"cores", 2}, {"cpu", "test cpu"}}},
          {"commit", "abc1234"},
          {"keel_version", "0.1"},
          {"cases", cases},
          {"records", records}};
}

json test_case(const std::string& name, int controller_order) {
  return {{"name", name},
          {"suite", "s"},
          {"controller_order", controller_order},
          {"plant_order", 4},
          {"sample_time", 0.0},
          {"realizations",
           json::array({{{"name", "TF"}, {"psi_total", 1.6e8}, {"real_radius", 4e-6}},
                        {{"name", "modal"}, {"psi_total", nullptr}, {"real_radius", 0.1}}})},
          {"bounds",
           {{"psi_lower_bound", 50.0},
            {"psi_lower_bound_note", ""},
            {"real_radius_upper_bound", 0.5},
            {"real_radius_upper_bound_note", ""},
            {"real_radius_bound_point", 0.0}}}};
}

// Three solvers A, B, C on four instances p1..p4 (case c1, problem min-psi, starts p1..p4):
//   p1: A 1 s / 10 ev,  B 2 s / 10 ev,   C 4 s / 40 ev
//   p2: A 3 s / 30 ev,  B fails (max_iterations, 1.5 s / 5 ev),  C 6 s / 15 ev
//   p3: A converged but rejected (0.5 s / 5 ev),  B 1 s / 20 ev,  C 1.5 s / 50 ev
//   p4: nobody: A failed, B refused (0 s), C infeasible
// The failures are cheaper than the successes, so counting one would change the profile.
json hand_records() {
  return json::array({success("p1", "A", 1.0, 10), success("p1", "B", 2.0, 10),
                      success("p1", "C", 4.0, 40), success("p2", "A", 3.0, 30),
                      record("c1", "min-psi", "B", "p2", "max_iterations", true, 1.5, 5),
                      success("p2", "C", 6.0, 15),
                      record("c1", "min-psi", "A", "p3", "converged", false, 0.5, 5),
                      success("p3", "B", 1.0, 20), success("p3", "C", 1.5, 50),
                      record("c1", "min-psi", "A", "p4", "failed", false, 0.1, 3),
                      record("c1", "min-psi", "B", "p4", "refused", true, 0.0, 0),
                      record("c1", "min-psi", "C", "p4", "infeasible", false, 0.2, 4)});
}

TEST(PerformanceProfile, HandWorkedTimeProfile) {
  // Ratios: p1 A 1, B 2, C 4; p2 A 1, C 2; p3 B 1, C 1.5; p4 none.
  // taus {1, 1.5, 2, 4}; rho_A = 2/4 from tau = 1 on; rho_B: 1/4 at 1 and 1.5, 2/4 from 2;
  // rho_C: 0 at 1, 1/4 at 1.5, 2/4 at 2, 3/4 at 4.
  const PerformanceProfile p = performance_profile(hand_records(), "wall_time_s");
  EXPECT_EQ(p.solvers, (std::vector<std::string>{"A", "B", "C"}));
  EXPECT_EQ(p.instances, 4u);
  EXPECT_EQ(p.taus, (std::vector<double>{1.0, 1.5, 2.0, 4.0}));
  ASSERT_EQ(p.rho.size(), 3u);
  EXPECT_EQ(p.rho[0], (std::vector<double>{0.5, 0.5, 0.5, 0.5}));
  EXPECT_EQ(p.rho[1], (std::vector<double>{0.25, 0.25, 0.5, 0.5}));
  EXPECT_EQ(p.rho[2], (std::vector<double>{0.0, 0.25, 0.5, 0.75}));
  // Between and beyond the taus the step function holds its value; below 1 it is 0.
  EXPECT_EQ(profile_value(p, 1, 1.9), 0.25);
  EXPECT_EQ(profile_value(p, 2, 3.99), 0.5);
  EXPECT_EQ(profile_value(p, 2, 1e9), 0.75);
  EXPECT_EQ(profile_value(p, 0, 0.5), 0.0);
}

TEST(PerformanceProfile, HandWorkedEvaluationProfile) {
  // Ratios: p1 A 1, B 1, C 4; p2 A 2, C 1; p3 B 1, C 2.5; p4 none.
  // taus {1, 2, 2.5, 4}; rho_A: 1/4, 2/4, 2/4, 2/4; rho_B 2/4 throughout (tie on p1 counts for
  // both); rho_C: 1/4, 1/4, 2/4, 3/4.
  const PerformanceProfile p = performance_profile(hand_records(), "objective_evaluations");
  EXPECT_EQ(p.taus, (std::vector<double>{1.0, 2.0, 2.5, 4.0}));
  EXPECT_EQ(p.rho[0], (std::vector<double>{0.25, 0.5, 0.5, 0.5}));
  EXPECT_EQ(p.rho[1], (std::vector<double>{0.5, 0.5, 0.5, 0.5}));
  EXPECT_EQ(p.rho[2], (std::vector<double>{0.25, 0.25, 0.5, 0.75}));
}

TEST(PerformanceProfile, InstancesAreCaseProblemStartAndMissingRecordsFail) {
  // Same start and problem on two cases: two instances. Solver B has no record on c2: a failure
  // there. The other problem is filtered out.
  const json recs =
      json::array({success("s", "A", 2.0, 1, "c1"), success("s", "B", 1.0, 1, "c1"),
                   success("s", "A", 1.0, 1, "c2"), success("s", "B", 5.0, 1, "c1", "max-rs"),
                   success("s", "C", 1.0, 1, "c1", "max-rs")});
  const PerformanceProfile p = performance_profile(recs, "wall_time_s", "min-psi");
  EXPECT_EQ(p.instances, 2u);
  EXPECT_EQ(p.solvers, (std::vector<std::string>{"A", "B"}));
  EXPECT_EQ(p.taus, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(p.rho[0], (std::vector<double>{0.5, 1.0}));  // A: c1 ratio 2, c2 ratio 1
  EXPECT_EQ(p.rho[1], (std::vector<double>{0.5, 0.5}));  // B: c1 ratio 1, c2 missing

  // Unfiltered: three instances ((c1, min-psi, s), (c2, min-psi, s), (c1, max-rs, s)).
  const PerformanceProfile all = performance_profile(recs, "wall_time_s");
  EXPECT_EQ(all.instances, 3u);
  EXPECT_EQ(all.solvers, (std::vector<std::string>{"A", "B", "C"}));
  EXPECT_EQ(all.taus, (std::vector<double>{1.0, 2.0, 5.0}));
  EXPECT_EQ(all.rho[1], (std::vector<double>{1.0 / 3, 1.0 / 3, 2.0 / 3}));
  EXPECT_EQ(all.rho[2], (std::vector<double>{1.0 / 3, 1.0 / 3, 1.0 / 3}));

  // Two successes of one solver on one instance: the cheaper counts.
  json dup = recs;
  dup.push_back(success("s", "A", 0.5, 1, "c1"));
  const PerformanceProfile d = performance_profile(dup, "wall_time_s", "min-psi");
  EXPECT_EQ(d.taus, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(d.rho[0], (std::vector<double>{1.0, 1.0}));
  EXPECT_EQ(d.rho[1], (std::vector<double>{0.0, 0.5}));  // B at ratio 1 / 0.5 = 2 on c1
}

TEST(PerformanceProfile, ZeroMetricsAreClampedToTheFloor) {
  EXPECT_EQ(profile_metric_floor("wall_time_s"), 1e-6);
  EXPECT_EQ(profile_metric_floor("objective_evaluations"), 1.0);
  // A took 0 s and 0 evaluations, B 3e-6 s and 4 evaluations: ratios 3e-6 / 1e-6 and 4 / 1.
  const json recs = json::array({success("p", "A", 0.0, 0), success("p", "B", 3e-6, 4)});
  const PerformanceProfile t = performance_profile(recs, "wall_time_s");
  ASSERT_EQ(t.taus.size(), 2u);
  EXPECT_EQ(t.taus[0], 1.0);
  EXPECT_DOUBLE_EQ(t.taus[1], 3.0);
  EXPECT_EQ(t.rho[0], (std::vector<double>{1.0, 1.0}));
  EXPECT_EQ(t.rho[1], (std::vector<double>{0.0, 1.0}));
  const PerformanceProfile e = performance_profile(recs, "objective_evaluations");
  EXPECT_EQ(e.taus, (std::vector<double>{1.0, 4.0}));
  // Both below the floor: a tie.
  const json tie = json::array({success("p", "A", 0.0, 0), success("p", "B", 2e-7, 1)});
  const PerformanceProfile z = performance_profile(tie, "wall_time_s");
  EXPECT_EQ(z.taus, (std::vector<double>{1.0}));
  EXPECT_EQ(z.rho[0], (std::vector<double>{1.0}));
  EXPECT_EQ(z.rho[1], (std::vector<double>{1.0}));
}

TEST(PerformanceProfile, NobodySolvedAnything) {
  const json recs = json::array({record("c1", "min-psi", "A", "p", "failed", false, 1.0, 5),
                                 record("c1", "min-psi", "B", "p", "refused", false, 0.0, 0),
                                 record("c1", "min-psi", "B", "q", "max_time", true, 9.0, 90)});
  const PerformanceProfile p = performance_profile(recs, "wall_time_s");
  EXPECT_EQ(p.instances, 2u);
  EXPECT_EQ(p.taus, (std::vector<double>{1.0}));
  EXPECT_EQ(p.rho, (std::vector<std::vector<double>>{{0.0}, {0.0}}));
  const PerformanceProfile empty = performance_profile(json::array(), "wall_time_s");
  EXPECT_EQ(empty.instances, 0u);
  EXPECT_TRUE(empty.solvers.empty());
  EXPECT_EQ(empty.taus, (std::vector<double>{1.0}));
}

// Random record sets: at most one record per (instance, solver), some missing, some failing.
json random_records(unsigned seed, std::size_t instances, std::size_t solvers,
                    std::vector<std::size_t>* solved_by) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  json recs = json::array();
  solved_by->assign(solvers, 0);
  for (std::size_t p = 0; p < instances; ++p) {
    for (std::size_t s = 0; s < solvers; ++s) {
      const double x = u(rng);
      if (x < 0.1) continue;  // no record
      const std::string name = "solver" + std::to_string(s);
      const double wall = 0.01 + u(rng);
      const auto evals = static_cast<long long>(2 + 100 * u(rng));
      const std::string start = "start" + std::to_string(p % 3);
      const std::string case_name = "case" + std::to_string(p / 3);
      if (x < 0.3) {
        recs.push_back(record(case_name, "min-psi", name, start, "failed", false, wall, evals));
      } else {
        recs.push_back(success(start, name, wall, evals, case_name));
        ++(*solved_by)[s];
      }
    }
  }
  return recs;
}

TEST(PerformanceProfile, MonotoneEndsAtSolvedFractionAndMatchesDefinition) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    std::vector<std::size_t> solved;
    const json recs = random_records(seed, 12, 4, &solved);
    for (const char* metric : {"wall_time_s", "objective_evaluations"}) {
      const PerformanceProfile p = performance_profile(recs, metric);
      ASSERT_EQ(p.instances, 12u);
      ASSERT_EQ(p.taus.front(), 1.0);
      for (std::size_t i = 1; i < p.taus.size(); ++i) ASSERT_LT(p.taus[i - 1], p.taus[i]);
      for (std::size_t s = 0; s < p.solvers.size(); ++s) {
        ASSERT_EQ(p.solvers[s], "solver" + std::to_string(s));
        for (std::size_t i = 1; i < p.taus.size(); ++i) {
          EXPECT_LE(p.rho[s][i - 1], p.rho[s][i]) << seed << " " << metric;
        }
        EXPECT_DOUBLE_EQ(p.rho[s].back(), static_cast<double>(solved[s]) / 12.0);
      }
      // Directly from the definition: t_{p,s}, the per-instance minimum, and the counts.
      std::map<std::string, std::map<std::string, double>> t;  // instance -> solver -> cost
      std::set<std::string> inst;
      for (const json& r : recs) {
        const std::string key = r["case"].get<std::string>() + "/" + r["start"].get<std::string>();
        inst.insert(key);
        if (is_success(r)) t[key][r["solver"].get<std::string>()] = r[metric].get<double>();
      }
      ASSERT_EQ(inst.size(), 12u);
      for (std::size_t i = 0; i < p.taus.size(); ++i) {
        for (std::size_t s = 0; s < p.solvers.size(); ++s) {
          std::size_t count = 0;
          for (const auto& [key, costs] : t) {
            double best = 1e300;
            for (const auto& c : costs) best = std::min(best, c.second);
            const auto it = costs.find(p.solvers[s]);
            if (it != costs.end() && it->second / best <= p.taus[i]) ++count;
          }
          EXPECT_EQ(p.rho[s][i], static_cast<double>(count) / 12.0) << seed;
        }
      }
    }
  }
}

TEST(PerformanceProfile, InvariantUnderScalingTheMetric) {
  for (unsigned seed = 1; seed <= 10; ++seed) {
    std::vector<std::size_t> solved;
    const json recs = random_records(seed, 9, 3, &solved);
    json scaled = recs;
    for (json& r : scaled) {
      r["wall_time_s"] = 1000.0 * r["wall_time_s"].get<double>();
      r["objective_evaluations"] = 7 * r["objective_evaluations"].get<long long>();
    }
    for (const char* metric : {"wall_time_s", "objective_evaluations"}) {
      const PerformanceProfile a = performance_profile(recs, metric);
      const PerformanceProfile b = performance_profile(scaled, metric);
      ASSERT_EQ(a.solvers, b.solvers);
      ASSERT_EQ(a.instances, b.instances);
      ASSERT_EQ(a.taus.size(), b.taus.size()) << seed << " " << metric;
      for (std::size_t i = 0; i < a.taus.size(); ++i) {
        EXPECT_NEAR(a.taus[i], b.taus[i], 1e-12 * a.taus[i]);
      }
      EXPECT_EQ(a.rho, b.rho) << seed << " " << metric;
    }
  }
}

TEST(SuccessRates, CountsAttemptsSuccessesAndRefusals) {
  const auto rates = success_rates(hand_records());
  ASSERT_EQ(rates.size(), 3u);
  EXPECT_EQ(rates.at("A").attempts, 4u);
  EXPECT_EQ(rates.at("A").successes, 2u);  // converged but rejected is not a success
  EXPECT_EQ(rates.at("A").refused, 0u);
  EXPECT_EQ(rates.at("B").attempts, 4u);
  EXPECT_EQ(rates.at("B").successes, 2u);
  EXPECT_EQ(rates.at("B").refused, 1u);
  EXPECT_EQ(rates.at("C").successes, 3u);
  EXPECT_DOUBLE_EQ(rates.at("C").rate(), 0.75);
  EXPECT_EQ(SuccessRate{}.rate(), 0.0);
  EXPECT_TRUE(success_rates(hand_records(), "max-rs").empty());
  EXPECT_FALSE(is_success(record("c", "p", "s", "x", "converged", false, 1.0, 1)));
  EXPECT_FALSE(is_success(record("c", "p", "s", "x", "max_iterations", true, 1.0, 1)));
  EXPECT_TRUE(is_success(record("c", "p", "s", "x", "converged", true, 1.0, 1)));
}

// A quoting-aware CSV reader (RFC 4180): records of fields; quoted fields may hold commas,
// doubled quotes and line breaks.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, any = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
      any = true;
    } else if (c == ',') {
      row.push_back(field);
      field.clear();
      any = true;
    } else if (c == '\n') {
      row.push_back(field);
      rows.push_back(row);
      row.clear();
      field.clear();
      any = false;
    } else {
      field += c;
      any = true;
    }
  }
  EXPECT_FALSE(quoted) << "unterminated quote";
  if (any) {
    row.push_back(field);
    rows.push_back(row);
  }
  return rows;
}

// Two cases (controller orders 2 and 4), two problems, three solvers; one awkward message.
json full_results() {
  json recs = json::array();
  for (const char* c : {"c1", "c2"}) {
    for (const char* problem : {"min-psi", "max-rs"}) {
      for (const char* start : {"identity", "schur-qr"}) {
        const double scale = std::string(c) == "c2" ? 4.0 : 1.0;
        recs.push_back(success(start, "nlopt:slsqp", 0.01 * scale, 20, c, problem));
        recs.push_back(success(start, "ipopt", 0.03 * scale, 12, c, problem));
        recs.push_back(record(c, problem, "ceres", start, "refused", false, 0.0, 0));
      }
    }
  }
  recs[0]["message"] = "stopped: \"ftol\" reached, 3 steps\nsecond line";
  recs[1]["history"] = json::array({8.0, nullptr, 4.0, 2.0, 2.0, 1.0});
  json long_history = json::array();
  for (int i = 0; i < 5000; ++i) long_history.push_back(1.0 + 1000.0 / (1.0 + i));
  recs[0]["history"] = long_history;
  return results_with(json::array({test_case("c1", 2), test_case("c2", 4)}), recs);
}

TEST(BenchReport, WritesEveryFileAndTheCsvParsesBack) {
  const json res = full_results();
  const auto files = bench_report_files(res);
  for (const char* f :
       {"report.md", "results.json", "timings.json", "results.csv", "profiles.csv", "plots.gp",
        "profile_time.png", "profile_evaluations.png", "convergence.png", "scaling.png"}) {
    ASSERT_TRUE(files.count(f)) << f;
    EXPECT_FALSE(files.at(f).empty()) << f;
  }
  for (const char* png :
       {"profile_time.png", "profile_evaluations.png", "convergence.png", "scaling.png"}) {
    EXPECT_EQ(files.at(png).substr(0, 4), "\x89PNG") << png;
  }
  // results.json: everything but the timing fields; timings.json: those fields alone.
  const json det = json::parse(files.at("results.json")), t = json::parse(files.at("timings.json"));
  EXPECT_EQ(det, bench_results_without_timings(res));
  EXPECT_EQ(t, bench_timings(res));
  EXPECT_FALSE(det.contains("total_time_s"));
  EXPECT_FALSE(det["records"][0].contains("wall_time_s"));
  EXPECT_EQ(t["total_time_s"], res["total_time_s"]);
  EXPECT_EQ(t["records"][0]["wall_time_s"], res["records"][0]["wall_time_s"]);

  // results.csv: a header and one record per result, 19 fields each, values round-trip; the
  // certified gaps are psi_total / 50 - 1 and real_radius / 0.5 (the cases' bounds).
  const auto rows = parse_csv(files.at("results.csv"));
  const json& recs = res["records"];
  ASSERT_EQ(rows.size(), recs.size() + 1);
  ASSERT_EQ(rows[0].size(), 19u);
  EXPECT_EQ(rows[0][0], "case");
  EXPECT_EQ(rows[0][15], "psi_certified_gap");
  EXPECT_EQ(rows[0][16], "real_radius_certified_ratio");
  EXPECT_EQ(rows[0][18], "message");
  int gaps = 0;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const auto& row = rows[i + 1];
    ASSERT_EQ(row.size(), 19u) << i;
    const json& r = recs[i];
    EXPECT_EQ(row[0], r["case"].get<std::string>());
    EXPECT_EQ(row[2], r["solver"].get<std::string>());
    EXPECT_EQ(row[4], r["status"].get<std::string>());
    EXPECT_EQ(row[5], r["accepted"].get<bool>() ? "true" : "false");
    EXPECT_EQ(row[7].empty(), r["objective"].is_null());
    if (!row[7].empty()) {
      EXPECT_EQ(std::strtod(row[7].c_str(), nullptr), r["objective"].get<double>());
    }
    EXPECT_EQ(std::strtod(row[13].c_str(), nullptr), r["wall_time_s"].get<double>());
    EXPECT_EQ(std::stoll(row[11]), r["objective_evaluations"].get<long long>());
    EXPECT_EQ(std::stoul(row[17]), r["history"].size());
    EXPECT_EQ(row[18], r["message"].get<std::string>());
    EXPECT_EQ(row[15].empty(), !r["psi_total"].is_number()) << i;
    if (r["psi_total"].is_number()) {
      EXPECT_DOUBLE_EQ(std::strtod(row[15].c_str(), nullptr),
                       r["psi_total"].get<double>() / 50 - 1);
      ++gaps;
    }
    if (r["real_radius"].is_number()) {
      EXPECT_DOUBLE_EQ(std::strtod(row[16].c_str(), nullptr), r["real_radius"].get<double>() / 0.5);
    }
  }
  EXPECT_GT(gaps, 0);
  EXPECT_NE(files.at("report.md").find("## Certified gaps"), std::string::npos);
  EXPECT_EQ(bench_results_csv(res), files.at("results.csv"));

  // profiles.csv: the all-problems profiles and one per problem kind, each row as computed.
  const auto prow = parse_csv(files.at("profiles.csv"));
  std::size_t expected_rows = 1;
  for (const char* metric : {"wall_time_s", "objective_evaluations"}) {
    for (const std::string& filter :
         {std::string(), std::string("min-psi"), std::string("max-rs")}) {
      const PerformanceProfile p = performance_profile(recs, metric, filter);
      expected_rows += p.solvers.size() * p.taus.size();
      bool found = false;
      for (const auto& row : prow) {
        if (row[0] == metric && row[1] == (filter.empty() ? "(all)" : filter) &&
            row[2] == p.solvers[1] && std::strtod(row[4].c_str(), nullptr) == p.taus.back()) {
          EXPECT_EQ(std::strtod(row[5].c_str(), nullptr), p.rho[1].back());
          EXPECT_EQ(std::stoul(row[3]), p.instances);
          found = true;
        }
      }
      EXPECT_TRUE(found) << metric << " " << filter;
    }
  }
  EXPECT_EQ(prow.size(), expected_rows);

  const std::string& md = files.at("report.md");
  for (const char* s :
       {"test-suite", "abc1234", "testhost", "12.5 s", "### c1", "### c2",
        "| TF | 1.6e+08 | 4e-06 |", "### min-psi", "### max-rs", "| ceres | 0 / 4 | 0% | 4 |",
        "| nlopt:slsqp | 4 / 4 | 100% | 0 |", "![performance profile, wall time](profile_time.png)",
        "![performance profile, objective evaluations](profile_evaluations.png)",
        "![convergence](convergence.png)", "![scaling](scaling.png)",
        "Total time of the run: 12.5 s"}) {
    EXPECT_NE(md.find(s), std::string::npos) << s;
  }
}

TEST(BenchReport, OneControllerOrderGivesANoteInsteadOfTheScalingPlot) {
  json res = full_results();
  res["cases"][1]["controller_order"] = 2;
  const auto files = bench_report_files(res);
  EXPECT_FALSE(files.count("scaling.png"));
  EXPECT_NE(files.at("report.md").find("Only one controller order (2)"), std::string::npos);
  EXPECT_EQ(files.at("profile_time.png").substr(0, 4), "\x89PNG");
}

TEST(BenchReport, NoRecordsGivesNotesAndNoPlots) {
  const auto files = bench_report_files(results_with(json::array(), json::array()));
  for (const char* f : {"profile_time.png", "convergence.png", "scaling.png", "plots.gp"}) {
    EXPECT_FALSE(files.count(f)) << f;
  }
  EXPECT_EQ(parse_csv(files.at("results.csv")).size(), 1u);
  EXPECT_NE(files.at("report.md").find("No records"), std::string::npos);
}

TEST(BenchReport, MalformedInputNamesTheField) {
  struct Bad {
    void (*mutate)(json&);
    const char* message;
  };
  const std::vector<Bad> bad = {
      {[](json& r) { r = json::array(); }, "results: expected an object, got array"},
      {[](json& r) { r.erase("suite"); }, "results.suite: missing"},
      {[](json& r) { r["seed"] = "one"; }, "results.seed: expected an integer >= 0, got string"},
      {[](json& r) { r["total_time_s"] = -2.0; },
       "results.total_time_s: expected a finite number >= 0, got -2.0"},
      {[](json& r) { r["machine"].erase("cores"); }, "results.machine.cores: missing"},
      {[](json& r) { r["machine"] = 3; }, "results.machine: expected an object, got number"},
      {[](json& r) { r["cases"] = json::object(); },
       "results.cases: expected an array, got object"},
      {[](json& r) { r["cases"][0].erase("controller_order"); },
       "results.cases[0].controller_order: missing"},
      {[](json& r) { r["cases"][1]["controller_order"] = 2.5; },
       "results.cases[1].controller_order: expected an integer >= 0, got 2.5"},
      {[](json& r) { r["cases"][1]["name"] = "c1"; },
       "results.cases[1].name: duplicate case name 'c1'"},
      {[](json& r) { r["cases"][1]["realizations"][0]["psi_total"] = "big"; },
       "results.cases[1].realizations[0].psi_total: expected a finite number or null, got "
       "string"},
      {[](json& r) { r.erase("records"); }, "results.records: missing"},
      {[](json& r) { r["records"][3].erase("status"); }, "results.records[3].status: missing"},
      {[](json& r) { r["records"][1]["accepted"] = "yes"; },
       "results.records[1].accepted: expected a boolean, got string"},
      {[](json& r) { r["records"][0]["wall_time_s"] = nullptr; },
       "results.records[0].wall_time_s: expected a finite number >= 0, got null"},
      {[](json& r) { r["records"][2]["iterations"] = -3; },
       "results.records[2].iterations: expected an integer >= 0, got -3"},
      {[](json& r) { r["records"][4]["history"][1] = "x"; },
       "results.records[4].history[1]: expected a finite number or null, got string"},
      {[](json& r) { r["records"][4]["history"] = 1.0; },
       "results.records[4].history: expected an array, got number"},
      {[](json& r) { r["records"][5]["case"] = "nope"; },
       "results.records[5].case: 'nope' is not a case in results.cases"},
      {[](json& r) { r["records"][6] = "x"; },
       "results.records[6]: expected an object, got string"},
  };
  for (const Bad& b : bad) {
    json res = full_results();
    b.mutate(res);
    try {
      bench_report_files(res);
      ADD_FAILURE() << "no error for " << b.message;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(std::string(e.what()), b.message);
    }
    EXPECT_THROW(validate_bench_results(res), InvalidArgument) << b.message;
  }
  // The record-level functions name the field relative to the records array.
  json recs = hand_records();
  recs[2].erase("solver");
  try {
    performance_profile(recs, "wall_time_s");
    ADD_FAILURE() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()), "records[2].solver: missing");
  }
  EXPECT_THROW(success_rates(recs), InvalidArgument);
  EXPECT_THROW(performance_profile(hand_records(), "iterations"), InvalidArgument);
  EXPECT_THROW(performance_profile(json::object(), "wall_time_s"), InvalidArgument);
}

}  // namespace
}  // namespace keel::bench
