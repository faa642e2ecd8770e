// The finite-word-length table (studies/fwl_table.hpp): its numbers are the ones of the measures
// computed by other code paths (Psi_total of the state space from fragility.hpp against the
// implicit-form mapping, M_L2 and the noise gain of fwl_measures.hpp, the smallest stable word
// length of fixed_point_word_length), the delta operator needs no more bits than the shift
// operator at fast sampling, the transfer-function structures realize the controller and exist
// only for a SISO controller, an undefined number carries its reason, and bad options are named.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "models/uh60.hpp"
#include "studies/fwl_table.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/fwl_measures.hpp"
#include "synthesis/implicit_form.hpp"

namespace keel::studies {
namespace {

// Short runs (the definitions do not depend on the lengths).
FwlTableOptions ft_test_options() {
  FwlTableOptions o;
  o.responses.chirp_duration = 2.0;
  o.responses.random_samples = 300;
  o.responses.step_duration = 2.0;
  return o;
}

struct FtLoop {
  StateSpace plant;
  std::vector<NamedRealization> forms;
};

FtLoop ft_uh60(double h) {
  return {discretize(models::uh60_plant(), h), uh60_discrete_standard_forms(h)};
}

const FwlTableRow& ft_find(const FwlTableResult& r, const std::string& form,
                           const std::string& structure) {
  for (const FwlTableRow& row : r.rows) {
    if (row.form == form && row.structure == structure) return row;
  }
  throw std::runtime_error("no row " + form + " / " + structure);
}

double ft_rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

// The shift state space's Z is X = [D C; B A] itself (l = 0, Y1 = Y2 = I), so form_psi_total,
// which maps the eigenvalue sensitivities through Y1 and Y2, must give psi_total of the loop
// (fragility.hpp on X directly); M_L2 and the noise gain are those of the loop.
TEST(FwlTable, ShiftRowsAreTheLoopsMeasures) {
  const FtLoop l = ft_uh60(0.01);
  const FwlTableOptions o = ft_test_options();
  const FwlTableResult r = fwl_table("uh60", l.plant, l.forms, o);
  ASSERT_EQ(l.forms.size(), 4u);
  ASSERT_EQ(r.rows.size(), 2 * l.forms.size() + 2);
  int compared = 0;
  for (const NamedRealization& f : l.forms) {
    const FwlTableRow& row = ft_find(r, f.name, "shift state space");
    ASSERT_TRUE(row.error.empty()) << row.error;
    const ClosedLoop cl = form_closed_loop(l.plant, f.controller);
    ASSERT_TRUE(row.psi_total.defined()) << row.psi_total.reason;
    EXPECT_LT(ft_rel(row.psi_total.value, psi_total(cl, o.fragility)), 1e-9) << f.name;
    // Where fwl_measures.hpp refuses the loop (the unscaled modal form at h = 0.01 s: a Stein
    // equation its solver finds nearly singular), the row carries that refusal as its reason.
    auto same = [&](const FwlValue& v, const std::function<double()>& direct) {
      try {
        const double d = direct();
        ASSERT_TRUE(v.defined()) << f.name << ": " << v.reason;
        EXPECT_LT(ft_rel(v.value, d), 1e-9) << f.name;
        ++compared;
      } catch (const NumericalError& e) {
        EXPECT_FALSE(v.defined());
        EXPECT_EQ(v.reason, std::string("not computed: ") + e.what());
      }
    };
    same(row.l2_sensitivity, [&] { return l2_sensitivity(cl, o.l2); });
    same(row.noise_gain, [&] { return roundoff_noise(cl, o.noise).gain; });
    const FwlStability fs = fwl_stability_measure(cl, o.fragility);
    ASSERT_TRUE(row.fwl_mu.defined()) << row.fwl_mu.reason;
    EXPECT_LT(ft_rel(row.fwl_mu.value, fs.mu), 1e-9) << f.name;
    EXPECT_EQ(row.fwl_bits.value, fs.bits) << f.name;
    // The same coefficient quantization and eigenvalue test as fixed_point_word_length.
    const WordLengthSearch s = fixed_point_word_length(l.plant, f.controller);
    ASSERT_TRUE(row.min_stable_word_length.defined());
    EXPECT_EQ(row.min_stable_word_length.value, s.min_stable) << f.name;
    // The UH-60 controller has an integrator: no finite worst-case peak gain, so no certified
    // formats, and the row says so.
    EXPECT_FALSE(row.formats.established);
    EXPECT_NE(row.formats.reason.find("WCPG"), std::string::npos) << row.formats.reason;
    EXPECT_TRUE(row.formats.state_msb.empty());
  }
  EXPECT_GE(compared, 6);  // M_L2 and G of three forms at least
}

// Middleton and Goodwin: at fast sampling the shift operator's A is I + O(h) and its entries
// keep few significant bits of the dynamics, the delta operator's (A - I) / Delta keeps them.
// On the balanced form at h = 0.001 s the delta form needs no more bits (measured 5 against 6).
TEST(FwlTable, DeltaNeedsNoMoreBitsThanShiftAtFastSampling) {
  const FtLoop l = ft_uh60(0.001);
  const FwlTableResult r = fwl_table("uh60", l.plant, {l.forms[3]}, ft_test_options());
  EXPECT_EQ(r.delta, std::ldexp(1.0, -10));  // the power of two nearest 0.001
  const FwlTableRow& shift = ft_find(r, l.forms[3].name, "shift state space");
  const FwlTableRow& delta = ft_find(r, l.forms[3].name, "delta state space");
  ASSERT_TRUE(shift.min_stable_word_length.defined()) << shift.min_stable_word_length.reason;
  ASSERT_TRUE(delta.min_stable_word_length.defined()) << delta.min_stable_word_length.reason;
  EXPECT_LE(delta.min_stable_word_length.value, shift.min_stable_word_length.value);
  EXPECT_EQ(delta.parameters, "Delta = 2^-10 s");
  // W = 16 is above both: the exact certificate agrees, and the errors are finite.
  EXPECT_TRUE(shift.certified_stable) << shift.certificate;
  EXPECT_TRUE(delta.certified_stable) << delta.certificate;
  for (const FwlTableRow* row : {&shift, &delta}) {
    EXPECT_TRUE(row->mae_chirp.defined() && row->mae_random.defined() && row->mae_step.defined());
  }
}

// The DFIIt and rho-DFIIt rows realize the controller's transfer function: their equivalent
// state space has the controller's frequency response (256 points of the unit circle off z = 1,
// the integrator's pole). One row each, after the forms.
TEST(FwlTable, TransferFunctionRowsRealizeTheController) {
  for (double h : {0.01, 0.001}) {
    const FtLoop l = ft_uh60(h);
    const FwlTableResult r = fwl_table("uh60", l.plant, l.forms, ft_test_options());
    ASSERT_EQ(r.rows.size(), 2 * l.forms.size() + 2);
    EXPECT_EQ(r.rows[r.rows.size() - 2].structure, "DFIIt");
    EXPECT_EQ(r.rows.back().structure, "rho-DFIIt");
    const StateSpace& k = l.forms.front().controller;
    for (const char* structure : {"DFIIt", "rho-DFIIt"}) {
      const FwlTableRow& row = ft_find(r, "transfer function", structure);
      ASSERT_TRUE(row.error.empty()) << row.error;
      ASSERT_TRUE(row.implementation.has_value());
      const StateSpace ss = row.implementation->state_space();
      double worst = 0.0;
      for (int i = 0; i < 256; ++i) {
        const std::complex<double> z = std::polar(1.0, std::numbers::pi * (i + 0.5) / 256.0);
        const std::complex<double> a = ss.evaluate(z)(0, 0), b = k.evaluate(z)(0, 0);
        worst = std::max(worst, std::abs(a - b) / std::abs(b));
      }
      EXPECT_LT(worst, 1e-9) << structure << " h " << h;
    }
  }
}

// A MIMO controller has no transfer-function rows (the note says why); a stable one has
// certified formats for every state and output.
TEST(FwlTable, MimoControllerHasNoTransferFunctionRows) {
  std::mt19937 rng(7);
  const test::PlantController pc = test::random_stable_pair(rng, 3, 2, 2, 2, 0.01);
  const FwlTableResult r =
      fwl_table("random", pc.plant, {{"given", pc.controller}}, ft_test_options());
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].structure, "shift state space");
  EXPECT_EQ(r.rows[1].structure, "delta state space");
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes.front().find("SISO"), std::string::npos) << r.notes.front();
  const FwlTableRow& shift = r.rows[0];
  ASSERT_TRUE(shift.formats.established) << shift.formats.reason;
  EXPECT_EQ(shift.formats.state_msb.size(), 2u);
  EXPECT_EQ(shift.formats.output_msb.size(), 2u);
  const nlohmann::json j = fwl_table_json(r);
  EXPECT_EQ(j["rows"].size(), 2u);
  EXPECT_EQ(j["rows"][0]["formats"]["state_msb"].size(), 2u);
}

// M_L2 and the noise gain are defined on X = [D C; B A]; a structure with intermediate
// variables has another coefficient matrix Z, and its row says "not computed" with the reason
// (null and the reason in JSON), never a number; so do its certified formats.
TEST(FwlTable, NonShiftRowsHaveTheirL2AndSayWhyNoiseIsNotComputed) {
  const FtLoop l = ft_uh60(0.01);
  const FwlTableResult r = fwl_table("uh60", l.plant, l.forms, ft_test_options());
  const nlohmann::json j = fwl_table_json(r);
  ASSERT_EQ(j["rows"].size(), r.rows.size());
  int non_shift = 0;
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const FwlTableRow& row = r.rows[i];
    const nlohmann::json& jr = j["rows"][i];
    if (row.structure == "shift state space") {
      EXPECT_EQ(jr["l2_sensitivity"].is_number(), row.l2_sensitivity.defined());
      EXPECT_NE(jr.contains("l2_sensitivity_reason"), row.l2_sensitivity.defined());
      continue;
    }
    ++non_shift;
    ASSERT_TRUE(row.error.empty()) << row.error;
    // M_L2 is that of the structure's own coefficients (form_l2_sensitivity); the noise gain
    // is not defined for it and says why.
    if (row.l2_sensitivity.defined()) {
      const ClosedLoop loop = form_closed_loop(l.plant, *row.implementation);
      EXPECT_NEAR(row.l2_sensitivity.value, form_l2_sensitivity(loop, *row.implementation),
                  1e-9 * row.l2_sensitivity.value);
      EXPECT_TRUE(jr["l2_sensitivity"].is_number());
    } else {
      EXPECT_EQ(row.l2_sensitivity.reason.rfind("not computed: ", 0), 0u);
    }
    EXPECT_FALSE(row.noise_gain.defined());
    EXPECT_TRUE(std::isnan(row.noise_gain.value));
    EXPECT_EQ(row.noise_gain.reason.rfind("not computed: ", 0), 0u) << row.noise_gain.reason;
    EXPECT_TRUE(jr["noise_gain"].is_null());
    EXPECT_EQ(jr["noise_gain_reason"], row.noise_gain.reason);
    EXPECT_FALSE(row.formats.established);
    EXPECT_FALSE(row.formats.reason.empty());
    EXPECT_TRUE(row.psi_total.defined()) << row.psi_total.reason;
  }
  EXPECT_EQ(non_shift, 6);
  const std::string md = fwl_table_markdown(r);
  EXPECT_NE(md.find("not computed: the noise model rounds the rows"), std::string::npos);
  EXPECT_NE(md.find("not established: "), std::string::npos);
  const auto files = fwl_table_files(r);
  for (const char* name : {"fwl.md", "fwl.json", "fwl.csv"}) EXPECT_EQ(files.count(name), 1u);
}

// gamma_i = 1 - 2^-k_i, k_i = round(-log2(1 - Re p_i)) in 0..30, gamma = 1 at z = 1; Delta_i =
// 1 - gamma_i or the given step at gamma = 1. Poles 1, 1 - 2^-4, 0.7 (-log2 0.3 = 1.74 -> k = 2),
// 0 (k = 0) and -0.5 (-log2 1.5 < 0 -> k = 0).
TEST(FwlTable, RhoParametersFollowThePoles) {
  const TransferFunction tf(
      Polynomial({1.0}),
      Polynomial::from_roots(
          (Eigen::VectorXcd(5) << 0.0, 1.0, -0.5, 1.0 - 1.0 / 16.0, 0.7).finished()),
      0.01);
  Eigen::VectorXd gamma, delta;
  fwl_table_rho_parameters(tf, 1.0 / 128.0, gamma, delta);
  ASSERT_EQ(gamma.size(), 5);
  const double eg[5] = {1.0, 1.0 - 1.0 / 16.0, 0.75, 0.0, 0.0};
  const double ed[5] = {1.0 / 128.0, 1.0 / 16.0, 0.25, 1.0, 1.0};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(gamma[i], eg[i]) << i;
    EXPECT_EQ(delta[i], ed[i]) << i;
  }
  EXPECT_THROW(fwl_table_rho_parameters(tf, 0.0, gamma, delta), InvalidArgument);
}

TEST(FwlTable, BadOptionsAreNamed) {
  const FtLoop l = ft_uh60(0.01);
  for (int w : {1, 33, 40}) {
    FwlTableOptions o = ft_test_options();
    o.word_length = w;
    try {
      fwl_table("uh60", l.plant, l.forms, o);
      ADD_FAILURE() << "word_length " << w << " accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("word_length"), std::string::npos) << e.what();
    }
  }
  FwlTableOptions o = ft_test_options();
  o.delta = -1.0;
  EXPECT_THROW(fwl_table("uh60", l.plant, l.forms, o), InvalidArgument);
  EXPECT_THROW(fwl_table("uh60", l.plant, {}, ft_test_options()), InvalidArgument);
  EXPECT_THROW(fwl_table("uh60", models::uh60_plant(), l.forms, ft_test_options()),
               InvalidArgument);
  EXPECT_THROW(
      fwl_table("uh60", discretize(models::uh60_plant(), 0.02), l.forms, ft_test_options()),
      InvalidArgument);
}

}  // namespace
}  // namespace keel::studies
