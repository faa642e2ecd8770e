// The finite-precision report: for the UH-60 five forms (TF, modal, normalized modal, balanced,
// optimum), word-length searches consistent with their per-W stability lists, and the Markdown
// table; for case files the same checks, the loop's poles shared by every form (similarity), the
// optimum between the Psi lower bound over all realizations and every form's Psi, and
// problems/cases/uh60.json giving the built-in report's rows.
#include <gtest/gtest.h>

#include <algorithm>
#include <complex>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "problems/case_file.hpp"
#include "studies/finite_precision.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/realization_bounds.hpp"
#include "test_paths.hpp"

namespace keel::studies {
namespace {

// Every form's word-length search agrees with its per-W list, and the loop with exact
// coefficients is stable.
void expect_consistent_forms(const nlohmann::json& r) {
  for (const auto& f : r["forms"]) {
    const auto& fx = f["fixed_point"];
    const int w = fx["min_stable_word_length"].get<int>();
    ASSERT_GE(w, 2) << f["name"];
    for (int W = w; W <= 32; ++W)
      EXPECT_TRUE(fx["stable_by_word_length"][std::to_string(W)].get<bool>());
    if (w > 2) {
      EXPECT_FALSE(fx["stable_by_word_length"][std::to_string(w - 1)].get<bool>());
    }
    EXPECT_EQ(fx["stable"]["24"].get<bool>(),
              w <= 24 || fx["stable_by_word_length"]["24"].get<bool>());
    EXPECT_GE(f["float"]["min_stable_mantissa_bits"].get<int>(), 1);
    EXPECT_LT(f["spectral_radius"].get<double>(), 1.0);
  }
}

TEST(FinitePrecisionReport, Uh60TableIsConsistent) {
  const nlohmann::json r = uh60_finite_precision(models::Uh60Variant::RadianConsistent, 0.01);
  ASSERT_EQ(r["forms"].size(), 5u) << r["optimum"].dump();
  expect_consistent_forms(r);
  EXPECT_LT(r["forms"][4]["psi_total"].get<double>(), r["forms"][0]["psi_total"].get<double>());
  const std::string md = finite_precision_markdown(r);
  EXPECT_NE(md.find("| W_min fixed (round)"), std::string::npos);
  EXPECT_NE(md.find("optimal (min Psi"), std::string::npos);
}

TEST(FinitePrecisionReport, RejectsBadSampleTime) {
  EXPECT_THROW(uh60_finite_precision(models::Uh60Variant::RadianConsistent, 0.0), InvalidArgument);
  const CaseFile c = parse_case_file(std::string(KEEL_SOURCE_DIR) + "/problems/cases/uh60.json");
  EXPECT_THROW(case_finite_precision(c, -1.0), InvalidArgument);
  const CaseFile d =
      parse_case_file(std::string(KEEL_SOURCE_DIR) + "/problems/cases/discrete_mimo.json");
  EXPECT_THROW(case_finite_precision(d, 0.2), InvalidArgument);  // not the case's sample time
}

std::vector<std::complex<double>> sorted_poles(const nlohmann::json& poles) {
  std::vector<std::complex<double>> out;
  for (const auto& p : poles) out.emplace_back(p[0].get<double>(), p[1].get<double>());
  std::sort(out.begin(), out.end(), [](auto a, auto b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return out;
}

// A continuous SISO case (discretized at h) and a discrete MIMO one (its own sample time).
TEST(FinitePrecisionReport, CaseFilesGetTheStudy) {
  for (const auto& [file, h] : {std::pair<const char*, double>{"example_lead_lag.json", 0.01},
                                {"discrete_mimo.json", 0.1}}) {
    SCOPED_TRACE(file);
    const CaseFile c = parse_case_file(std::string(KEEL_SOURCE_DIR) + "/problems/cases/" + file);
    const nlohmann::json r = case_finite_precision(c, h);
    EXPECT_EQ(r["case"], c.name);
    EXPECT_EQ(r["sample_time"].get<double>(), h);
    // given, modal, normalized modal, Schur, balanced and the optimum.
    ASSERT_EQ(r["forms"].size(), 6u) << r["optimum"].dump();
    EXPECT_EQ(r["forms"][0]["name"], "given");
    expect_consistent_forms(r);
    // Similar realizations close the same loop: the exact-coefficient poles agree, and are
    // those of the case's loop at h.
    const auto [plant, controller] = case_models_at(c, h);
    const Eigen::VectorXcd expected =
        Eigen::EigenSolver<Eigen::MatrixXd>(form_closed_loop(plant, controller).A_cl())
            .eigenvalues();
    nlohmann::json expected_json = nlohmann::json::array();
    for (const auto& e : expected) expected_json.push_back({e.real(), e.imag()});
    const auto reference = sorted_poles(expected_json);
    for (const auto& f : r["forms"]) {
      const auto poles = sorted_poles(f["closed_loop_poles"]);
      ASSERT_EQ(poles.size(), reference.size()) << f["name"];
      for (std::size_t i = 0; i < poles.size(); ++i) {
        EXPECT_LT(std::abs(poles[i] - reference[i]), 1e-9) << f["name"] << " pole " << i;
      }
    }
    // The optimum lies between the lower bound over all realizations and every form's Psi.
    const double optimum = r["forms"][5]["psi_total"].get<double>();
    const PsiLowerBound bound = psi_lower_bound(form_closed_loop(plant, controller), c.fragility);
    ASSERT_TRUE(bound.valid) << bound.reason;
    EXPECT_GE(optimum, bound.value * (1 - 1e-9));
    for (std::size_t i = 0; i < 5; ++i) {
      EXPECT_LE(optimum, r["forms"][i]["psi_total"].get<double>() * (1 + 1e-9))
          << r["forms"][i]["name"];
    }
    EXPECT_NE(finite_precision_markdown(r).find("`" + c.name + "` controller"), std::string::npos);
  }
}

// problems/cases/uh60.json is the built-in loop: its given realization (the controllable companion
// form of the transfer function, by Tustin) is the built-in TF form, row for row, and the min-Psi
// searches from the same realization find the same optimum.
TEST(FinitePrecisionReport, Uh60CaseFileGivesTheBuiltInRows) {
  const CaseFile c = parse_case_file(std::string(KEEL_SOURCE_DIR) + "/problems/cases/uh60.json");
  const nlohmann::json from_file = case_finite_precision(c, 0.01);
  const nlohmann::json built_in =
      uh60_finite_precision(models::Uh60Variant::RadianConsistent, 0.01);
  nlohmann::json given = from_file["forms"][0], tf = built_in["forms"][0];
  given.erase("name");
  tf.erase("name");
  EXPECT_EQ(given.dump(), tf.dump());
  EXPECT_EQ(from_file["optimum"]["psi_total"], built_in["optimum"]["psi_total"]);
}

}  // namespace
}  // namespace keel::studies
