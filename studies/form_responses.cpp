#include "studies/form_responses.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "base/error.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/exact_stability.hpp"
#include "synthesis/finite_precision.hpp"
#include "synthesis/implicit_fixed_point.hpp"
#include "synthesis/simulation.hpp"

namespace keel::studies {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr const char* kFrWhere = "check_form_implementation: ";

void fr_check_word_length(int w, const char* name) {
  if (w < 2 || w > 32) {
    throw InvalidArgument(std::string(kFrWhere) + name + " = " + std::to_string(w) +
                          ", expected 2..32");
  }
}

long fr_total_saturations(const ImplicitFixedPoint& fx) {
  long s = 0;
  for (long v : fx.saturations()) s += v;
  return s;
}

double fr_finite_or_nan(double v) {
  return std::isfinite(v) ? v : std::nan("");
}

std::string fr_certificate_note(const StabilityCertificate& c) {
  char margin[64];
  std::snprintf(margin, sizeof margin, "%.3g", c.margin_lower_bound);
  return c.method + ": " + (c.stable ? "stable" : "not stable") + " (exact, degree " +
         std::to_string(c.degree) + "); certified margin >= " + margin + ", floating point " +
         (c.floating_point_decides ? "decides" : "does not decide");
}

}  // namespace

FormImplementationCheck check_form_implementation(const StateSpace& plant_d,
                                                  const ImplicitForm& form, int word_length,
                                                  const ImplementationResponseOptions& o, int min_w,
                                                  int max_w) {
  validate_implicit_form(form);
  if (!plant_d.is_discrete()) {
    throw InvalidArgument(std::string(kFrWhere) +
                          "plant_d is continuous; expected a discrete plant at the form's sample "
                          "time " +
                          std::to_string(form.sample_time) + " s (discretize it first)");
  }
  const double h = form.sample_time;
  if (plant_d.sample_time() != h) {
    throw InvalidArgument(std::string(kFrWhere) + "plant_d's sample time " +
                          std::to_string(plant_d.sample_time()) + " s is not the form's " +
                          std::to_string(h) + " s");
  }
  if (form.inputs() != plant_d.outputs() || form.outputs() != plant_d.inputs()) {
    throw InvalidArgument(std::string(kFrWhere) + "the form takes " +
                          std::to_string(form.inputs()) + " inputs and gives " +
                          std::to_string(form.outputs()) + " outputs; plant_d has " +
                          std::to_string(plant_d.outputs()) + " outputs and " +
                          std::to_string(plant_d.inputs()) + " inputs");
  }
  if (!plant_d.D().isZero(0.0)) {
    throw InvalidArgument(std::string(kFrWhere) + "plant_d has D != 0; expected strictly proper");
  }
  fr_check_word_length(word_length, "word_length");
  fr_check_word_length(min_w, "min_w");
  fr_check_word_length(max_w, "max_w");
  if (min_w > max_w) {
    throw InvalidArgument(std::string(kFrWhere) + "min_w = " + std::to_string(min_w) +
                          " > max_w = " + std::to_string(max_w));
  }
  if (!(o.amplitude > 0.0) || !std::isfinite(o.amplitude)) {
    throw InvalidArgument(std::string(kFrWhere) +
                          "options.amplitude = " + std::to_string(o.amplitude) + ", expected > 0");
  }

  check_response_runs(o, h, false);             // the run lengths, before any work
  const StateSpace exact = form.state_space();  // the double-precision controller
  const Index p = plant_d.outputs();

  // The excitations and the ideal loop of implementation_responses.
  const MatrixXd chirp =
      o.amplitude * linear_chirp(o.chirp_f0, o.chirp_f1, o.chirp_duration, h).replicate(p, 1);
  const MatrixXd noise = random_excitation(p, o.random_samples, o.seed, o.amplitude);
  const Index n_step = static_cast<Index>(std::floor(o.step_duration / h + 1e-9)) + 1;
  const MatrixXd reference = MatrixXd::Constant(p, n_step, o.step);
  SampledLoopOptions lo;
  lo.h = h;
  lo.substeps = 1;  // the discrete plant at its samples
  const SampledLoopResponse ideal =
      simulate_sampled_loop(plant_d, exact_step(exact), reference, lo);

  // One input bound for the three runs: the largest controller input (the open-loop amplitude,
  // the ideal loop's error e = y - r) with a margin of 2. A non-finite ideal error (an unstable
  // ideal loop) falls back to the step itself, as implementation_responses uses.
  double e_peak = (ideal.y_samples - reference).cwiseAbs().maxCoeff();
  if (!std::isfinite(e_peak)) e_peak = std::abs(o.step);
  const double e_max = 2.0 * std::max(o.amplitude, e_peak);

  FormImplementationCheck out;

  // Word-length search: the coefficient quantization of the simulator at each W (its signal
  // formats do not change the coefficients), keel's stability verdict (stability_verdict: a loop
  // within rounding of the unit circle is decided exactly, never called stable by floating point).
  std::vector<bool> stable;
  for (int W = min_w; W <= max_w; ++W) {
    bool ok = false;
    try {
      const ImplicitFixedPoint fx(form, implicit_formats(form, W, e_max));
      ok = quantized_loop(plant_d, form.with_z(fx.quantized_z()).state_space()).stable;
    } catch (const NumericalError&) {
      ok = false;
    }
    stable.push_back(ok);
  }
  for (int W = max_w; W >= min_w && stable[static_cast<std::size_t>(W - min_w)]; --W) {
    out.min_stable_word_length = W;
  }

  ImplicitFixedPoint fx(form, implicit_formats(form, word_length, e_max));
  const ImplicitForm implemented = form.with_z(fx.quantized_z());
  const StabilityCertificate cert = certify_closed_loop(form_closed_loop(plant_d, implemented));
  out.certified_stable = cert.stable;
  out.certificate_note = fr_certificate_note(cert);

  const DiscreteControllerStep step = [&fx](const VectorXd& e) { return fx.step_real(e); };
  out.mae_chirp = fr_finite_or_nan(
      mean_absolute_error(simulate_steps(step, chirp), simulate_discrete(exact, chirp)));
  out.saturations += fr_total_saturations(fx);
  fx.reset();
  out.mae_random = fr_finite_or_nan(
      mean_absolute_error(simulate_steps(step, noise), simulate_discrete(exact, noise)));
  out.saturations += fr_total_saturations(fx);
  fx.reset();
  // A W-bit loop that is not stable can diverge over a long run until the plant output, the
  // controller's input, is no longer finite: the run goes on with NaN outputs (its MAE is NaN,
  // "not finite") instead of handing the simulator's quantizer an infinite input.
  const Index m = form.outputs();
  const DiscreteControllerStep loop_step = [&fx, m](const VectorXd& e) {
    return e.allFinite() ? fx.step_real(e) : VectorXd::Constant(m, std::nan(""));
  };
  const SampledLoopResponse r = simulate_sampled_loop(plant_d, loop_step, reference, lo);
  out.mae_step = fr_finite_or_nan(mean_absolute_error(r.y, ideal.y));
  out.saturations += fr_total_saturations(fx);
  return out;
}

}  // namespace keel::studies
