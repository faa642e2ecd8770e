#include "studies/time_delay.hpp"
#include "base/numbers.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <iomanip>
#include <limits>
#include <memory>
#include <sstream>

#include "base/error.hpp"
#include "models/uh60.hpp"
#include "problems/case_file.hpp"
#include "problems/realization_search.hpp"
#include "solvers/registry.hpp"
#include "studies/gnuplot.hpp"
#include "studies/implementation_responses.hpp"
#include "studies/json_util.hpp"
#include "studies/realize.hpp"
#include "studies/report.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/simulation.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/time_delay.hpp"

namespace keel::studies {

using json = nlohmann::json;
using Eigen::Index;
using Eigen::MatrixXd;

namespace {

struct StepRun {
  std::vector<double> t;
  Eigen::RowVectorXd y;
  bool diverged = false;
};

StepRun run_step(const StateSpace& plant, const StateSpace& controller, double h, double tau,
                 bool reference_input, const DelayReportOptions& o) {
  const Index N = static_cast<Index>(std::floor(o.step_duration / h + 1e-9)) + 1;
  SampledLoopOptions so;
  so.h = h;
  so.substeps = 1;
  so.input_delay = tau;
  so.reference_input = reference_input;
  const SampledLoopResponse r = simulate_sampled_loop(
      plant, exact_step(controller), MatrixXd::Constant(plant.outputs(), N, o.step), so);
  StepRun s;
  s.t = r.t;
  s.y = r.y_samples.row(0);
  s.diverged = !s.y.allFinite() || s.y.cwiseAbs().maxCoeff() > 1e3 * std::abs(o.step);
  return s;
}

// Figures of a step run, measured against the loop's steady state `final_value`.
json step_json(const StepRun& run, const StepRun& ideal, double final_value) {
  json j = {{"diverged", run.diverged}};
  if (run.diverged) {
    for (const char* k : {"rise_time", "settling_time", "overshoot_percent", "mae_vs_ideal"}) {
      j[k] = nullptr;
    }
    return j;
  }
  const StepMetrics m = step_metrics(run.t, run.y, final_value);
  j["rise_time"] = number_or_null(m.rise_time);
  j["settling_time"] = number_or_null(m.settling_time);
  j["overshoot_percent"] = number_or_null(m.overshoot_percent);
  j["mae_vs_ideal"] = mean_absolute_error(run.y, ideal.y);
  return j;
}

json measures(const std::string& name, const StateSpace& plant, const StateSpace& controller) {
  const ClosedLoop cl = form_closed_loop(plant, controller);
  json psi = nullptr;
  try {
    psi = number_or_null(psi_total(cl));
  } catch (const NumericalError&) {
    // A defective (or nearly defective) eigenvalue: the sensitivity is unbounded.
  }
  return {{"name", name},
          {"psi_total", psi},
          {"real_radius", number_or_null(real_stability_radius(cl).radius)}};
}

// Smallest damping ratio -Re(s)/|s| of the slow closed-loop poles, s = log(z)/h, |z| >= 0.5
// (faster poles decay by half or more per sample: the delay line's dead-beat modes, and the
// computed copies of a defective eigenvalue 0, which spread to |z| ~ eps^(1/k)).
double min_damping(const StateSpace& plant, const StateSpace& controller) {
  const Eigen::VectorXcd ev = form_closed_loop(plant, controller).A_cl().eigenvalues();
  double zeta = 1.0;
  for (const std::complex<double>& z : ev) {
    if (std::abs(z) < 0.5) continue;
    const std::complex<double> sl = std::log(z);
    if (std::abs(sl) == 0.0) return 0.0;
    zeta = std::min(zeta, -sl.real() / std::abs(sl));
  }
  return zeta;
}

// The largest modulus among the `count` smallest closed-loop eigenvalues: where double precision
// puts a defective eigenvalue 0 of multiplicity `count`.
double zero_cluster_radius(const StateSpace& plant, const StateSpace& controller, int count) {
  if (count <= 0) return 0.0;
  Eigen::VectorXd r = form_closed_loop(plant, controller).A_cl().eigenvalues().cwiseAbs();
  std::sort(r.begin(), r.end());
  return r[count - 1];
}

// The loop's plant at the controller's samples: itself when discrete, else its ZOH at h.
StateSpace sampled_plant(const DelayLoop& loop, double h) {
  return loop.plant.is_discrete() ? loop.plant : discretize(loop.plant, h);
}

std::string delay_num(const json& v, int digits = 4) {
  if (v.is_null()) return "-";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  std::ostringstream os;
  os << std::setprecision(digits) << v.get<double>();
  return os.str();
}

}  // namespace

void check_delay_options(const DelayReportOptions& o) {
  const double h = o.sample_time;
  require_sample_time(h);
  for (int d : o.delays) {
    if (d < 0) throw InvalidArgument("delay: --delays: " + std::to_string(d) + ", expected >= 0");
  }
  for (int d : o.compensate) {
    if (d < 0) {
      throw InvalidArgument("delay: --compensate: " + std::to_string(d) + ", expected >= 0");
    }
  }
  if (!(o.step_duration > 0.0) || !(o.step_duration <= 1e4)) {
    throw InvalidArgument("delay: step duration must be in (0, 1e4] s");
  }
  if (!(o.process_noise > 0.0) || !std::isfinite(o.process_noise)) {
    throw InvalidArgument("delay: process noise must be finite and > 0");
  }
  solver_info(o.solver);  // an unknown name fails before any work
  // The step runs: step_duration / h samples each (with_step_run_for lengthens them only within
  // the bound).
  (void)simulation_samples(o.step_duration, h, "the step run", sample_time_remedy(o.step_duration));
}

json delay_report(const DelayLoop& loop, const DelayReportOptions& o) {
  check_delay_options(o);
  const double h = o.sample_time;
  const StateSpace& P = loop.plant;
  if (P.D().norm() != 0.0 || (P.is_discrete() && P.sample_time() != h)) {
    throw InvalidArgument("delay: the plant of " + loop.name +
                          " must be strictly proper, continuous or discrete at " +
                          std::to_string(h) + " s");
  }
  const bool discrete = P.is_discrete();
  if (loop.forms.size() < 2) {
    throw InvalidArgument("delay: needs the studied realization and the optimum");
  }
  for (const NamedRealization& f : loop.forms) {
    if (!f.controller.is_discrete() || f.controller.sample_time() != h) {
      throw InvalidArgument("delay: realization '" + f.name +
                            "' must be discrete at the sample time " + std::to_string(h) + " s");
    }
  }
  const StateSpace Pd = sampled_plant(loop, h);
  const std::vector<NamedRealization>& forms = loop.forms;
  const StateSpace& K = forms.front().controller;
  const bool siso = P.is_siso();

  json report = {{"case", loop.name},
                 {"sample_time", h},
                 {"controller", forms.front().name},
                 {"channels", P.outputs()}};

  // Margins: the continuous loop (exact, e^{-s tau}; SISO loops with the continuous controller)
  // and the sampled one (eigenvalues).
  if (siso && loop.continuous_controller && !discrete) {
    const PhaseDelayMargin pc = phase_delay_margin(P, *loop.continuous_controller);
    report["continuous"] = {{"delay", number_or_null(pc.delay)},
                            {"frequency", number_or_null(pc.frequency)},
                            {"phase_deg", number_or_null(pc.phase * 180.0 / kPi)}};
  } else {
    report["continuous"] = {
        {"delay", nullptr},
        {"frequency", nullptr},
        {"phase_deg", nullptr},
        {"note", discrete ? "the case gives a discrete plant: integer delays only"
                 : siso   ? "no continuous controller given"
                        : "the phase margin is a SISO measure; the sampled margin below is MIMO"}};
  }
  // The sampled loop: fractional delays (split ZOH) for a continuous plant; a discrete plant has
  // integer delays only (scanned up to kMaxIntegerDelay samples).
  constexpr double kMaxIntegerDelay = 1000;
  DelayMarginOptions margin_options;
  if (discrete) margin_options.max_delay_samples = kMaxIntegerDelay;
  const SampledDelayMargin sm = sampled_delay_margin(P, K, margin_options);
  if (!sm.stable_without_delay) throw NumericalError("delay_report: the sampled loop is unstable");
  report["sampled"] = {
      {"delay", discrete ? json(nullptr) : number_or_null(sm.delay)},
      {"delay_samples", discrete ? json(nullptr) : number_or_null(sm.delay_samples)},
      {"integer_margin", sm.integer_margin},
      {"critical_eigenvalue", {sm.critical_eigenvalue.real(), sm.critical_eigenvalue.imag()}},
      {"critical_frequency", sm.critical_frequency},
      {"phase_estimate_samples",
       siso ? number_or_null(phase_delay_margin(Pd, K).delay / h) : json(nullptr)}};

  // The spectral radius against the delay, past the margin, for the plot.
  {
    json ds = json::array(), rs = json::array();
    const int per_sample = discrete ? 1 : 8;
    const int last = (sm.integer_margin + 3) * per_sample;
    for (int i = 0; i <= last; ++i) {
      const double samples = static_cast<double>(i) / per_sample;
      ds.push_back(samples);
      rs.push_back(closed_loop_spectral_radius(
          discrete ? delay_input(Pd, i) : discretize_with_input_delay(P, h, samples * h), K));
    }
    report["scan"] = {{"delay_samples", ds}, {"spectral_radius", rs}};
  }

  const StepRun ideal = run_step(P, K, h, 0.0, false, o);
  // The first output's steady state (the delay and the predictor leave it unchanged).
  const double final_value = first_output_steady_state(Pd, K, o.step);
  report["steady_state"] = final_value;
  std::vector<int> delays = o.delays;
  if (delays.empty()) {
    for (int d = 0; d <= sm.integer_margin + 1; ++d) delays.push_back(d);
  }
  json rows = json::array();
  for (int d : delays) {
    const StateSpace Pdel = delay_input(Pd, d);
    const double rho = closed_loop_spectral_radius(Pdel, K);
    json row = {{"d", d},
                {"spectral_radius", rho},
                {"min_damping", min_damping(Pdel, K)},
                {"stable", rho < 1.0}};
    row["step"] = step_json(run_step(P, K, h, d * h, false, o), ideal, final_value);
    json real = json::array();
    if (rho < 1.0) {
      for (const NamedRealization& f : forms) real.push_back(measures(f.name, Pdel, f.controller));
      if (d > 0) {
        real.push_back(measures("optimal (this d)", Pdel,
                                best_realization(RealizationSearch(Pdel, K, {}), o.solver,
                                                 loop.name + " delay " + std::to_string(d))));
      } else {
        json again = real.back();
        again["name"] = "optimal (this d)";
        real.push_back(again);
      }
    }
    row["realizations"] = real;
    rows.push_back(row);
  }
  report["delays"] = rows;

  // Compensation: Kalman predictor + the TF-form controller on the predicted output.
  std::vector<int> comp = o.compensate;
  if (comp.empty()) comp = {std::max(1, sm.integer_margin / 2), sm.integer_margin + 1};
  const MatrixXd W = o.process_noise * Pd.B() * Pd.B().transpose();
  const MatrixXd L = kalman_predictor_gain(Pd, W, MatrixXd::Identity(P.outputs(), P.outputs()));
  json cases = json::array();
  for (int d : comp) {
    const StateSpace Pdel = delay_input(Pd, d);
    const DelayPredictor pr = delay_predictor(Pd, K, d, L);
    const StateSpace Kfb = pr.feedback_part();
    const StepRun plain = run_step(P, K, h, d * h, false, o);
    const StepRun comped = run_step(P, pr.compensator, h, d * h, true, o);
    json uncomp = {{"spectral_radius", closed_loop_spectral_radius(Pdel, K)},
                   {"min_damping", min_damping(Pdel, K)},
                   {"step", step_json(plain, ideal, final_value)}};
    DelayMarginOptions mo;
    mo.base_delay_samples = d;
    mo.max_delay_samples = 4.0 * (sm.integer_margin + 1);
    const SampledDelayMargin extra = sampled_delay_margin(P, Kfb, mo);
    // A discrete plant: the largest stable extra integer delay (+inf when all scanned are).
    const double extra_samples =
        !discrete ? extra.delay_samples
                  : (extra.within_scan ? static_cast<double>(extra.integer_margin)
                                       : std::numeric_limits<double>::infinity());
    json m = measures("predictor", Pdel, Kfb);
    // The same predictor around the min-Psi realization of the undelayed loop.
    const StateSpace Kopt_fb = delay_predictor(Pd, forms.back().controller, d, L).feedback_part();
    const json m_opt = measures("predictor (optimal)", Pdel, Kopt_fb);
    json c = {{"order", Kfb.order()},
              {"spectral_radius", closed_loop_spectral_radius(Pdel, Kfb)},
              {"extra_delay_margin", number_or_null(discrete ? extra_samples * h : extra.delay)},
              {"extra_delay_margin_samples", number_or_null(extra_samples)},
              {"min_damping", min_damping(Pdel, Kfb)},
              {"zero_cluster_radius", zero_cluster_radius(Pdel, Kfb, 2 * d)},
              {"real_radius", m["real_radius"]},
              {"real_radius_optimal_realization", m_opt["real_radius"]},
              {"psi_total", m["psi_total"]},
              {"step", step_json(comped, ideal, final_value)}};
    const Index n = ideal.y.size() - d;
    c["mae_vs_ideal_delayed"] = comped.diverged
                                    ? json(nullptr)
                                    : json(mean_absolute_error(comped.y.tail(n), ideal.y.head(n)));
    cases.push_back({{"d", d}, {"uncompensated", uncomp}, {"compensated", c}});
  }
  report["compensation"] = {{"observer_poles", poles_json((Pd.A() - L * Pd.C()).eigenvalues())},
                            {"process_noise", o.process_noise},
                            {"cases", cases}};
  return report;
}

std::string delay_report_markdown(const json& r) {
  std::ostringstream md;
  const double h = r["sample_time"].get<double>();
  const std::string case_name = r["case"].get<std::string>();
  const std::string controller = r.at("controller").get<std::string>();
  md << "# Computational delay in the " << (case_name == "uh60" ? "UH-60 pitch-hold" : case_name)
     << " loop\n\n"
     << "Plant by ZOH and the controller realization `" << controller << "` at h = " << h
     << " s; a delay of d samples between the controller output and the plant input "
        "(keel's convention u_plant[k] = u[k - d], docs/simulation.md).\n\n"
     << "## Delay margins\n\n"
     << "| loop | delay margin | in samples | at | how |\n|---|---|---|---|---|\n";
  const json& c = r["continuous"];
  if (c.contains("note")) {
    md << "| continuous, e^{-s tau} | - | - | - | " << c["note"].get<std::string>() << " |\n";
  } else {
    md << "| continuous, e^{-s tau} | " << delay_num(c["delay"], 6) << " s | - | "
       << delay_num(c["frequency"]) << " rad/s | phase margin " << delay_num(c["phase_deg"])
       << " deg / crossover frequency |\n";
  }
  const json& s = r["sampled"];
  if (s["delay"].is_null()) {
    md << "| sampled, tau >= 0 | - | - | - | a discrete plant: integer delays only |\n";
  } else {
    md << "| sampled, tau >= 0 | " << delay_num(s["delay"], 6) << " s | "
       << delay_num(s["delay_samples"], 6) << " | " << delay_num(s["critical_frequency"])
       << " rad/s | eigenvalues of the delay-augmented loop (split ZOH), bisection |\n";
  }
  md << "| sampled, integer d | " << s["integer_margin"].get<int>() << " samples stable | "
     << "phase estimate " << delay_num(s["phase_estimate_samples"], 5) << " | - | "
     << "every d <= margin stable; phase estimate = discrete phase margin / (w_c h) |\n\n";
  if (c["delay"].is_number() && s["delay"].is_number()) {
    md << "The sampled loop loses about h/2 to the hold: continuous margin - sampled margin = "
       << delay_num(json(c["delay"].get<double>() - s["delay"].get<double>()), 4)
       << " s against h/2 = " << h / 2 << " s.\n\n";
  }
  md << "![spectral radius](radius.png)\n\n";

  md << "## Effect of d samples of delay\n\nSpectral radius of the closed loop (stable < 1), the "
        "reference step of the first output ("
     << "MAE against the undelayed loop), and Psi_total / r_R of each "
        "realization on the delay-augmented loop (the delay line is part of the plant; only the "
        "controller coefficients are perturbed).\n\n";
  std::vector<std::string> names;
  for (const json& row : r["delays"]) {
    if (!row["realizations"].empty()) {
      for (const json& f : row["realizations"]) names.push_back(f["name"].get<std::string>());
      break;
    }
  }
  md << "| d | spectral radius | min damping | overshoot % | 2% settling s | MAE |";
  for (const std::string& n : names) md << " Psi " << n << " |";
  for (const std::string& n : names) md << " r_R " << n << " |";
  md << "\n|---|---|---|---|---|---|";
  for (std::size_t i = 0; i < 2 * names.size(); ++i) md << "---|";
  md << "\n";
  for (const json& row : r["delays"]) {
    const json& st = row["step"];
    md << "| " << row["d"].get<int>() << " | " << delay_num(row["spectral_radius"], 6) << " | "
       << delay_num(row["min_damping"], 3) << " | "
       << (row["stable"].get<bool>() ? delay_num(st["overshoot_percent"])
                                     : "unstable (" + delay_num(st["overshoot_percent"]) + ")")
       << " | " << delay_num(st["settling_time"]) << " | " << delay_num(st["mae_vs_ideal"]) << " |";
    if (row["realizations"].empty()) {
      for (std::size_t i = 0; i < 2 * names.size(); ++i) md << " unstable |";
    } else {
      for (const json& f : row["realizations"]) md << " " << delay_num(f["psi_total"]) << " |";
      for (const json& f : row["realizations"]) md << " " << delay_num(f["real_radius"]) << " |";
    }
    md << "\n";
  }
  md << "\n![Psi_total and r_R against d](fragility.png)\n\n";

  const json& comp = r["compensation"];
  md << "## Compensation: observer-based predictor\n\n"
        "A steady-state Kalman predictor (W = "
     << delay_num(comp["process_noise"])
     << " B B^T, V = I) estimates the plant state, the known "
        "last d controller outputs predict it d samples ahead, and the unchanged controller acts "
        "on the predicted output (synthesis/time_delay.hpp). With the exact model the loop has the "
        "undelayed loop's poles, the observer's and 2d at 0, and from rest it reproduces the "
        "undelayed response d samples later. Observer poles: ";
  bool first = true;
  for (const json& p : comp["observer_poles"]) {
    const double im = p[1].get<double>();
    if (im < 0.0) continue;  // listed once per conjugate pair
    md << (first ? "" : ", ") << delay_num(p[0]) << (im > 0.0 ? " +- j" + delay_num(json(im)) : "");
    first = false;
  }
  md << ".\n\n| d | plain: radius | plain: min damping | plain: overshoot % | plain: settling s "
        "| predictor: order | radius | min damping | overshoot % | settling s | MAE vs ideal "
        "delayed d | extra delay margin (samples) | r_R ("
     << controller
     << " inside) | r_R (optimal inside) | "
        "Psi_total | computed zeros up to "
        "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& cs : comp["cases"]) {
    const json &u = cs["uncompensated"], &k = cs["compensated"];
    const bool plain_stable = u["spectral_radius"].get<double>() < 1.0;
    md << "| " << cs["d"].get<int>() << " | " << delay_num(u["spectral_radius"], 6) << " | "
       << delay_num(u["min_damping"], 3) << " | "
       << (plain_stable ? delay_num(u["step"]["overshoot_percent"])
                        : "unstable (" + delay_num(u["step"]["overshoot_percent"]) + ")")
       << " | " << delay_num(u["step"]["settling_time"]) << " | " << k["order"].get<int>() << " | "
       << delay_num(k["spectral_radius"], 6) << " | " << delay_num(k["min_damping"], 3) << " | "
       << delay_num(k["step"]["overshoot_percent"]) << " | "
       << delay_num(k["step"]["settling_time"]) << " | " << delay_num(k["mae_vs_ideal_delayed"], 3)
       << " | " << delay_num(k["extra_delay_margin_samples"]) << " | "
       << delay_num(k["real_radius"]) << " | " << delay_num(k["real_radius_optimal_realization"])
       << " | "
       << (k["psi_total"].is_null() ? "undefined (defective 0)" : delay_num(k["psi_total"]))
       << " | " << delay_num(k["zero_cluster_radius"], 3) << " |\n";
  }
  md << "\nPsi_total of the predictor loop is not defined: the two delay lines (the plant's and "
        "the predictor's copy of the last d outputs) give a defective eigenvalue 0, whose "
        "sensitivity to coefficient perturbations is unbounded (it moves like eps^(1/k)): "
        "already the rounding of the eigenvalue computation puts the 2d computed zeros at the "
        "radius of the last column. r_R, which asks only for stability, stays finite. The "
        "minimum damping counts the poles with |z| >= 0.5.\n\n![step responses](step.png)\n";
  return md.str();
}

std::map<std::string, std::string> delay_report_files(const DelayLoop& loop,
                                                      const DelayReportOptions& o) {
  const json r = delay_report(loop, o);
  std::map<std::string, std::string> files;
  files["report.json"] = r.dump(2) + "\n";
  files["report.md"] = delay_report_markdown(r);
  const double h = r["sample_time"].get<double>();

  std::ostringstream scan;
  scan << std::setprecision(10) << "delay_samples,spectral_radius\n";
  for (std::size_t i = 0; i < r["scan"]["delay_samples"].size(); ++i) {
    scan << r["scan"]["delay_samples"][i].get<double>() << ","
         << r["scan"]["spectral_radius"][i].get<double>() << "\n";
  }
  files["radius.csv"] = scan.str();

  std::ostringstream eff;
  eff << std::setprecision(10) << "d,spectral_radius";
  std::vector<std::string> names;
  for (const json& row : r["delays"]) {
    if (!row["realizations"].empty()) {
      for (const json& f : row["realizations"]) names.push_back(f["name"].get<std::string>());
      break;
    }
  }
  for (const std::string& n : names) eff << ",\"psi " << n << "\"";
  for (const std::string& n : names) eff << ",\"r_R " << n << "\"";
  eff << "\n";
  for (const json& row : r["delays"]) {
    if (row["realizations"].empty()) continue;
    eff << row["d"].get<int>() << "," << row["spectral_radius"].get<double>();
    for (const json& f : row["realizations"]) eff << "," << delay_num(f["psi_total"], 10);
    for (const json& f : row["realizations"]) eff << "," << delay_num(f["real_radius"], 10);
    eff << "\n";
  }
  files["effect.csv"] = eff.str();

  // Step responses: recomputed (the JSON keeps only the figures).
  const StateSpace& P = loop.plant;
  const StateSpace Pd = sampled_plant(loop, h);
  const StateSpace& K = loop.forms.front().controller;
  const MatrixXd L = kalman_predictor_gain(Pd, o.process_noise * Pd.B() * Pd.B().transpose(),
                                           MatrixXd::Identity(P.outputs(), P.outputs()));
  std::vector<StepRun> runs{run_step(P, K, h, 0.0, false, o)};
  std::vector<std::string> titles{"no delay"};
  for (const json& cs : r["compensation"]["cases"]) {
    const int d = cs["d"].get<int>();
    runs.push_back(run_step(P, K, h, d * h, false, o));
    titles.push_back("d = " + std::to_string(d) + " plain");
    runs.push_back(run_step(P, delay_predictor(Pd, K, d, L).compensator, h, d * h, true, o));
    titles.push_back("d = " + std::to_string(d) + " predictor");
  }
  std::ostringstream step;
  step << std::setprecision(10) << "t";
  for (const std::string& t : titles) step << ",\"" << t << "\"";
  step << "\n";
  for (Index i = 0; i < runs.front().y.size(); ++i) {
    step << runs.front().t[static_cast<std::size_t>(i)];
    for (const StepRun& run : runs) step << "," << run.y[i];
    step << "\n";
  }
  files["step.csv"] = step.str();

  const double y_hi = 2.5 * o.step, y_lo = -1.0 * o.step;
  std::ostringstream gp;
  gp << "set datafile separator ','\nset terminal pngcairo size 900,600 noenhanced\nset grid\n"
        "set key autotitle columnhead\n"
        "set output 'radius.png'\nset title 'closed-loop spectral radius against the delay "
        "(unstable above 1)'\nset xlabel 'delay (samples of h)'\nset ylabel 'max |z|'\n"
        "plot 'radius.csv' u 1:2 w l lw 2, 1 w l dt 2 lc rgb 'red' t 'stability boundary'\n"
        "set output 'fragility.png'\nset multiplot layout 1,2\nset logscale y\n"
        "set xlabel 'delay d (samples)'\nset title 'Psi_total'\nset ylabel 'Psi_total'\n"
        "set key top right font ',9'\nplot ";
  for (std::size_t i = 0; i < names.size(); ++i) {
    gp << (i ? ", " : "") << "'effect.csv' u 1:" << 3 + i << " w lp lw 2";
  }
  gp << "\nset title 'r_R'\nset ylabel 'r_R'\nset key bottom left font ',9'\nplot ";
  for (std::size_t i = 0; i < names.size(); ++i) {
    gp << (i ? ", " : "") << "'effect.csv' u 1:" << 3 + names.size() + i << " w lp lw 2";
  }
  gp << "\nunset multiplot\nunset logscale y\n"
        "set output 'step.png'\nset key top right font ',10'\nset title 'reference step, first "
        "output: plain "
        "delayed loop against the predictor (predictor = the no-delay curve, d h later)'\n"
        "set xlabel 't (s)'\nset ylabel 'first output (UH-60: theta, rad)'\nset xrange [0:5]\nset "
        "yrange ["
     << y_lo << ":" << y_hi << "]\nplot ";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    gp << (i ? ", " : "") << "'step.csv' u 1:" << i + 2 << " w l lw 2";
  }
  gp << "\n";
  files["plots.gp"] = gp.str();
  render_gnuplot(files, "plots.gp", {"radius.png", "fragility.png", "step.png"});
  return files;
}

DelayLoop uh60_delay_loop(double h, const std::string& solver) {
  require_sample_time(h);
  solver_info(solver);
  DelayLoop loop{"uh60", models::uh60_plant(),
                 controllable_companion(models::uh60_pitch_controller()),
                 uh60_implementation_forms(h, solver)};
  loop.forms.back().name = "optimal (d = 0)";
  return loop;
}

DelayLoop case_delay_loop(const CaseFile& c, double h, const std::string& solver) {
  if (!c.controller) throw InvalidArgument(c.source + ": the case defines no controller");
  require_sample_time(h);
  solver_info(solver);
  const auto [plant_h, controller_h] = case_models_at(c, h);
  // The models as the case gives them: continuous (fractional delays, exact between samples), or
  // discrete at h (integer delays only; no continuous controller then).
  auto [plant, controller] = case_models_as_given(c, "delay");
  DelayLoop loop{c.name, plant, controller.is_discrete() ? std::nullopt : std::optional(controller),
                 case_named_realizations(controller_h)};
  loop.forms.push_back(
      {"optimal (d = 0)", best_realization(sampled_loop_search(plant_h, controller_h, {},
                                                               study_sample_time_field(c, "--h")),
                                           solver, c.name)});
  return loop;
}

DelayReportOptions with_step_run_for(const DelayLoop& loop, DelayReportOptions options) {
  options.step_duration = step_run_length(sampled_plant(loop, options.sample_time),
                                          loop.forms.front().controller, options.step_duration);
  return options;
}

json delay_report(const DelayReportOptions& o) {
  check_delay_options(o);  // before the search
  return delay_report(uh60_delay_loop(o.sample_time, o.solver), o);
}

std::map<std::string, std::string> delay_report_files(const DelayReportOptions& o) {
  check_delay_options(o);
  return delay_report_files(uh60_delay_loop(o.sample_time, o.solver), o);
}

}  // namespace keel::studies
