// A new problem defined only by a case file, run end to end through the case runner:
// problems/cases/dc_motor_lead.json, the walk-through of docs/add-a-problem.md: a DC-motor
// position loop G(s) = 1/(s (s + 2)) under the lead controller C(s) = 8 (s + 1)/(s + 6) with
// negative feedback.
#include "studies/case_run.hpp"

#include <gtest/gtest.h>

#include <complex>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "base/error.hpp"
#include "models/large_plants.hpp"
#include "problems/case_file.hpp"
#include "require_solvers.hpp"
#include "solvers/registry.hpp"
#include "studies/analyze.hpp"
#include "studies/json_util.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization_bounds.hpp"
#include "synthesis/stability_radius.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace keel::studies {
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
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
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
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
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

// problems/cases/uh60.json through the case runner (`keel analyze FILE`) against the built-in
// table (`keel analyze uh60`, studies/analyze.hpp), continuous loop: the five forms the runner
// builds are five of the built-in's seven, with the same Psi_total, r_R (and its frequency), r_C
// and certified gaps. (The built-in table also has the observable companion and unit-output-gain
// modal forms, mu and bits, and the discrete loop.)
TEST(CaseRun, Uh60CaseFileAgreesWithTheBuiltInTable) {
  const CaseFile c = parse_case_file(std::string(KEEL_SOURCE_DIR) + "/problems/cases/uh60.json");
  const nlohmann::json from_file = analyze_case(c);
  const nlohmann::json built_in = uh60_fragility_table(models::Uh60Variant::RadianConsistent, 0.01);
  const nlohmann::json& continuous = built_in["loops"][0];
  ASSERT_EQ(continuous["loop"], "continuous");
  const std::vector<std::pair<std::string, std::string>> same = {
      {"given", "transfer-function (controllable companion)"},
      {"modal", "modal (real Jordan, unscaled)"},
      {"normalized modal", "normalized modal (equal input/output norm)"},
      {"Schur", "ordered real Schur"},
      {"balanced", "balanced (stable part) + normalized modal integrator"}};
  ASSERT_EQ(from_file["forms"].size(), same.size());
  for (std::size_t i = 0; i < same.size(); ++i) {
    const nlohmann::json& a = from_file["forms"][i];
    ASSERT_EQ(a["name"], same[i].first);
    const nlohmann::json* b = nullptr;
    for (const nlohmann::json& f : continuous["forms"]) {
      if (f["name"] == same[i].second) b = &f;
    }
    ASSERT_NE(b, nullptr) << same[i].second;
    for (const char* key : {"psi_total", "real_radius", "real_radius_frequency", "complex_radius",
                            "psi_certified_gap", "real_radius_certified_ratio"}) {
      ASSERT_TRUE(a[key].is_number()) << same[i].first << " " << key;
      const double x = a[key].get<double>(), y = (*b)[key].get<double>();
      EXPECT_NEAR(x, y, 1e-9 * (std::abs(y) + 1e-12)) << same[i].first << " " << key;
    }
  }
}

TEST(CaseRun, CaseWithoutRealizeTaskIsRefused) {
  std::string text = motor_case(0.0);
  text = text.substr(0, text.find("\"run\"")) + "\"run\": [{\"task\": \"analyze\"}]}";
  const CaseFile c = write_and_parse(text, "keel_test_motor_norealize.json");
  EXPECT_THROW(realize_case(c), InvalidArgument);
}

}  // namespace
}  // namespace keel::studies

namespace keel::studies {
namespace {

// A case file text with the plant in sparse_state_space form and a dense controller (sign +1).
std::string sparse_case_text(const std::string& name, const SparseStateSpace& P,
                             const StateSpace& K, const std::string& run) {
  auto entries = [](const SparseMatrixD& M) {
    std::ostringstream os;
    os.precision(17);
    os << "[";
    bool first = true;
    for (int j = 0; j < M.outerSize(); ++j) {
      for (SparseMatrixD::InnerIterator it(M, j); it; ++it) {
        os << (first ? "" : ", ") << "[" << it.row() << ", " << it.col() << ", " << it.value()
           << "]";
        first = false;
      }
    }
    return os.str() + "]";
  };
  auto dense = [](const Eigen::MatrixXd& M) {
    std::ostringstream os;
    os.precision(17);
    os << "[";
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      os << (i ? ", " : "") << "[";
      for (Eigen::Index j = 0; j < M.cols(); ++j) os << (j ? ", " : "") << M(i, j);
      os << "]";
    }
    return os.str() + "]";
  };
  return "{\"name\": \"" + name + "\", \"plant\": {\"type\": \"sparse_state_space\", \"states\": " +
         std::to_string(P.order()) + ", \"inputs\": " + std::to_string(P.inputs()) +
         ", \"outputs\": " + std::to_string(P.outputs()) + ", \"A\": " + entries(P.A()) +
         ", \"B\": " + entries(P.B()) + ", \"C\": " + entries(P.C()) +
         "}, \"controller\": {\"type\": \"state_space\", \"A\": " + dense(K.A()) +
         ", \"B\": " + dense(K.B()) + ", \"C\": " + dense(K.C()) + ", \"D\": " + dense(K.D()) +
         "}, \"interconnection\": {\"feedback_sign\": 1}, \"run\": " + run + "}";
}

// `keel analyze` of a 220-state chain given sparse: the sparse path (partial spectrum) against
// the dense kernel on the same plant (every eigenvalue; the reference) for two forms with
// different figures (the dense analyze of every form is too slow under the sanitizers).
TEST(CaseRunSparse, AnalyzeAgreesWithTheDensePlant) {
  // Above the dense limit 200: 220 states, 204 under the sanitizers (65 s there at 220).
  const int n = test::kInstrumented ? 204 : 220;
  const SparseStateSpace P = models::mass_spring_chain(n);
  const StateSpace K = models::passive_lowpass_controller(3, 0.5, 0.5, 5.0);
  const CaseFile sparse = write_and_parse(
      sparse_case_text("chain-" + std::to_string(n), P, K, "[{\"task\": \"analyze\"}]"),
      "keel-sparse-case.json");
  ASSERT_TRUE(sparse.sparse_plant.has_value());
  ASSERT_EQ(sparse.plant.order(), n);  // the dense copy
  const nlohmann::json a = analyze_case(sparse);
  ASSERT_TRUE(a.contains("sparse"));
  EXPECT_TRUE(a["sparse"]["partial"].get<bool>());
  EXPECT_EQ(a["sparse"]["spectrum_method"], "shift-invert-arnoldi");
  EXPECT_TRUE(a["closed_loop_stable"].get<bool>());
  EXPECT_EQ(a["plant_order"], n);
  const std::vector<ControllerForm> forms = case_controller_forms(*sparse.controller);
  ASSERT_EQ(a["forms"].size(), forms.size());
  int compared = 0;
  for (std::size_t i = 0; i < forms.size(); ++i) {
    const nlohmann::json& fs = a["forms"][i];
    EXPECT_EQ(fs["name"], forms[i].name);
    EXPECT_GT(fs["psi_total"].get<double>(), 0.0);
    if (forms[i].name != "given" && forms[i].name != "normalized modal") continue;
    // Under the sanitizers (65 s there) the dense comparison of the given form only.
    if (test::kInstrumented && forms[i].name != "given") continue;
    SCOPED_TRACE(forms[i].name);
    ++compared;
    const ClosedLoop cl = form_closed_loop(sparse.plant, forms[i].system);
    const double rd = real_stability_radius(cl).radius;
    EXPECT_LT(std::abs(fs["real_radius"].get<double>() / rd - 1.0), 1e-8);
    if (forms[i].name == "given") {
      const double cd2 = complex_stability_radius(cl).radius;  // level-set method
      EXPECT_LT(std::abs(fs["complex_radius"].get<double>() / cd2 - 1.0), 1e-8);
    }
    // A partial sum of the dense terms: below the total.
    EXPECT_LT(fs["psi_total"].get<double>(), psi_total(cl));
  }
  EXPECT_EQ(compared, test::kInstrumented ? 1 : 2);
  // r_R bound: the same G_cc(0) by the sparse and the dense LU.
  EXPECT_LT(std::abs(a["bounds"]["real_radius_upper_bound"].get<double>() /
                         real_radius_upper_bound(form_closed_loop(sparse.plant, K)).value -
                     1.0),
            1e-9);
  const std::string md = analyze_case_markdown(a);
  EXPECT_NE(md.find("Psi_total is a PARTIAL sum over the"), std::string::npos) << md;
  EXPECT_NE(md.find("Closed-loop eigenvalues found: "), std::string::npos);
}

// `keel realize` of a sparse case: the search runs on the sparse loop and its best realization
// is validated; its Psi is below the given realization's and above the bound.
TEST(CaseRunSparse, RealizeRunsTheSparseSearch) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  const SparseStateSpace P = models::mass_spring_chain(400);
  const StateSpace K = models::passive_lowpass_controller(3, 0.5, 0.5, 5.0);
  const CaseFile c = write_and_parse(
      sparse_case_text("chain-400", P, K,
                       "[{\"task\": \"realize\", \"solvers\": [\"nlopt:lbfgs\"], \"starts\": 0}]"),
      "keel-sparse-realize.json");
  const nlohmann::json r = realize_case(c);
  ASSERT_EQ(r["runs"].size(), 1u);
  const nlohmann::json& run = r["runs"][0];
  ASSERT_FALSE(run["best"].is_null()) << run.dump(1).substr(0, 2000);
  const double best = run["best"]["psi_total"].get<double>();
  EXPECT_LT(best, run["given"]["psi_total"].get<double>());
  EXPECT_GE(best, run["bounds"]["psi_lower_bound"].get<double>() * (1.0 - 1e-9));
  EXPECT_GE(run["best"]["psi_certified_gap"].get<double>(), -1e-9);
}

}  // namespace
}  // namespace keel::studies
