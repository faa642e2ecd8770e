#include "studies/implementation_responses.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>

#include "base/error.hpp"
#include "problems/case_file.hpp"
#include "solvers/registry.hpp"
#include "studies/case_run.hpp"
#include "studies/gnuplot.hpp"
#include "studies/json_util.hpp"
#include "studies/realize.hpp"
#include "studies/report.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"
#include "synthesis/simulation.hpp"
#include "synthesis/stability_verdict.hpp"
#include "synthesis/time_delay.hpp"

namespace keel::studies {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using nlohmann::json;

// One implementation of a realization: a fresh step function (state 0) and the coefficient
// values it uses.
struct Implementation {
  std::string kind;  // "fixed" or "float"
  int bits = 0;
  DiscreteControllerStep step;
  StateSpace values;
  std::shared_ptr<FixedPointController> fixed;  // for the saturation count
};

Implementation make_implementation(const StateSpace& form, const std::string& kind, int bits,
                                   double y_max) {
  if (kind == "fixed") {
    const QuantizedRealization q = quantize_realization(form, coefficient_formats(form, bits));
    auto fx = std::make_shared<FixedPointController>(q, signal_formats(form, bits, y_max));
    return {kind, bits, [fx](const VectorXd& y) { return fx->step(y); }, q.values, fx};
  }
  auto fp = std::make_shared<FloatingPointController>(form, bits);
  return {kind, bits, [fp](const VectorXd& y) { return fp->step(y); }, fp->values(), nullptr};
}

json metrics_json(const StepMetrics& m) {
  return {{"rise_time", number_or_null(m.rise_time)},
          {"settling_time", number_or_null(m.settling_time)},
          {"overshoot_percent", number_or_null(m.overshoot_percent)}};
}

// Every one of `rows` channels gets the same signal.
MatrixXd on_every_channel(const Eigen::RowVectorXd& signal, Index rows) {
  return signal.replicate(rows, 1);
}

std::string cell(const json& v, const char* f = "%.3g") {
  if (!v.is_number()) return "-";
  char buf[40];
  std::snprintf(buf, sizeof buf, f, v.get<double>());
  return buf;
}

}  // namespace

std::vector<NamedRealization> uh60_discrete_standard_forms(double h) {
  std::vector<NamedRealization> out;
  const std::vector<ControllerForm> forms = uh60_controller_forms();
  for (const char* prefix :
       {"transfer-function", "modal (real Jordan", "normalized modal", "balanced"}) {
    for (const ControllerForm& f : forms) {
      if (f.name.rfind(prefix, 0) == 0) {
        out.push_back({f.name, discretize(f.system, h, Discretization::Tustin)});
        break;
      }
    }
  }
  return out;
}

std::vector<NamedRealization> uh60_implementation_forms(double h, const std::string& solver) {
  std::vector<NamedRealization> out = uh60_discrete_standard_forms(h);
  const char* short_names[] = {"TF", "modal", "normalized modal", "balanced"};
  for (std::size_t i = 0; i < out.size(); ++i) out[i].name = short_names[i];
  out.push_back(
      {"optimal (min Psi)",
       best_realization(uh60_realization_search(models::Uh60Variant::RadianConsistent, h, {}),
                        solver, "uh60")});
  return out;
}

double step_run_length(const StateSpace& plant_d, const StateSpace& k, double at_least,
                       long points_per_sample) {
  // A loop not proved stable (keel's verdict; e.g. a mode at z = -1 computed at |z| = 1 - 1e-16)
  // gets the short run: ten "time constants" of a pole on the circle are the 10^4 s cap.
  if (stability_verdict(form_closed_loop(plant_d, k)).verdict != StabilityVerdict::Stable)
    return at_least;
  const double rho = closed_loop_spectral_radius(plant_d, k);
  if (!(rho > 0.0 && rho < 1.0)) return at_least;
  const double h = plant_d.sample_time();
  const double longest =
      (static_cast<double>(kMaxSimulationPoints / std::max(1L, points_per_sample)) - 1.0) * h;
  return std::clamp(-10.0 * h / std::log(rho), at_least,
                    std::max(at_least, std::min(1e4, longest)));
}

void check_response_runs(const ImplementationResponseOptions& o, double h, bool continuous_plant) {
  const long per = continuous_plant ? std::max(1, o.substeps) : 1;
  // One remedy for both runs: the sample time at which the longer of them fits (the chirp's
  // alone would send the user to an h that the step run refuses next).
  const bool step_longer = o.step_duration * static_cast<double>(per) >= o.chirp_duration;
  const std::string remedy =
      step_longer ? sample_time_remedy(o.step_duration, per) : sample_time_remedy(o.chirp_duration);
  (void)simulation_samples(o.chirp_duration, h, "the open-loop chirp", remedy);
  if (o.random_samples < 1 || o.random_samples > kMaxSimulationPoints) {
    throw InvalidArgument("the random excitation: " + std::to_string(o.random_samples) +
                          " samples, expected 1 to " + std::to_string(kMaxSimulationPoints));
  }
  (void)simulation_samples(o.step_duration, h, "the closed-loop step run", remedy, per);
}

double first_output_steady_state(const StateSpace& plant_d, const StateSpace& k, double step) {
  const Index n = plant_d.order(), nc = k.order();
  const MatrixXd& A = plant_d.A();
  const MatrixXd& B = plant_d.B();
  const MatrixXd& C = plant_d.C();
  MatrixXd M(n + nc, n + nc);
  M.topLeftCorner(n, n) = MatrixXd::Identity(n, n) - A - B * k.D() * C;
  M.topRightCorner(n, nc) = -B * k.C();
  M.bottomLeftCorner(nc, n) = -k.B() * C;
  M.bottomRightCorner(nc, nc) = MatrixXd::Identity(nc, nc) - k.A();
  const VectorXd r = VectorXd::Constant(C.rows(), step);
  VectorXd rhs(n + nc);
  rhs.head(n) = -B * k.D() * r;
  rhs.tail(nc) = -k.B() * r;
  const Eigen::FullPivLU<MatrixXd> lu(M);
  if (!lu.isInvertible()) return step;
  const VectorXd x = lu.solve(rhs);
  const double y = (C * x.head(n))(0);
  if (!std::isfinite(y) || y == 0.0) return step;
  // A loop that tracks the reference (integral action) has y = step but for rounding.
  return std::abs(y - step) <= 1e-12 * std::abs(step) ? step : y;
}

namespace {

// The chirp band within 0.8 x the Nyquist frequency of sample time h (the report says the band
// used): the defaults (0.1 to 10 Hz) at h = 0.1 s become 0.1 to 4 Hz, at h = 20 s 0.01 to 0.02 Hz.
ImplementationResponseOptions chirp_below_nyquist(ImplementationResponseOptions o, double h) {
  if (h > 0.0) {
    o.chirp_f1 = std::min(o.chirp_f1, 0.8 * 0.5 / h);
    o.chirp_f0 = std::min(o.chirp_f0, 0.5 * o.chirp_f1);
  }
  return o;
}

}  // namespace

json implementation_responses(const StateSpace& plant, const std::vector<NamedRealization>& forms,
                              const ImplementationResponseOptions& options) {
  if (forms.empty()) throw InvalidArgument("implementation_responses: no realizations");
  const double h = forms.front().controller.sample_time();
  const ImplementationResponseOptions o = chirp_below_nyquist(options, h);
  for (const NamedRealization& f : forms) {
    if (!f.controller.is_discrete() || f.controller.sample_time() != h) {
      throw InvalidArgument("implementation_responses: realization '" + f.name +
                            "' must be discrete with sample time " + std::to_string(h));
    }
  }
  if (plant.is_discrete() && plant.sample_time() != h) {
    throw InvalidArgument("implementation_responses: the discrete plant's sample time " +
                          std::to_string(plant.sample_time()) + " s is not the realizations' " +
                          std::to_string(h) + " s");
  }
  const Index p = plant.outputs();
  if (forms.front().controller.inputs() != p ||
      forms.front().controller.outputs() != plant.inputs()) {
    throw InvalidArgument("implementation_responses: the realizations take " +
                          std::to_string(forms.front().controller.inputs()) + " inputs and give " +
                          std::to_string(forms.front().controller.outputs()) +
                          " outputs; the plant has " + std::to_string(p) + " outputs and " +
                          std::to_string(plant.inputs()) + " inputs");
  }
  check_response_runs(o, h, !plant.is_discrete());
  const StateSpace plant_d = plant.is_discrete() ? plant : discretize(plant, h);
  const MatrixXd chirp =
      on_every_channel(o.amplitude * linear_chirp(o.chirp_f0, o.chirp_f1, o.chirp_duration, h), p);
  const MatrixXd noise = random_excitation(p, o.random_samples, o.seed, o.amplitude);
  const Index n_step = static_cast<Index>(std::floor(o.step_duration / h + 1e-9)) + 1;
  const MatrixXd reference = MatrixXd::Constant(p, n_step, o.step);
  SampledLoopOptions lo;
  lo.h = h;
  lo.substeps = plant.is_discrete() ? 1 : o.substeps;  // a discrete plant: its samples
  const double y_max = 2.0 * std::max(o.amplitude, std::abs(o.step));

  // The ideal loop (any realization in double precision gives the same response).
  const SampledLoopResponse ideal =
      simulate_sampled_loop(plant, exact_step(forms.front().controller), reference, lo);
  const double final_value = first_output_steady_state(plant_d, forms.front().controller, o.step);
  json report = {{"sample_time", h},
                 {"plant", plant.is_discrete() ? "discrete" : "continuous"},
                 {"channels", p},
                 {"options",
                  {{"word_lengths", o.word_lengths},
                   {"mantissa_bits", o.mantissa_bits},
                   {"chirp_hz", {o.chirp_f0, o.chirp_f1}},
                   {"chirp_duration", o.chirp_duration},
                   {"random_samples", o.random_samples},
                   {"seed", o.seed},
                   {"amplitude", o.amplitude},
                   {"step", o.step},
                   {"step_duration", o.step_duration}}},
                 {"steady_state", final_value},
                 {"ideal", metrics_json(step_metrics(ideal.t, ideal.y.row(0), final_value))},
                 {"rows", json::array()}};
  for (const NamedRealization& f : forms) {
    const MatrixXd exact_chirp = simulate_discrete(f.controller, chirp);
    const MatrixXd exact_noise = simulate_discrete(f.controller, noise);
    std::vector<std::pair<std::string, int>> impls;
    for (int W : o.word_lengths) impls.emplace_back("fixed", W);
    for (int p : o.mantissa_bits) impls.emplace_back("float", p);
    for (const auto& [kind, bits] : impls) {
      Implementation im = make_implementation(f.controller, kind, bits, y_max);
      const double mae_chirp = mean_absolute_error(simulate_steps(im.step, chirp), exact_chirp);
      im = make_implementation(f.controller, kind, bits, y_max);
      const double mae_noise = mean_absolute_error(simulate_steps(im.step, noise), exact_noise);
      im = make_implementation(f.controller, kind, bits, y_max);
      const StabilityAssessment verdict = quantized_loop(plant_d, im.values).stability;
      const SampledLoopResponse r = simulate_sampled_loop(plant, im.step, reference, lo);
      const double mae_step = mean_absolute_error(r.y, ideal.y);
      json row = {{"form", f.name},
                  {"implementation", kind},
                  {"bits", bits},
                  {"mae_chirp", number_or_null(mae_chirp)},
                  {"mae_random", number_or_null(mae_noise)},
                  {"stable", verdict.verdict == StabilityVerdict::Stable},
                  {"stability",
                   {{"verdict", to_string(verdict.verdict)},
                    {"exact", verdict.exact},
                    {"reason", verdict.reason}}},
                  {"mae_step", number_or_null(mae_step)},
                  {"saturations", im.fixed ? json(im.fixed->saturations()) : json(nullptr)}};
      const json m = r.y.allFinite() ? metrics_json(step_metrics(r.t, r.y.row(0), final_value))
                                     : metrics_json({NAN, NAN, NAN});
      row.update(m);
      report["rows"].push_back(row);
    }
  }
  return report;
}

std::vector<NamedRealization> case_named_realizations(const StateSpace& controller) {
  std::vector<NamedRealization> out;
  for (ControllerForm& f : case_controller_forms(controller)) {
    out.push_back({std::move(f.name), std::move(f.system)});
  }
  return out;
}

CaseResponsesLoop case_responses_loop(const CaseFile& c, double h) {
  if (!c.controller) throw InvalidArgument(c.source + ": the case defines no controller");
  const auto [plant_h, controller_h] = case_models_at(c, h);
  // The plant as the case gives it: continuous (simulated exactly between samples) or discrete
  // (at h: case_models_at checked it).
  CaseResponsesLoop loop{
      case_models_as_given(c, "simulate").first, case_named_realizations(controller_h), {}};
  loop.options.chirp_f1 = std::min(loop.options.chirp_f1, 0.8 * 0.5 / h);
  loop.options.step_duration =
      step_run_length(plant_h, controller_h, loop.options.step_duration,
                      loop.plant.is_discrete() ? 1 : loop.options.substeps);
  return loop;
}

std::string implementation_responses_markdown(const json& report) {
  std::ostringstream os;
  const json& o = report["options"];
  os << "Open loop: controller output error against the exact double-precision realization, "
        "mean absolute error, for a linear chirp "
     << cell(o["chirp_hz"][0]) << "-" << cell(o["chirp_hz"][1]) << " Hz over "
     << cell(o["chirp_duration"]) << " s and " << o["random_samples"].get<long>()
     << " uniform random samples (seed " << o["seed"].get<unsigned>() << "), amplitude "
     << cell(o["amplitude"]) << " on every controller input. Closed loop: a reference step of "
     << cell(o["step"]) << " on every plant output, "
     << (report["plant"] == "discrete" ? "the discrete plant stepped at the samples"
                                       : "plant exact between samples (ZOH)")
     << ", MAE of the outputs against the ideal loop (rise 10-90% and settling 2% of the first "
        "output, to its steady state "
     << cell(report["steady_state"])
     << "). Fixed point: W bits per coefficient group (largest "
        "fractional bits that fit), l-infinity signal scaling, rounding, saturation. Floating "
        "point: p mantissa bits on every coefficient and operation.\n\n";
  const json& id = report["ideal"];
  os << "Ideal loop (double precision): rise " << cell(id["rise_time"]) << " s, settling "
     << cell(id["settling_time"]) << " s, overshoot " << cell(id["overshoot_percent"]) << " %.\n\n";
  os << "| form | implementation | MAE chirp | MAE random | quantized loop | MAE step | rise (s) | "
        "settling (s) | overshoot (%) | saturations |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : report["rows"]) {
    os << "| " << r["form"].get<std::string>() << " | "
       << (r["implementation"] == "fixed" ? "fixed W = " : "float p = ") << r["bits"].get<int>()
       << " | " << cell(r["mae_chirp"]) << " | " << cell(r["mae_random"]) << " | "
       << (r["stable"].get<bool>() ? std::string("stable")
                                   : "**" + r["stability"]["verdict"].get<std::string>() + "**")
       << " | " << cell(r["mae_step"]) << " | " << cell(r["rise_time"]) << " | "
       << cell(r["settling_time"]) << " | " << cell(r["overshoot_percent"]) << " | "
       << (r["saturations"].is_number() ? std::to_string(r["saturations"].get<long>()) : "-")
       << " |\n";
  }
  return os.str();
}

std::map<std::string, std::string> implementation_responses_report(
    const StateSpace& plant, const std::vector<NamedRealization>& forms,
    const ImplementationResponseOptions& options) {
  const json report = implementation_responses(plant, forms, options);
  const ImplementationResponseOptions o =
      forms.empty() ? options
                    : chirp_below_nyquist(options, forms.front().controller.sample_time());
  std::map<std::string, std::string> files;
  files["responses.json"] = report.dump(2) + "\n";
  std::ostringstream csv;
  csv << "form,implementation,bits,mae_chirp,mae_random,stable,mae_step,rise_time,settling_time,"
         "overshoot_percent,saturations\n";
  for (const json& r : report["rows"]) {
    auto v = [&](const char* k) {
      if (!r[k].is_number()) return std::string();
      std::ostringstream s;
      s << std::setprecision(10) << r[k].get<double>();
      return s.str();
    };
    csv << r["form"].get<std::string>() << "," << r["implementation"].get<std::string>() << ","
        << r["bits"].get<int>() << "," << v("mae_chirp") << "," << v("mae_random") << ","
        << (r["stable"].get<bool>() ? "true" : "false") << "," << v("mae_step") << ","
        << v("rise_time") << "," << v("settling_time") << "," << v("overshoot_percent") << ","
        << v("saturations") << "\n";
  }
  files["responses.csv"] = csv.str();

  // Time series at the smallest fixed-point word length: chirp outputs and step responses.
  const int W = *std::min_element(o.word_lengths.begin(), o.word_lengths.end());
  const double h = forms.front().controller.sample_time();
  const Index p = plant.outputs();
  const MatrixXd chirp =
      on_every_channel(o.amplitude * linear_chirp(o.chirp_f0, o.chirp_f1, o.chirp_duration, h), p);
  const double y_max = 2.0 * std::max(o.amplitude, std::abs(o.step));
  const MatrixXd exact = simulate_discrete(forms.front().controller, chirp);
  std::vector<MatrixXd> outs;
  for (const NamedRealization& f : forms) {
    outs.push_back(
        simulate_steps(make_implementation(f.controller, "fixed", W, y_max).step, chirp));
  }
  std::ostringstream cc;
  cc << std::setprecision(10) << "t,input,exact";
  for (const NamedRealization& f : forms) cc << "," << f.name;
  cc << "\n";
  for (Index k = 0; k < chirp.cols(); ++k) {
    cc << h * static_cast<double>(k) << "," << chirp(0, k) << "," << exact(0, k);
    for (const MatrixXd& y : outs) cc << "," << y(0, k);
    cc << "\n";
  }
  files["chirp.csv"] = cc.str();
  const Index n_step = static_cast<Index>(std::floor(o.step_duration / h + 1e-9)) + 1;
  const MatrixXd reference = MatrixXd::Constant(p, n_step, o.step);
  SampledLoopOptions lo;
  lo.h = h;
  lo.substeps = plant.is_discrete() ? 1 : o.substeps;  // a discrete plant: its samples
  const SampledLoopResponse ideal =
      simulate_sampled_loop(plant, exact_step(forms.front().controller), reference, lo);
  std::vector<SampledLoopResponse> steps;
  for (const NamedRealization& f : forms) {
    steps.push_back(simulate_sampled_loop(
        plant, make_implementation(f.controller, "fixed", W, y_max).step, reference, lo));
  }
  std::ostringstream sc;
  sc << std::setprecision(10) << "t,ideal";
  for (const NamedRealization& f : forms) sc << "," << f.name;
  sc << "\n";
  for (std::size_t k = 0; k < ideal.t.size(); ++k) {
    sc << ideal.t[k] << "," << ideal.y(0, static_cast<Index>(k));
    for (const SampledLoopResponse& s : steps) sc << "," << s.y(0, static_cast<Index>(k));
    sc << "\n";
  }
  files["step.csv"] = sc.str();

  std::ostringstream gp;
  gp << "set datafile separator ','\nset terminal pngcairo size 900,500\nset grid\n"
        "set key autotitle columnhead\nset xlabel 't (s)'\n";
  gp << "set output 'chirp.png'\nset ylabel 'controller output'\nset title 'chirp response, "
        "fixed point W = "
     << W << " against exact'\nplot 'chirp.csv' u 1:3 w l lw 3";
  for (std::size_t i = 0; i < forms.size(); ++i) gp << ", '' u 1:" << 4 + i << " w l";
  gp << "\nset output 'chirp_error.png'\nset ylabel 'output - exact'\nset title 'chirp "
        "response error, fixed point W = "
     << W << "'\nplot ";
  for (std::size_t i = 0; i < forms.size(); ++i) {
    gp << (i ? ", " : "") << "'chirp.csv' u 1:($" << 4 + i << "-$3) w l t '" << forms[i].name
       << "'";
  }
  gp << "\nset output 'step.png'\nset ylabel 'first plant output'\nset title 'closed-loop "
        "reference step, "
        "fixed point W = "
     << W << "'\nplot 'step.csv' u 1:2 w l lw 3";
  for (std::size_t i = 0; i < forms.size(); ++i) gp << ", '' u 1:" << 3 + i << " w l";
  gp << "\n";
  files["plots.gp"] = gp.str();
  render_gnuplot(files, "plots.gp", {"chirp.png", "chirp_error.png", "step.png"});

  std::ostringstream md;
  md << "# Implemented controller responses\n\n"
     << implementation_responses_markdown(report)
     << "\n![chirp](chirp.png)\n\n![chirp error](chirp_error.png)\n\n![step](step.png)\n\n"
        "Data: responses.csv/json (the tables), chirp.csv and step.csv (time series at W = "
     << W << ").\n";
  files["responses.md"] = md.str();
  return files;
}

}  // namespace keel::studies
