// Fixed-point checks of implicit-form implementations in the loop (studies/form_responses.hpp):
// the shift form's word-length search is fixed_point_word_length's (the same coefficient
// quantization), the errors fall about one bit per bit of word length, the delta operator needs
// fewer bits than the shift operator for poles near 1 (Middleton and Goodwin) and does not depend
// on which power of two Delta is, and bad arguments are named.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "models/uh60.hpp"
#include "studies/form_responses.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"
#include "synthesis/implicit_fixed_point.hpp"
#include "synthesis/implicit_form.hpp"

namespace keel::studies {
namespace {

using Eigen::MatrixXd;

// Short runs (the definitions do not depend on the lengths).
ImplementationResponseOptions fr_test_options() {
  ImplementationResponseOptions o;
  o.chirp_duration = 3.0;
  o.random_samples = 300;
  o.step_duration = 3.0;
  return o;
}

// For l = 0 the nine blocks of Z are P = A, Q = B, R = C, S = D (the others empty), and the
// simulator gives each block coefficient_format at W with Nearest rounding: exactly
// fixed_point_word_length's per-group quantization. So its quantized Z is quantize_realization's
// values (checked here at every W) and the word-length searches, which use the same eigenvalue
// test on the same matrices, agree on every form.
TEST(FormResponses, ShiftFormWordLengthIsFixedPointWordLength) {
  const double h = 0.01;
  const StateSpace plant_d = discretize(models::uh60_plant(), h);
  const std::vector<NamedRealization> forms = uh60_discrete_standard_forms(h);
  ASSERT_EQ(forms.size(), 4u);
  for (const NamedRealization& f : forms) {
    const ImplicitForm form = state_space_form(f.controller);
    for (int W = 2; W <= 32; ++W) {
      const ImplicitFixedPoint fx(form, implicit_formats(form, W, 0.2));
      const StateSpace q =
          quantize_realization(f.controller, coefficient_formats(f.controller, W)).values;
      MatrixXd zq(form.Z().rows(), form.Z().cols());
      zq << q.A(), q.B(), q.C(), q.D();
      ASSERT_EQ(fx.quantized_z(), zq) << f.name << " W " << W;
    }
    const FormImplementationCheck c =
        check_form_implementation(plant_d, form, 16, fr_test_options());
    const WordLengthSearch s = fixed_point_word_length(plant_d, f.controller);
    EXPECT_GT(s.min_stable, 0) << f.name;
    EXPECT_EQ(c.min_stable_word_length, s.min_stable) << f.name;
    // W = 16 is above every form's min_stable: the exact certificate agrees.
    ASSERT_LE(s.min_stable, 16) << f.name;
    EXPECT_TRUE(c.certified_stable) << f.name << ": " << c.certificate_note;
    EXPECT_NE(c.certificate_note.find("Schur-Cohn/Jury: stable (exact"), std::string::npos)
        << c.certificate_note;
  }
}

// Rounding every coefficient and signal to W bits makes errors of order 2^-W: twelve more bits
// divide them by about 2^12; the assertion leaves four bits for constants (2^12 / 16 = 256,
// stricter than a factor 2^8 / 4 = 64). At W = 32 the open-loop errors are below 1e-6 of the
// amplitude (2^-31 relative resolution, times the controller's gain and the accumulated
// rounding). Two forms under each operator; the TF and unscaled modal forms' W = 32 chirp errors
// also pass but come within a factor 2 of the bound (default run lengths).
TEST(FormResponses, ErrorsVanishAsWordLengthGrows) {
  const double h = 0.01;
  const StateSpace plant_d = discretize(models::uh60_plant(), h);
  const ImplementationResponseOptions o = fr_test_options();
  const std::vector<NamedRealization> forms = uh60_discrete_standard_forms(h);
  for (const NamedRealization& f : {forms[2], forms[3]}) {  // normalized modal, balanced
    for (const ImplicitForm& form :
         {state_space_form(f.controller), delta_form(f.controller, std::ldexp(1.0, -7))}) {
      const std::string what = f.name + " / " + form.structure;
      const FormImplementationCheck w12 = check_form_implementation(plant_d, form, 12, o);
      const FormImplementationCheck w24 = check_form_implementation(plant_d, form, 24, o);
      const FormImplementationCheck w32 = check_form_implementation(plant_d, form, 32, o);
      EXPECT_GT(w12.mae_chirp, 0.0) << what;
      EXPECT_LT(w24.mae_chirp, w12.mae_chirp / 256.0) << what;
      EXPECT_LT(w24.mae_random, w12.mae_random / 256.0) << what;
      EXPECT_LT(w32.mae_chirp, 1e-6 * o.amplitude) << what;
      EXPECT_LT(w32.mae_random, 1e-6 * o.amplitude) << what;
      EXPECT_LT(w32.mae_step, w12.mae_step / 256.0) << what;
      for (const FormImplementationCheck* c : {&w12, &w24, &w32}) {
        EXPECT_EQ(c->saturations, 0) << what;  // e_max has a margin of 2
        EXPECT_TRUE(c->certified_stable) << what;
      }
    }
  }
}

// A lightly damped controller, poles -sigma +- j omega (omega = pi rad/s, zeta = 0.05), sampled
// fast (h = 0.001 s, ZOH): A = e^(A_c h) = e^(-sigma h) [c s; -s c], diagonal a = 0.999838
// (1 - a = 1.62e-4) and off-diagonal b = 3.14e-3, |z| = 1 - 1.57e-4. The loop gain is small
// (controller gain 0.01, plant 1/(s + 1)): the feedback moves the closed-loop poles ~1.5e-6,
// below the controller's quantization effects, so the loop is stable iff the quantized
// controller's pole is inside the circle, and that needs the diagonal a not rounded to 1 (with
// a = 1, any b gives |z| > 1).
// Shift form: the A block has F = W - 1 once a 2^(W-1) rounds below 2^(W-1) (else W - 2), so a
// keeps below 1 iff 1 - a > 2^-W: W >= 13 (2^-13 = 1.22e-4; 2^-12 = 2.44e-4 is too coarse), and
// at every larger W, 1 - a_q >= 1.62e-4 - 2^-14 outweighs b^2 / 2 = 4.9e-6: min stable W = 13.
// Delta form (Middleton and Goodwin 1990): the block (A - I) / Delta has largest entry
// b / Delta (3.22 for Delta = 2^-10), so F = W - 3 and the resolution in A is 2^-(W+7) instead
// of 2^-(W-1): 8 bits more, and (1 - a) / Delta = 0.166 survives rounding iff 2^-(W-2) < 0.166:
// min stable W = 5. Since Delta = 2^-k only shifts the formats of M, N and t by k bits, every
// integer of the program is the same for any k: equal results.
TEST(FormResponses, DeltaOperatorNeedsFewerBitsForPolesNearOne) {
  const double h = 0.001, omega = M_PI, sigma = 0.05 * M_PI;
  MatrixXd Ac(2, 2), Bc(2, 1), Cc(1, 2), Dc = MatrixXd::Zero(1, 1);
  Ac << -sigma, omega, -omega, -sigma;
  Bc << 0.0, 1.0;
  Cc << 0.01, 0.0;
  const StateSpace controller = discretize(StateSpace(Ac, Bc, Cc, Dc), h);
  MatrixXd Ap(1, 1), Bp(1, 1), Cp(1, 1), Dp = MatrixXd::Zero(1, 1);
  Ap << -1.0;
  Bp << 1.0;
  Cp << 1.0;
  const StateSpace plant_d = discretize(StateSpace(Ap, Bp, Cp, Dp), h);
  const ImplementationResponseOptions o = fr_test_options();
  const FormImplementationCheck shift =
      check_form_implementation(plant_d, state_space_form(controller), 16, o);
  const FormImplementationCheck delta =
      check_form_implementation(plant_d, delta_form(controller, std::ldexp(1.0, -10)), 16, o);
  ASSERT_GT(shift.min_stable_word_length, 0);
  ASSERT_GT(delta.min_stable_word_length, 0);
  EXPECT_EQ(shift.min_stable_word_length, 13);
  EXPECT_EQ(delta.min_stable_word_length, 5);
  EXPECT_EQ(shift.min_stable_word_length, fixed_point_word_length(plant_d, controller).min_stable);
  for (int k : {4, 7, 13}) {
    const FormImplementationCheck d =
        check_form_implementation(plant_d, delta_form(controller, std::ldexp(1.0, -k)), 16, o);
    EXPECT_EQ(d.min_stable_word_length, delta.min_stable_word_length) << k;
    EXPECT_EQ(d.mae_chirp, delta.mae_chirp) << k;
    EXPECT_EQ(d.mae_random, delta.mae_random) << k;
    EXPECT_EQ(d.mae_step, delta.mae_step) << k;
  }
}

void fr_expect_invalid(const std::function<void()>& f, const std::string& names) {
  try {
    f();
    ADD_FAILURE() << "no InvalidArgument; expected one naming " << names;
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(names), std::string::npos) << e.what();
  }
}

TEST(FormResponses, BadInputIsNamed) {
  const double h = 0.01;
  const ImplicitForm form = state_space_form(uh60_discrete_standard_forms(h)[3].controller);
  const StateSpace plant_d = discretize(models::uh60_plant(), h);
  const ImplementationResponseOptions o = fr_test_options();
  fr_expect_invalid([&] { check_form_implementation(models::uh60_plant(), form, 16, o); },
                    "plant_d is continuous");
  fr_expect_invalid(
      [&] { check_form_implementation(discretize(models::uh60_plant(), 0.02), form, 16, o); },
      "plant_d's sample time");
  // Two measured outputs for a one-input controller.
  const StateSpace two(plant_d.A(), plant_d.B(), MatrixXd::Identity(2, 3), MatrixXd::Zero(2, 1), h);
  fr_expect_invalid([&] { check_form_implementation(two, form, 16, o); }, "plant_d has 2 outputs");
  fr_expect_invalid([&] { check_form_implementation(plant_d, form, 33, o); }, "word_length = 33");
  fr_expect_invalid([&] { check_form_implementation(plant_d, form, 16, o, 12, 8); }, "min_w = 12");
}

// A W-bit loop that is not stable diverges over a long step run: the plant output, and with it
// the controller input, overflows to infinity. That is a step MAE that is not finite (NaN, as
// documented), not an error of the check: the word-length search and the certificate are still
// reported. The uh60-deg loop's unscaled modal form under the delta operator at W = 8 diverges
// within the step run of step_run_length (its 10 time constants, 20 s at least).
TEST(FormResponses, DivergingStepRunIsNaNNotAnError) {
  const double h = 0.01;
  const StateSpace plant_d = discretize(models::uh60_plant(models::Uh60Variant::Tabulated), h);
  const std::vector<NamedRealization> forms = uh60_discrete_standard_forms(h);
  ImplementationResponseOptions o = fr_test_options();
  o.step_duration = step_run_length(plant_d, forms[1].controller, 20.0);
  const ImplicitForm form = delta_form(forms[1].controller, std::ldexp(1.0, -7));
  FormImplementationCheck c;
  ASSERT_NO_THROW(c = check_form_implementation(plant_d, form, 8, o));
  EXPECT_TRUE(std::isnan(c.mae_step));
  EXPECT_FALSE(c.certified_stable);
  EXPECT_GT(c.min_stable_word_length, 8);
}

}  // namespace
}  // namespace keel::studies
