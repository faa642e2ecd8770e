#include "studies/fwl_table.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <sstream>

#include "base/error.hpp"
#include "problems/case_file.hpp"
#include "studies/form_responses.hpp"
#include "studies/json_util.hpp"
#include "studies/report.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"
#include "synthesis/implicit_form.hpp"
#include "synthesis/wcpg.hpp"

namespace keel::studies {

namespace {

using nlohmann::json;

const char* const kFtShift = "shift state space";
const char* const kFtDelta = "delta state space";

FwlValue ft_value(double v, const std::string& reason_if_not_finite) {
  FwlValue out;
  if (std::isfinite(v)) {
    out.value = v;
  } else {
    out.reason = reason_if_not_finite;
  }
  return out;
}

std::string ft_sci(double v, int prec = 3) {
  std::ostringstream os;
  os << std::setprecision(prec) << std::scientific << v;
  return os.str();
}

// A power of two as 2^k (k an integer), otherwise the number.
std::string ft_pow2(double v) {
  int e = 0;
  const double m = std::frexp(v, &e);
  if (v > 0.0 && m == 0.5) return e - 1 == 0 ? "1" : "2^" + std::to_string(e - 1);
  return ft_sci(v);
}

void ft_check_options(const FwlTableOptions& o) {
  if (o.word_length < 2 || o.word_length > 32) {
    throw InvalidArgument("FwlTableOptions.word_length: " + std::to_string(o.word_length) +
                          ", expected 2..32");
  }
  if (!(o.delta >= 0.0) || !std::isfinite(o.delta)) {
    throw InvalidArgument("FwlTableOptions.delta: expected 0 (automatic) or a positive step");
  }
  if (!(o.input_bound >= 0.0) || !std::isfinite(o.input_bound)) {
    throw InvalidArgument(
        "FwlTableOptions.input_bound: expected 0 (automatic) or a positive bound");
  }
}

// The measures of one structure in the loop, the fixed-point checks, and for the shift state
// space M_L2, the noise gain and the certified formats.
FwlTableRow ft_row(const StateSpace& plant_d, const std::string& form_name,
                   const ImplicitForm& form, const StateSpace* shift_controller,
                   const FwlTableOptions& o, double input_bound) {
  FwlTableRow r;
  r.form = form_name;
  r.implementation = form;
  r.coefficients = form.Z().size();
  const bool shift = shift_controller != nullptr;
  ClosedLoop loop;
  try {
    loop = form_closed_loop(plant_d, form);
  } catch (const std::exception& e) {
    r.error = e.what();
    return r;
  }
  r.psi_total = ft_value(form_psi_total(loop, form, o.fragility),
                         "undefined: the closed-loop eigenvalue sensitivities are not well "
                         "defined (repeated or defective eigenvalues)");
  const FwlStability fs = form_fwl_stability_measure(loop, form, o.fragility);
  if (fs.mu > 0.0 && std::isfinite(fs.mu)) {
    r.fwl_mu.value = fs.mu;
    r.fwl_bits.value = fs.bits;
  } else {
    const std::string why =
        "undefined: mu = 0 (the loop is unstable or its eigenvalue sensitivities are undefined)";
    r.fwl_mu.reason = why;
    r.fwl_bits.reason = why;
  }
  // M_L2 of every structure with respect to its own coefficients (form_l2_sensitivity; for the
  // shift state space it is l2_sensitivity on X).
  try {
    r.l2_sensitivity =
        ft_value(shift ? l2_sensitivity(loop, o.l2) : form_l2_sensitivity(loop, form, o.l2),
                 "infinite: the loop is not stable");
  } catch (const std::exception& e) {
    r.l2_sensitivity.reason = std::string("not computed: ") + e.what();
  }
  if (shift) {
    try {
      r.noise_gain =
          ft_value(roundoff_noise(loop, o.noise).gain, "infinite: the loop is not stable");
    } catch (const std::exception& e) {
      r.noise_gain.reason = std::string("not computed: ") + e.what();
    }
  } else {
    r.noise_gain.reason =
        "not computed: the noise model rounds the rows of a state space's X = [D C; B A], not "
        "the sums of products of the " +
        form.structure + " structure";
  }
  const std::string W = std::to_string(o.word_length);
  try {
    const FormImplementationCheck c =
        check_form_implementation(plant_d, form, o.word_length, o.responses);
    if (c.min_stable_word_length > 0) {
      r.min_stable_word_length.value = c.min_stable_word_length;
    } else {
      r.min_stable_word_length.reason =
          "none in 2..32: the loop with 32-bit coefficients is not stable";
    }
    const std::string diverged = "not finite: the " + W + "-bit response diverged";
    r.mae_chirp = ft_value(c.mae_chirp, diverged);
    r.mae_random = ft_value(c.mae_random, diverged);
    r.mae_step = ft_value(c.mae_step, diverged);
    r.certified_stable = c.certified_stable;
    r.certificate = c.certificate_note;
    r.saturations = c.saturations;
  } catch (const std::exception& e) {
    const std::string why = std::string("not computed: ") + e.what();
    for (FwlValue* v : {&r.min_stable_word_length, &r.mae_chirp, &r.mae_random, &r.mae_step})
      v->reason = why;
    r.certificate = why;
  }
  if (!shift) {
    r.formats.reason =
        "not computed: certified_signal_formats (synthesis/wcpg.hpp) formats the "
        "states and outputs of a state-space realization";
    return r;
  }
  try {
    const QuantizedRealization q = quantize_realization(
        *shift_controller, coefficient_formats(*shift_controller, o.word_length));
    CertifiedFormatOptions co;
    co.word_length = o.word_length;
    co.y_bound = input_bound;
    const CertifiedFormats cf = certified_signal_formats(q, co);
    if (cf.wcpg.status != WcpgStatus::Established) {
      r.formats.reason = "WCPG enclosure not established: " + cf.wcpg.reason;
    } else {
      r.formats.established = true;
      r.formats.state_msb = cf.state_msb;
      r.formats.output_msb = cf.output_msb;
      r.formats.wcpg_basis = cf.wcpg.basis;
      r.formats.wcpg_terms = cf.wcpg.terms;
    }
  } catch (const std::exception& e) {
    r.formats.reason = e.what();
  }
  return r;
}

}  // namespace

void fwl_table_rho_parameters(const TransferFunction& tf, double delta_at_one,
                              Eigen::VectorXd& gamma, Eigen::VectorXd& delta) {
  if (!tf.is_discrete()) {
    throw InvalidArgument("fwl_table_rho_parameters: the transfer function is continuous");
  }
  if (!tf.is_proper()) {
    throw InvalidArgument("fwl_table_rho_parameters: the transfer function is improper");
  }
  if (!(delta_at_one > 0.0) || !std::isfinite(delta_at_one)) {
    throw InvalidArgument("fwl_table_rho_parameters: delta_at_one must be positive and finite");
  }
  const Eigen::VectorXcd poles = tf.den().roots();
  std::vector<double> re(static_cast<std::size_t>(poles.size()));
  for (Eigen::Index i = 0; i < poles.size(); ++i) re[static_cast<std::size_t>(i)] = poles[i].real();
  std::sort(re.begin(), re.end(), std::greater<>());
  const Eigen::Index n = poles.size();
  gamma.resize(n);
  delta.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double d = 1.0 - re[static_cast<std::size_t>(i)];
    if (d < std::ldexp(1.0, -30)) {
      gamma[i] = 1.0;
      delta[i] = delta_at_one;
      continue;
    }
    const int k = std::clamp(static_cast<int>(std::lround(-std::log2(d))), 0, 30);
    delta[i] = std::ldexp(1.0, -k);
    gamma[i] = 1.0 - delta[i];
  }
}

FwlTableResult fwl_table(const std::string& case_name, const StateSpace& plant_d,
                         const std::vector<NamedRealization>& forms,
                         const FwlTableOptions& options) {
  ft_check_options(options);
  if (forms.empty()) throw InvalidArgument("fwl_table: forms: no realization given");
  if (!plant_d.is_discrete()) throw InvalidArgument("fwl_table: plant_d: the plant is continuous");
  const double h = plant_d.sample_time();
  for (const NamedRealization& f : forms) {
    if (!f.controller.is_discrete() || std::abs(f.controller.sample_time() - h) > 1e-12 * h) {
      throw InvalidArgument("fwl_table: forms: " + f.name +
                            " is not discrete at the plant's sample time");
    }
  }
  // Every cell simulates these runs: refused once here rather than in every cell.
  check_response_runs(options.responses, h, false);
  FwlTableResult out;
  out.case_name = case_name;
  out.sample_time = h;
  out.delta = options.delta > 0.0 ? options.delta : std::exp2(std::round(std::log2(h)));
  out.word_length = options.word_length;
  out.input_bound = options.input_bound > 0.0 ? options.input_bound
                                              : 2.0 * std::max(options.responses.amplitude,
                                                               std::abs(options.responses.step));
  const StateSpace& k0 = forms.front().controller;
  out.controller_inputs = k0.inputs();
  out.controller_outputs = k0.outputs();
  out.controller_order = k0.order();

  for (const NamedRealization& f : forms) {
    FwlTableRow s = ft_row(plant_d, f.name, state_space_form(f.controller), &f.controller, options,
                           out.input_bound);
    s.structure = kFtShift;
    out.rows.push_back(std::move(s));
    FwlTableRow d;
    try {
      d = ft_row(plant_d, f.name, delta_form(f.controller, out.delta), nullptr, options,
                 out.input_bound);
    } catch (const std::exception& e) {
      d.form = f.name;
      d.error = e.what();
    }
    d.structure = kFtDelta;
    d.parameters = "Delta = " + ft_pow2(out.delta) + " s";
    out.rows.push_back(std::move(d));
  }

  if (k0.inputs() != 1 || k0.outputs() != 1) {
    out.notes.push_back("no DFIIt or rho-DFIIt rows: the controller has " +
                        std::to_string(k0.inputs()) + " inputs and " +
                        std::to_string(k0.outputs()) +
                        " outputs, and these structures realize a SISO transfer function");
  } else {
    const std::string tf_name = "transfer function";
    FwlTableRow d, rho;
    d.structure = "DFIIt";
    rho.structure = "rho-DFIIt";
    try {
      const TransferFunction tf = to_transfer_function(k0);
      try {
        d = ft_row(plant_d, tf_name, dfiit_form(tf), nullptr, options, out.input_bound);
      } catch (const std::exception& e) {
        d.error = e.what();
      }
      d.structure = "DFIIt";
      Eigen::VectorXd gamma, delta;
      fwl_table_rho_parameters(tf, out.delta, gamma, delta);
      std::string params;
      for (Eigen::Index i = 0; i < gamma.size(); ++i) {
        if (i > 0) params += "; ";
        params += "gamma_" + std::to_string(i + 1) + " = " +
                  (gamma[i] == 1.0   ? std::string("1")
                   : gamma[i] == 0.0 ? std::string("0")
                                     : "1 - " + ft_pow2(1.0 - gamma[i])) +
                  ", Delta_" + std::to_string(i + 1) + " = " + ft_pow2(delta[i]);
      }
      try {
        rho = ft_row(plant_d, tf_name, rho_dfiit_form(tf, gamma, delta), nullptr, options,
                     out.input_bound);
      } catch (const std::exception& e) {
        rho.error = e.what();
      }
      rho.structure = "rho-DFIIt";
      rho.parameters = params;
    } catch (const std::exception& e) {
      d.error = e.what();
      rho.error = e.what();
    }
    d.form = rho.form = tf_name;
    out.rows.push_back(std::move(d));
    out.rows.push_back(std::move(rho));
    out.notes.push_back(
        "DFIIt and rho-DFIIt: one row each, built from the transfer function of the realization '" +
        forms.front().name +
        "' (to_transfer_function; every form has it). rho-DFIIt parameters: "
        "gamma_i = 1 - 2^-k_i with k_i = round(-log2(1 - Re p_i)) in 0..30 for the poles p_i "
        "in decreasing real part, gamma_i = 1 at an integrator; Delta_i = 1 - gamma_i, or "
        "the delta operator's step at gamma_i = 1.");
  }
  out.notes.push_back("delta state space: Delta = " + ft_pow2(out.delta) +
                      " s, the power of two nearest h unless given.");
  return out;
}

FwlTableResult uh60_fwl_table(models::Uh60Variant variant, double h, FwlTableOptions options) {
  require_sample_time(h);
  if (!(h > 0.0)) throw InvalidArgument("--h: the FWL table needs a sample time > 0");
  const StateSpace plant = discretize(models::uh60_plant(variant), h);
  const std::vector<NamedRealization> forms = uh60_discrete_standard_forms(h);
  options.responses.step_duration =
      step_run_length(plant, forms.front().controller, options.responses.step_duration);
  options.responses.chirp_f1 = std::min(options.responses.chirp_f1, 0.8 * 0.5 / h);
  return fwl_table(variant == models::Uh60Variant::RadianConsistent ? "uh60" : "uh60-deg", plant,
                   forms, options);
}

FwlTableResult case_fwl_table(const CaseFile& c, double h, FwlTableOptions options) {
  if (!c.controller) throw InvalidArgument(c.source + ": the case defines no controller");
  if (!(h > 0.0)) {
    throw InvalidArgument("--h: the FWL table needs a sample time > 0 (the case is continuous)");
  }
  const auto [plant, ctrl] = case_models_at(c, h);
  options.responses.step_duration = step_run_length(plant, ctrl, options.responses.step_duration);
  options.responses.chirp_f1 = std::min(options.responses.chirp_f1, 0.8 * 0.5 / h);
  return fwl_table(c.name, plant, case_named_realizations(ctrl), options);
}

namespace {

void ft_put(json& j, const std::string& key, const FwlValue& v, bool integer = false) {
  if (v.defined()) {
    j[key] = integer ? json(static_cast<long>(v.value)) : json(v.value);
  } else {
    j[key] = nullptr;
    j[key + "_reason"] = v.reason;
  }
}

std::string ft_cell(const FwlValue& v, bool integer = false) {
  if (!v.defined()) return v.reason;
  if (integer) return std::to_string(static_cast<long>(v.value));
  return ft_sci(v.value);
}

std::string ft_msbs(const std::vector<int>& m) {
  std::string s = "(";
  for (std::size_t i = 0; i < m.size(); ++i) s += (i ? ", " : "") + std::to_string(m[i]);
  return s + ")";
}

std::string ft_csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

}  // namespace

json fwl_table_json(const FwlTableResult& r) {
  json rows = json::array();
  for (const FwlTableRow& row : r.rows) {
    json j = {{"form", row.form},
              {"structure", row.structure},
              {"parameters", row.parameters},
              {"error", row.error}};
    if (row.error.empty()) {
      j["coefficients"] = row.coefficients;
      ft_put(j, "psi_total", row.psi_total);
      ft_put(j, "fwl_mu", row.fwl_mu);
      ft_put(j, "fwl_bits", row.fwl_bits, true);
      ft_put(j, "l2_sensitivity", row.l2_sensitivity);
      ft_put(j, "noise_gain", row.noise_gain);
      ft_put(j, "min_stable_word_length", row.min_stable_word_length, true);
      ft_put(j, "mae_chirp", row.mae_chirp);
      ft_put(j, "mae_random", row.mae_random);
      ft_put(j, "mae_step", row.mae_step);
      j["certified_stable"] = row.certified_stable;
      j["certificate"] = row.certificate;
      j["saturations"] = row.saturations;
      json f = {{"established", row.formats.established}, {"reason", row.formats.reason}};
      if (row.formats.established) {
        f["state_msb"] = row.formats.state_msb;
        f["output_msb"] = row.formats.output_msb;
        f["wcpg_basis"] = row.formats.wcpg_basis;
        f["wcpg_terms"] = row.formats.wcpg_terms;
      } else {
        f["state_msb"] = nullptr;
        f["output_msb"] = nullptr;
      }
      j["formats"] = f;
    }
    rows.push_back(std::move(j));
  }
  return {{"case", r.case_name},
          {"sample_time", r.sample_time},
          {"delta", r.delta},
          {"input_bound", r.input_bound},
          {"word_length", r.word_length},
          {"controller",
           {{"inputs", r.controller_inputs},
            {"outputs", r.controller_outputs},
            {"order", r.controller_order}}},
          {"notes", r.notes},
          {"rows", rows}};
}

std::string fwl_table_markdown(const FwlTableResult& r) {
  std::ostringstream os;
  const std::string W = std::to_string(r.word_length);
  os << "# Finite-word-length table: " << r.case_name << "\n\n"
     << "Sample time h = " << r.sample_time << " s; controller of order " << r.controller_order
     << " (" << r.controller_inputs << " input(s), " << r.controller_outputs
     << " output(s)); fixed-point checks at W = " << W
     << " bits; delta operator step Delta = " << ft_pow2(r.delta) << " s.\n\n"
     << "## Measures\n\n"
     << "| form | structure | parameters | coefficients | Psi_total | FWL mu | FWL bits | M_L2 | "
        "noise gain G |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const FwlTableRow& row : r.rows) {
    os << "| " << row.form << " | " << row.structure << " | " << row.parameters << " | ";
    if (!row.error.empty()) {
      os << "not built: " << row.error << " ||||||\n";
      continue;
    }
    os << row.coefficients << " | " << ft_cell(row.psi_total) << " | " << ft_cell(row.fwl_mu)
       << " | " << ft_cell(row.fwl_bits, true) << " | " << ft_cell(row.l2_sensitivity) << " | "
       << ft_cell(row.noise_gain) << " |\n";
  }
  os << "\n## Fixed point at W = " << W << "\n\n"
     << "| form | structure | min stable W | MAE chirp | MAE random | MAE step | W = " << W
     << " certified | saturations |\n|---|---|---|---|---|---|---|---|\n";
  for (const FwlTableRow& row : r.rows) {
    if (!row.error.empty()) continue;
    os << "| " << row.form << " | " << row.structure << " | "
       << ft_cell(row.min_stable_word_length, true) << " | " << ft_cell(row.mae_chirp) << " | "
       << ft_cell(row.mae_random) << " | " << ft_cell(row.mae_step) << " | "
       << (row.certified_stable ? "yes" : "no") << " | " << row.saturations << " |\n";
  }
  os << "\n## Certified signal formats (shift state space, |y| <= " << r.input_bound
     << ", W = " << W << ")\n\n| form | state MSBs | output MSBs |\n|---|---|---|\n";
  for (const FwlTableRow& row : r.rows) {
    if (row.structure != kFtShift || !row.error.empty()) continue;
    os << "| " << row.form << " | ";
    if (row.formats.established) {
      os << ft_msbs(row.formats.state_msb) << " | " << ft_msbs(row.formats.output_msb) << " |\n";
    } else {
      os << "not established: " << row.formats.reason << " | not established |\n";
    }
  }
  os << "\n## Certificates of the " << W << "-bit loops\n\n";
  for (const FwlTableRow& row : r.rows) {
    if (!row.error.empty()) continue;
    os << "- " << row.form << ", " << row.structure << ": " << row.certificate << "\n";
  }
  os << "\n## Notes\n\n";
  for (const std::string& n : r.notes) os << "- " << n << "\n";
  return os.str();
}

std::map<std::string, std::string> fwl_table_files(const FwlTableResult& r) {
  std::map<std::string, std::string> files;
  files["fwl.md"] = fwl_table_markdown(r);
  files["fwl.json"] = fwl_table_json(r).dump(2) + "\n";
  std::ostringstream csv;
  csv << std::setprecision(10)
      << "form,structure,parameters,psi_total,fwl_mu,fwl_bits,l2_sensitivity,noise_gain,"
         "min_stable_word_length,mae_chirp,mae_random,mae_step,certified_stable,saturations,"
         "formats_established,state_msb,output_msb,error\n";
  auto v = [](const FwlValue& x) { return x.defined() ? ft_sci(x.value, 9) : std::string(); };
  for (const FwlTableRow& row : r.rows) {
    csv << ft_csv_field(row.form) << "," << ft_csv_field(row.structure) << ","
        << ft_csv_field(row.parameters) << ",";
    if (!row.error.empty()) {
      csv << ",,,,,,,,,,,,,,," << ft_csv_field(row.error) << "\n";
      continue;
    }
    auto msbs = [](const std::vector<int>& m) {
      std::string s;
      for (std::size_t i = 0; i < m.size(); ++i) s += (i ? " " : "") + std::to_string(m[i]);
      return s;
    };
    csv << v(row.psi_total) << "," << v(row.fwl_mu) << ","
        << (row.fwl_bits.defined() ? std::to_string(static_cast<int>(row.fwl_bits.value)) : "")
        << "," << v(row.l2_sensitivity) << "," << v(row.noise_gain) << ","
        << (row.min_stable_word_length.defined()
                ? std::to_string(static_cast<int>(row.min_stable_word_length.value))
                : "")
        << "," << v(row.mae_chirp) << "," << v(row.mae_random) << "," << v(row.mae_step) << ","
        << row.certified_stable << "," << row.saturations << "," << row.formats.established << ","
        << msbs(row.formats.state_msb) << "," << msbs(row.formats.output_msb) << ",\n";
  }
  files["fwl.csv"] = csv.str();
  return files;
}

}  // namespace keel::studies
