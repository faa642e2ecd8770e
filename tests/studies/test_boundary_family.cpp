// Issue 37: the boundary family (tests/boundary_family.hpp, 240 loops with a plant mode exactly
// on the stability boundary or 2^-40 from it, continuous and discrete, SISO and 2 x 2) through
// every study that says "stable": analyze, certify, simulate (implementation_responses), fwl and
// finite precision. None may call a loop stable, or give it a stable word length, when the exact
// truth (known by construction) or the exact certificate of the same loop refutes it.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "boundary_family.hpp"
#include "problems/case_file.hpp"
#include "studies/case_run.hpp"
#include "studies/certify.hpp"
#include "studies/finite_precision.hpp"
#include "studies/fwl_table.hpp"
#include "studies/implementation_responses.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/exact_stability.hpp"
#include "synthesis/finite_precision.hpp"
#include "synthesis/stability_verdict.hpp"
#include "test_util.hpp"

namespace keel::studies {
namespace {

using nlohmann::json;

const std::vector<test::BoundaryLoop>& family() {
  static const std::vector<test::BoundaryLoop> f = test::boundary_family();
  return f;
}

// Shards of the family, one ctest each (under the sanitizers every fifth loop of a shard).
constexpr int kShards = 24;

class BoundaryFamily : public ::testing::TestWithParam<int> {};

TEST(BoundaryFamilySize, AtLeast200LoopsOfEveryKind) {
  int discrete = 0, continuous = 0, siso = 0, mimo = 0, stable = 0;
  for (const test::BoundaryLoop& b : family()) {
    (b.discrete ? discrete : continuous)++;
    (b.mimo ? mimo : siso)++;
    stable += b.stable;
  }
  EXPECT_GE(family().size(), 200u);
  EXPECT_GT(discrete, 0);
  EXPECT_GT(continuous, 0);
  EXPECT_GT(siso, 0);
  EXPECT_GT(mimo, 0);
  EXPECT_GT(stable, 0);
  EXPECT_GT(static_cast<int>(family().size()) - stable, 0);
}

// The verdict itself: exact where the floating point cannot decide, so it equals the truth on
// every loop (all are far below the exact limit), and the plain eigenvalue test does not.
TEST(BoundaryFamilySize, VerdictEqualsTheTruthWherePlainEigenvaluesDoNot) {
  int plain_wrong = 0;
  for (const test::BoundaryLoop& b : family()) {
    const ClosedLoop loop = form_closed_loop(b.plant, b.controller);
    const StabilityAssessment v = stability_verdict(loop);
    EXPECT_EQ(v.verdict, b.stable ? StabilityVerdict::Stable : StabilityVerdict::Unstable)
        << b.name << ": " << v.reason;
    const Eigen::VectorXcd ev = loop.A_cl().eigenvalues();
    bool plain = true;
    for (Eigen::Index k = 0; k < ev.size(); ++k)
      plain = plain && is_stable_eigenvalue(ev[k], loop.sample_time);
    plain_wrong += plain != b.stable;
  }
  // The family is hard for floating point: the computed boundary eigenvalues land on both sides.
  EXPECT_GT(plain_wrong, 0);
  std::printf("plain eigenvalue test wrong on %d of %zu loops\n", plain_wrong, family().size());
}

TEST_P(BoundaryFamily, NoStudyCallsARefutedLoopStable) {
  const int shard = GetParam();
  int checked = 0;
  for (std::size_t i = static_cast<std::size_t>(shard); i < family().size(); i += kShards) {
    if (test::kInstrumented && (i / kShards) % 5 != 0) continue;
    const test::BoundaryLoop& b = family()[i];
    SCOPED_TRACE(b.name);
    ++checked;
    const CaseFile c = parse_case_json(b.json, b.name);
    const std::string truth = b.stable ? "stable" : "unstable";

    // analyze: the models as given; the verdict is exact here (6 states at most).
    const json a = analyze_case(c, AnalyzeOptions{});
    ASSERT_FALSE(a["loops"].empty());
    EXPECT_EQ(a["loops"][0]["stability"]["verdict"], truth);
    EXPECT_EQ(a["loops"][0]["closed_loop_stable"], b.stable);

    // certify: every form, as doubles, in the loop's own time domain.
    {
      const auto [plant, controller] = case_models_at(c, b.sample_time);
      const json r = certify_report(CertifyCase{c.name, plant, case_controller_forms(controller)},
                                    b.sample_time, 0);
      for (const json& row : r["rows"]) EXPECT_EQ(row["verdict"], truth) << row["name"];
    }

    // The studies of the discrete loop: the case's own, or the continuous models at 2^-6 s.
    const double h = b.discrete ? b.sample_time : std::ldexp(1.0, -6);

    // simulate: each quantized implementation's verdict; "stable" only where the exact test of
    // that very loop agrees, and never on a discrete loop whose truth is not stable.
    {
      CaseResponsesLoop L = case_responses_loop(c, h);
      L.options.chirp_duration = 1.0;
      L.options.random_samples = 100;
      L.options.step_duration = 1.0;
      const json r = implementation_responses(L.plant, L.forms, L.options);
      const StateSpace plant_d = L.plant.is_discrete() ? L.plant : discretize(L.plant, h);
      for (const json& row : r["rows"]) {
        const std::string form = row["form"].get<std::string>();
        const std::string verdict = row["stability"]["verdict"].get<std::string>();
        EXPECT_EQ(row["stable"].get<bool>(), verdict == "stable");
        if (b.discrete && !b.stable) EXPECT_NE(verdict, "stable") << form;
        if (verdict != "stable") continue;
        const StateSpace& k = test::named(L.forms, form).controller;
        const int bits = row["bits"].get<int>();
        const StateSpace values = row["implementation"] == "fixed"
                                      ? quantize_realization(k, coefficient_formats(k, bits)).values
                                      : round_realization_mantissa(k, bits);
        EXPECT_TRUE(certify_closed_loop(form_closed_loop(plant_d, values)).stable)
            << form << " " << row["implementation"] << " " << bits;
      }
    }

    // fwl: no stable word length on a refuted discrete loop; a stable word length at or below
    // the table's W means the exact certificate at W must say stable.
    {
      FwlTableOptions o;
      o.responses.chirp_duration = 1.0;
      o.responses.random_samples = 100;
      o.responses.step_duration = 1.0;
      // case_fwl_table without its step-run lengthening (a pole 2^-40 from z = 1 would make the
      // step run its 10^4 s cap): the same loop and forms.
      const auto [plant, ctrl] = case_models_at(c, h);
      const FwlTableResult t = fwl_table(c.name, plant, case_named_realizations(ctrl), o);
      for (const FwlTableRow& row : t.rows) {
        if (!row.error.empty()) continue;
        const std::string what = row.form + " / " + row.structure;
        if (b.discrete && !b.stable) {
          EXPECT_FALSE(row.min_stable_word_length.defined()) << what;
          EXPECT_FALSE(row.certified_stable) << what;
        }
        if (row.min_stable_word_length.defined() &&
            row.min_stable_word_length.value <= t.word_length)
          EXPECT_TRUE(row.certified_stable) << what << ": " << row.certificate;
      }
    }

    // finite precision: no stable word length on a refuted discrete loop. The study needs a
    // loop its realization search accepts; a refusal must name the stability.
    try {
      const json r = case_finite_precision(c, h);
      for (const json& f : r["forms"]) {
        if (!(b.discrete && !b.stable)) continue;
        EXPECT_EQ(f["fixed_point"]["min_stable_word_length"], -1) << f["name"];
        EXPECT_EQ(f["fixed_point_truncation"]["min_stable_word_length"], -1) << f["name"];
        EXPECT_EQ(f["float"]["min_stable_mantissa_bits"], -1) << f["name"];
        EXPECT_EQ(f["common_fractional_bits"]["min_stable"], -1) << f["name"];
      }
    } catch (const InvalidArgument& e) {
      EXPECT_TRUE(test::contains(e.what(), "stab")) << e.what();
    }
  }
  EXPECT_GT(checked, 0);
}

INSTANTIATE_TEST_SUITE_P(Shards, BoundaryFamily, ::testing::Range(0, kShards));

}  // namespace
}  // namespace keel::studies
