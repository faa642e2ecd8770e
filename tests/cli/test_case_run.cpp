// A new problem defined only by a case file, run end to end through the case runner (issue 7):
// problems/cases/dc_motor_lead.json, the walk-through of docs/add-a-problem.md: a DC-motor
// position loop G(s) = 1/(s (s + 2)) under the lead controller C(s) = 8 (s + 1)/(s + 6) with
// negative feedback.
#include "cli/case_run.hpp"

#include <gtest/gtest.h>

#include <complex>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cli/json_util.hpp"
#include "problems/case_file.hpp"
#include "solvers/registry.hpp"
#include "synthesis/error.hpp"

namespace keel::cli {
namespace {

using cd = std::complex<double>;

// The walk-through's case file (docs/add-a-problem.md), as committed; the sampled variant adds
// "sample_time" and "discretization" to the same text.
std::string motor_case(double sample_time) {
  std::ifstream in(std::string(KEEL_SOURCE_DIR) + "/problems/cases/dc_motor_lead.json");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  if (sample_time > 0.0) {
    const std::size_t at = s.find("\"run\"");
    s.insert(at, "\"sample_time\": " + std::to_string(sample_time) +
                     ", \"discretization\": {\"plant\": \"zoh\", \"controller\": \"tustin\"},\n  ");
  }
  return s;
}

CaseFile write_and_parse(const std::string& text, const std::string& name) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  CaseFileOptions o;
  o.known_solvers = solver_names();
  CaseFile c = parse_case_file(path.string(), o);
  std::filesystem::remove(path);
  return c;
}

TEST(CaseRun, NewProblemFromACaseFileEndToEnd) {
  const CaseFile c = write_and_parse(motor_case(0.0), "keel_test_motor.json");
  const nlohmann::json a = analyze_case(c);
  EXPECT_TRUE(a["closed_loop_stable"].get<bool>());
  EXPECT_EQ(a["controller_order"].get<int>(), 1);
  // The closed-loop characteristic polynomial is s (s + 2)(s + 6) + 8 (s + 1) = s^3 + 8 s^2 +
  // 20 s + 8: rebuild it from the reported poles.
  std::vector<cd> poly{1.0};
  for (const auto& p : a["closed_loop_poles"]) {
    const cd z(p[0].get<double>(), p[1].get<double>());
    std::vector<cd> next(poly.size() + 1, 0.0);
    for (std::size_t i = 0; i < poly.size(); ++i) {
      next[i] += poly[i];
      next[i + 1] -= z * poly[i];
    }
    poly = next;
  }
  const double expected[] = {1, 8, 20, 8};
  ASSERT_EQ(poly.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(std::abs(poly[i] - expected[i]), 0.0, 1e-9) << i;

  const nlohmann::json r = realize_case(c);
  ASSERT_EQ(r["runs"].size(), 1u);
  const nlohmann::json& run = r["runs"][0];
  ASSERT_FALSE(run["best"].is_null());
  const nlohmann::json& b = run["best"];
  // The found realization implements the same connected controller: the file's C(s) =
  // 8 (s + 1)/(s + 6) with feedback_sign -1 applied (keel adds the controller output), -C(s).
  const StateSpace k(matrix_from_json(b["A"]), matrix_from_json(b["B"]), matrix_from_json(b["C"]),
                     matrix_from_json(b["D"]));
  for (const cd s : {cd(0.0, 0.3), cd(-1.0, 2.0), cd(4.0, -1.0)}) {
    const cd expected_k = -8.0 * (s + 1.0) / (s + 6.0);
    EXPECT_LT(std::abs(k.evaluate(s)(0, 0) - expected_k), 1e-9 * std::abs(expected_k));
  }
  // A local search never ends above its starting value.
  double best_start = 1e300;
  for (const auto& x : run["runs"]) {
    if (x["accepted"].get<bool>()) best_start = std::min(best_start, x["psi_start"].get<double>());
  }
  EXPECT_LE(b["psi_total"].get<double>(), best_start * (1 + 1e-12));
}

TEST(CaseRun, TheSameCaseSampled) {
  const CaseFile c = write_and_parse(motor_case(0.05), "keel_test_motor_d.json");
  EXPECT_EQ(c.sample_time, 0.05);
  const nlohmann::json a = analyze_case(c);
  EXPECT_TRUE(a["closed_loop_stable"].get<bool>());
  for (const auto& p : a["closed_loop_poles"]) {
    EXPECT_LT(std::abs(cd(p[0].get<double>(), p[1].get<double>())), 1.0);
  }
  const nlohmann::json r = realize_case(c);
  ASSERT_FALSE(r["runs"][0]["best"].is_null());
}

TEST(CaseRun, CaseWithoutRealizeTaskIsRefused) {
  std::string text = motor_case(0.0);
  text = text.substr(0, text.find("\"run\"")) + "\"run\": [{\"task\": \"analyze\"}]}";
  const CaseFile c = write_and_parse(text, "keel_test_motor_norealize.json");
  EXPECT_THROW(realize_case(c), InvalidArgument);
}

}  // namespace
}  // namespace keel::cli
