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
#include "models/uh60.hpp"
#include "problems/case_file.hpp"
#include "require_solvers.hpp"
#include "solvers/registry.hpp"
#include "studies/json_util.hpp"
#include "studies/report.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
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
  const nlohmann::json analysis = analyze_case(c);
  EXPECT_EQ(analysis["controller_order"].get<int>(), 1);
  ASSERT_EQ(analysis["loops"].size(), 1u);  // continuous, no sample time asked for
  const nlohmann::json& a = analysis["loops"][0];
  EXPECT_TRUE(a["closed_loop_stable"].get<bool>());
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
  const nlohmann::json analysis = analyze_case(c);
  // The continuous models as given and the loop at the file's sample time.
  ASSERT_EQ(analysis["loops"].size(), 2u);
  EXPECT_EQ(analysis["loops"][0]["sample_time"].get<double>(), 0.0);
  const nlohmann::json& a = analysis["loops"][1];
  EXPECT_EQ(a["sample_time"].get<double>(), 0.05);
  EXPECT_TRUE(a["closed_loop_stable"].get<bool>());
  for (const auto& p : a["closed_loop_poles"]) {
    EXPECT_LT(std::abs(cd(p[0].get<double>(), p[1].get<double>())), 1.0);
  }
  const nlohmann::json r = realize_case(c);
  ASSERT_FALSE(r["runs"][0]["best"].is_null());
}

// problems/cases/uh60.json through the case runner (`keel analyze FILE`, which `keel analyze uh60`
// runs on the compiled-in copy) against the loop built from models/uh60.hpp: the controller
// realizations of studies/report.hpp (uh60_controller_forms: controllable companion, observable
// companion, modal, normalized modal, unit-output modal, Schur, balanced) closed around the
// model's plant, continuous and sampled at 0.01 s (ZOH plant, Tustin controller). Every column of
// the continuous loop and the given (transfer-function) form of the discrete loop agree to 1e-9.
TEST(CaseRun, Uh60CaseFileIsTheModelsLoop) {
  const CaseFile c = parse_case_file(std::string(KEEL_SOURCE_DIR) + "/problems/cases/uh60.json");
  AnalyzeOptions o;
  o.sample_time = 0.01;
  const nlohmann::json a = analyze_case(c, o);
  ASSERT_EQ(a["loops"].size(), 2u);
  EXPECT_EQ(a["loops"][0]["loop"], "continuous");
  EXPECT_EQ(a["loops"][1]["loop"], "discrete");
  EXPECT_EQ(a["loops"][1]["sample_time"].get<double>(), 0.01);
  const std::vector<ControllerForm> reference = uh60_controller_forms();
  const std::vector<std::string> names = {"given",
                                          "adjoint (given transposed)",
                                          "modal",
                                          "normalized modal",
                                          "modal, unit output gains",
                                          "Schur",
                                          "balanced"};
  // reference[at[i]] is the realization named names[i] (uh60_controller_forms lists balanced
  // before Schur).
  const std::vector<std::size_t> at = {0, 1, 2, 3, 4, 6, 5};
  ASSERT_EQ(reference.size(), names.size());
  const StateSpace plant = models::uh60_plant();
  FragilityOptions skip;
  skip.parameter_weighting = ParameterWeighting::SkipTrivial;
  for (const bool discrete : {false, true}) {
    const nlohmann::json& loop = a["loops"][discrete ? 1 : 0];
    ASSERT_EQ(loop["forms"].size(), names.size());
    EXPECT_TRUE(loop["closed_loop_stable"].get<bool>());
    for (std::size_t i = 0; i < names.size(); ++i) {
      const nlohmann::json& row = loop["forms"][i];
      ASSERT_EQ(row["name"], names[i]);
      // The complex radius never exceeds the real one; both positive for a stable loop.
      EXPECT_GT(row["complex_radius"].get<double>(), 0.0);
      EXPECT_LE(row["complex_radius"].get<double>(), row["real_radius"].get<double>() * (1 + 1e-9));
      if (discrete && i > 0) continue;
      SCOPED_TRACE(names[i] + (discrete ? " (discrete)" : " (continuous)"));
      const ClosedLoop cl =
          discrete
              ? form_closed_loop(discretize(plant, 0.01),
                                 discretize(reference[at[i]].system, 0.01, Discretization::Tustin))
              : form_closed_loop(plant, reference[at[i]].system);
      const RealStabilityRadius rr = real_stability_radius(cl);
      const FwlStability fwl = fwl_stability_measure(cl);
      const std::vector<std::pair<const char*, double>> expected = {
          {"psi_total", psi_total(cl)},
          {"psi_total_skip_trivial", psi_total(cl, skip)},
          {"real_radius", rr.radius},
          {"complex_radius", complex_stability_radius(cl).radius},
          {"fwl_mu", fwl.mu}};
      for (const auto& [key, value] : expected) {
        ASSERT_TRUE(row[key].is_number()) << key;
        EXPECT_NEAR(row[key].get<double>(), value, 1e-9 * std::abs(value)) << key;
      }
      EXPECT_EQ(row["fwl_bits"].get<int>(), fwl.bits);
    }
    // The transfer-function form is far more fragile than the normalized modal and balanced
    // ones, in both loops (docs/fragility.md).
    const double tf = loop["forms"][0]["psi_total"], nm = loop["forms"][3]["psi_total"],
                 bal = loop["forms"][6]["psi_total"];
    EXPECT_GT(tf / nm, 100.0);
    EXPECT_GT(tf / bal, 100.0);
  }
  ASSERT_TRUE(a["published"].is_object());
  EXPECT_EQ(a["published"]["figures"].size(), 3u);
  EXPECT_EQ(a["published"]["figures"][0]["psi_total"].get<double>(), 1.6011e10);
  // A discrete case is analyzed at its own sample time only.
  o.sample_time = -1.0;
  EXPECT_THROW(analyze_case(c, o), InvalidArgument);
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
  const nlohmann::json analysis = analyze_case(sparse);
  ASSERT_EQ(analysis["loops"].size(), 1u);
  const nlohmann::json& a = analysis["loops"][0];
  ASSERT_TRUE(a.contains("sparse"));
  EXPECT_TRUE(a["sparse"]["partial"].get<bool>());
  EXPECT_EQ(a["sparse"]["spectrum_method"], "shift-invert-arnoldi");
  EXPECT_TRUE(a["closed_loop_stable"].get<bool>());
  EXPECT_EQ(analysis["plant_order"], n);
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
  const std::string md = analyze_case_markdown(analysis);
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
