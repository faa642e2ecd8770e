#include "studies/stability_analysis.hpp"
#include "base/numbers.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <vector>

#include "base/error.hpp"
#include "models/quadrotor_lqg.hpp"
#include "models/uh60.hpp"
#include "problems/case_file.hpp"
#include "studies/gnuplot.hpp"
#include "studies/json_util.hpp"
#include "synthesis/circle.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/nyquist.hpp"

namespace keel::studies {

using nlohmann::json;

namespace {

using cd_t = std::complex<double>;

struct Run {
  std::string name;
  bool inside;
  NonlinearLoopSimulation sim;
};

struct LoopArtifacts {
  NyquistResult nyquist;
  LargestSector sector;
  std::vector<Run> runs;
};

json analyze_loop(const StateSpace& plant, const StateSpace& controller, const Eigen::VectorXd& x0,
                  double t_end, LoopArtifacts& art) {
  json j;
  j["loop"] = plant.is_discrete() ? "discrete" : "continuous";
  j["sample_time"] = plant.sample_time();
  art.nyquist = generalized_nyquist(plant, controller);
  const NyquistResult& ny = art.nyquist;
  const ClosedLoop cl = form_closed_loop(plant, controller);
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(cl.A_cl()).eigenvalues();
  int unstable = 0;
  for (Eigen::Index k = 0; k < ev.size(); ++k)
    unstable += !is_stable_eigenvalue(ev[k], cl.sample_time);
  j["open_loop_unstable"] = ny.open_loop_unstable;
  j["open_loop_boundary"] = ny.open_loop_boundary;
  j["clockwise_encirclements"] = ny.clockwise_encirclements;
  j["winding"] = ny.winding;
  j["closed_loop_unstable_nyquist"] = ny.closed_loop_unstable;
  j["closed_loop_unstable_eigenvalues"] = unstable;
  j["reliable"] = ny.reliable;
  j["contour_samples"] = ny.samples.size();
  j["min_abs_det"] = ny.min_abs_det;
  j["closed_loop_poles"] = poles_json(ev);
  json margins = json::array();
  const std::vector<LoopMargins> lm = loop_at_a_time_margins(plant, controller);
  for (std::size_t i = 0; i < lm.size(); ++i) {
    margins.push_back({{"channel", i + 1},
                       {"gain_increase", number_or_null(lm[i].gain_increase)},
                       {"gain_increase_frequency", number_or_null(lm[i].gain_increase_frequency)},
                       {"gain_decrease", lm[i].gain_decrease},
                       {"gain_decrease_frequency", number_or_null(lm[i].gain_decrease_frequency)},
                       {"phase_deg", number_or_null(lm[i].phase * 180.0 / kPi)},
                       {"phase_frequency", number_or_null(lm[i].phase_frequency)}});
  }
  j["margins"] = margins;
  const DiskMargins d = disk_margins(plant, controller);
  j["disk"] = {{"alpha", d.alpha},
               {"frequency", number_or_null(d.alpha_frequency)},
               {"gain_low", d.gain_low},
               {"gain_high", number_or_null(d.gain_high)},
               {"phase_deg", d.phase * 180.0 / kPi},
               {"return_difference", d.return_difference},
               {"return_difference_frequency", number_or_null(d.return_difference_frequency)}};
  art.sector = largest_certified_sector(plant, controller, SectorFamily::AroundNominal, true);
  if (art.sector.exists) {
    const CircleTestResult t = circle_test(plant, controller, art.sector.sector);
    j["sector_around_nominal"] = {{"e", art.sector.parameter},
                                  {"lower", art.sector.sector.lower},
                                  {"upper", art.sector.sector.upper},
                                  {"min_margin", t.min_margin},
                                  {"min_frequency", number_or_null(t.min_frequency)}};
  } else {
    j["sector_around_nominal"] = nullptr;
  }
  const LargestSector z = largest_certified_sector(plant, controller, SectorFamily::FromZero, true);
  j["sector_from_zero"] = z.exists ? json{{"k", number_or_null(z.parameter)}} : json(nullptr);

  // Simulations.
  art.runs.clear();
  if (art.sector.exists) {
    const double e = 0.95 * art.sector.parameter;
    art.runs.push_back({"wobble (1 + 0.95e cos(v/0.01)) v", true,
                        simulate_nonlinear_loop(
                            plant, controller,
                            [e](const Eigen::VectorXd& v, double) {
                              return Eigen::VectorXd(v.array() *
                                                     (1.0 + e * (v.array() / 0.01).cos()));
                            },
                            x0, t_end)});
    art.runs.push_back({"switching gain 1 +- 0.95e", true,
                        simulate_nonlinear_loop(
                            plant, controller,
                            [e](const Eigen::VectorXd& v, double t) {
                              return Eigen::VectorXd(
                                  v * (1.0 + e * (std::sin(3.0 * t) > 0 ? 1.0 : -1.0)));
                            },
                            x0, t_end)});
  }
  if (plant.is_siso() && lm[0].closed_loop_stable) {
    auto gain_run = [&](const std::string& name, double k) {
      art.runs.push_back(
          {name, false,
           simulate_nonlinear_loop(
               plant, controller,
               [k](const Eigen::VectorXd& v, double) { return Eigen::VectorXd(k * v); }, x0,
               t_end)});
    };
    if (std::isfinite(lm[0].gain_increase))
      gain_run("gain 1.02 x gain margin", 1.02 * lm[0].gain_increase);
    if (lm[0].gain_decrease > 0.0)
      gain_run("gain 0.98 x lower gain margin", 0.98 * lm[0].gain_decrease);
  }
  json sims = json::array();
  for (const Run& r : art.runs) {
    sims.push_back({{"name", r.name},
                    {"inside", r.inside},
                    {"diverged", r.sim.diverged},
                    {"final_ratio", number_or_null(r.sim.final_ratio)},
                    {"t_end", r.sim.t.back()}});
  }
  j["simulations"] = sims;
  return j;
}

std::string fmt(const json& v, int digits = 5) {
  if (v.is_null()) return "inf / none";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer()) return std::to_string(v.get<long>());
  std::ostringstream s;
  s << std::setprecision(digits) << v.get<double>();
  return s.str();
}

}  // namespace

StabilityLoop builtin_stability_loop(const std::string& name) {
  if (name == "uh60" || name == "uh60-deg") {
    const auto v =
        name == "uh60" ? models::Uh60Variant::RadianConsistent : models::Uh60Variant::Tabulated;
    StabilityLoop c{name, models::uh60_plant(v),
                    controllable_companion(models::uh60_pitch_controller()),
                    Eigen::VectorXd::Zero(6)};
    c.x0(2) = 0.1;  // theta, rad
    return c;
  }
  if (name == "quadrotor") {
    const models::AttitudeLqg lqg = models::hover_attitude_lqg();
    StabilityLoop c{name, lqg.plant, lqg.controller, Eigen::VectorXd::Zero(12)};
    c.x0.head(6).setConstant(0.5);  // seed: angles 0.5 rad, rates 0.5 rad/s
    return c;
  }
  std::string msg("case: unknown case '");
  msg += name;
  msg += "', expected uh60, uh60-deg or quadrotor";
  throw InvalidArgument(msg);
}

StabilityLoop case_stability_loop(const CaseFile& c) {
  if (!c.controller) throw InvalidArgument(c.source + ": the case defines no controller");
  // The case's models as given: continuous ones before any discretization, or discrete ones
  // (whose loop is then the only one analyzed).
  auto [plant, controller] = case_models_as_given(c, "the stability analysis");
  StabilityLoop loop{c.name, std::move(plant), std::move(controller), Eigen::VectorXd()};
  loop.x0 = Eigen::VectorXd::Zero(loop.plant.order() + loop.controller.order());
  loop.x0.head(loop.plant.order()).setConstant(0.1);
  loop.plant_discretization = c.plant_discretization;
  loop.controller_discretization = c.controller_discretization;
  return loop;
}

json stability_analysis(const StabilityLoop& c, const StabilityAnalysisOptions& options) {
  if (!(options.sample_time >= 0.0) || !std::isfinite(options.sample_time)) {
    throw InvalidArgument("--h: expected a finite sample time >= 0 (s)");
  }
  if (!(options.t_end > 0.0) || !(options.t_end <= 1e5)) {
    throw InvalidArgument("--t-end: expected 0 < t_end <= 1e5 (s)");
  }
  if (c.plant.is_discrete() && options.sample_time > 0.0) {
    throw InvalidArgument("--h: does not apply to the discrete loop of " + c.name +
                          " (it is analyzed at its own sample time, " +
                          std::to_string(c.plant.sample_time()) + " s)");
  }
  if (c.x0.size() != c.plant.order() + c.controller.order()) {
    throw InvalidArgument(
        "stability_analysis: x0 has " + std::to_string(c.x0.size()) + " entries, expected the " +
        std::to_string(c.plant.order() + c.controller.order()) + " plant and controller states");
  }
  // The simulations' length, before any work: t_end / h steps of the discrete or sampled loop.
  check_nonlinear_run_length(options.t_end,
                             c.plant.is_discrete() ? c.plant.sample_time() : options.sample_time);
  json out;
  out["case"] = c.name;
  out["convention"] =
      "u = K(s) y added to the plant input; L = -K P; N_cw = clockwise encirclements of 0 by "
      "det(I + L); Z = P_ol + N_cw; nonlinearity u = phi(v) at the plant input";
  LoopArtifacts art;
  out["loops"] = json::array();
  out["loops"].push_back(analyze_loop(c.plant, c.controller, c.x0, options.t_end, art));
  if (options.sample_time > 0.0) {
    const StateSpace Pd = discretize(c.plant, options.sample_time, c.plant_discretization);
    const StateSpace Kd =
        discretize(c.controller, options.sample_time, c.controller_discretization);
    LoopArtifacts dart;
    out["loops"].push_back(analyze_loop(Pd, Kd, c.x0, options.t_end, dart));
  }
  return out;
}

std::string stability_analysis_markdown(const json& a) {
  std::ostringstream md;
  md << "# keel stability analysis: " << a["case"].get<std::string>() << "\n\n"
     << "Convention: " << a["convention"].get<std::string>()
     << " (docs/stability-analysis.md).\n\n";
  for (const json& l : a["loops"]) {
    md << "## " << l["loop"].get<std::string>() << " loop";
    if (l["sample_time"].get<double>() > 0) md << " (h = " << fmt(l["sample_time"]) << " s)";
    md << "\n\n| quantity | value |\n|---|---|\n"
       << "| open-loop unstable poles (plant + controller) | " << fmt(l["open_loop_unstable"])
       << " |\n"
       << "| open-loop poles on the boundary (indented) | " << fmt(l["open_loop_boundary"])
       << " |\n"
       << "| clockwise encirclements of 0 by det(I + L) | " << fmt(l["clockwise_encirclements"])
       << " (winding " << fmt(l["winding"], 8) << ") |\n"
       << "| closed-loop unstable poles, Nyquist | " << fmt(l["closed_loop_unstable_nyquist"])
       << " |\n"
       << "| closed-loop unstable poles, eigenvalues | "
       << fmt(l["closed_loop_unstable_eigenvalues"]) << " |\n"
       << "| count reliable | " << fmt(l["reliable"]) << " (" << fmt(l["contour_samples"])
       << " contour samples, min |det(I + L)| " << fmt(l["min_abs_det"]) << ") |\n";
    const json& d = l["disk"];
    md << "| symmetric disk margin alpha | " << fmt(d["alpha"]) << " at " << fmt(d["frequency"])
       << " rad/s: gains [" << fmt(d["gain_low"]) << ", " << fmt(d["gain_high"]) << "], phase +-"
       << fmt(d["phase_deg"]) << " deg |\n"
       << "| min sigma_min(I + L) | " << fmt(d["return_difference"]) << " at "
       << fmt(d["return_difference_frequency"]) << " rad/s |\n";
    const json& s = l["sector_around_nominal"];
    if (s.is_null()) {
      md << "| certified sector [1 - e, 1 + e] | none |\n";
    } else {
      md << "| certified sector [1 - e, 1 + e] | e = " << fmt(s["e"], 6) << ": ["
         << fmt(s["lower"], 6) << ", " << fmt(s["upper"], 6) << "] |\n";
    }
    md << "| certified sector [0, k] | "
       << (l["sector_from_zero"].is_null() ? std::string("none") : fmt(l["sector_from_zero"]["k"]))
       << " |\n\nLoop-at-a-time margins at the plant input (gain factors on the loop; the closed "
          "loop is stable for gains strictly between them):\n\n"
          "| channel | lower gain margin | at (rad/s) | upper gain margin | at (rad/s) | phase "
          "margin (deg) | at (rad/s) |\n|---|---|---|---|---|---|---|\n";
    for (const json& m : l["margins"]) {
      md << "| " << fmt(m["channel"]) << " | " << fmt(m["gain_decrease"]) << " | "
         << fmt(m["gain_decrease_frequency"]) << " | " << fmt(m["gain_increase"]) << " | "
         << fmt(m["gain_increase_frequency"]) << " | " << fmt(m["phase_deg"]) << " | "
         << fmt(m["phase_frequency"]) << " |\n";
    }
    md << "\nSimulations (state norm relative to the initial one at the end):\n\n"
          "| run | in the certified sector | diverged | final ratio | t (s) "
          "|\n|---|---|---|---|---|\n";
    for (const json& r : l["simulations"]) {
      md << "| " << r["name"].get<std::string>() << " | " << fmt(r["inside"]) << " | "
         << fmt(r["diverged"]) << " | " << fmt(r["final_ratio"], 3) << " | " << fmt(r["t_end"])
         << " |\n";
    }
    md << "\n";
  }
  md << "![eigenloci](nyquist.png)\n\n![det](det.png)\n\n![circle](circle.png)\n\n"
        "![simulations](simulation.png)\n\nData: nyquist.csv, circle.csv, simulation.csv, "
        "analysis.json. Plots are of the first loop above; for MIMO loops the disk drawn beside "
        "the eigenloci is only an illustration (the MIMO certificate is the positive-realness "
        "test).\n";
  return md.str();
}

std::map<std::string, std::string> stability_analysis_report(
    const StabilityLoop& c, const StabilityAnalysisOptions& options) {
  const json a = stability_analysis(c, options);
  LoopArtifacts art;
  art.nyquist = generalized_nyquist(c.plant, c.controller);
  art.sector = largest_certified_sector(c.plant, c.controller, SectorFamily::AroundNominal, true);
  std::map<std::string, std::string> files;
  // Eigenloci at the positive axis samples (at most ~4000 rows).
  std::vector<double> w;
  std::vector<cd_t> dets;
  for (const NyquistSample& s : art.nyquist.samples) {
    if (!s.on_indentation && std::isfinite(s.frequency) && s.frequency > 0.0) {
      w.push_back(s.frequency);
      dets.push_back(s.det);
    }
  }
  const std::size_t stride = std::max<std::size_t>(1, w.size() / 4000);
  std::vector<double> ws;
  std::vector<cd_t> ds;
  for (std::size_t i = 0; i < w.size(); i += stride) ws.push_back(w[i]), ds.push_back(dets[i]);
  const Eigen::MatrixXcd loci = eigenloci(c.plant, c.controller, ws);
  const Eigen::Index m = loci.rows();
  std::ostringstream csv;
  csv << std::setprecision(10) << "w";
  for (Eigen::Index i = 0; i < m; ++i) csv << ",re_l" << i + 1 << ",im_l" << i + 1;
  csv << ",re_det,im_det,re_det_compressed,im_det_compressed\n";
  for (std::size_t k = 0; k < ws.size(); ++k) {
    csv << ws[k];
    for (Eigen::Index i = 0; i < m; ++i) {
      const auto z = loci(i, static_cast<Eigen::Index>(k));
      csv << "," << z.real() << "," << z.imag();
    }
    const double r = std::abs(ds[k]);
    const cd_t dc = r > 0 ? ds[k] / (1.0 + r) : ds[k];
    csv << "," << ds[k].real() << "," << ds[k].imag() << "," << dc.real() << "," << dc.imag()
        << "\n";
  }
  files["nyquist.csv"] = csv.str();
  std::ostringstream circ;
  circ << std::setprecision(10) << "theta,x,y\n";
  if (art.sector.exists) {
    const double k1 = art.sector.sector.lower, k2 = art.sector.sector.upper;
    const double cx = -0.5 * (1.0 / k1 + 1.0 / k2), r = 0.5 * (1.0 / k1 - 1.0 / k2);
    for (int i = 0; i <= 200; ++i) {
      const double th = 2.0 * kPi * i / 200.0;
      circ << th << "," << cx + r * std::cos(th) << "," << r * std::sin(th) << "\n";
    }
  }
  files["circle.csv"] = circ.str();
  // Simulations of the continuous loop (re-run; cheap).
  LoopArtifacts sim_art;
  (void)analyze_loop(c.plant, c.controller, c.x0, options.t_end, sim_art);
  std::ostringstream sim;
  sim << std::setprecision(8) << "t";
  std::size_t rows = 0;
  for (const Run& r : sim_art.runs) {
    sim << ",\"" << r.name << "\"";
    rows = std::max(rows, r.sim.t.size());
  }
  sim << "\n";
  const Run* longest = nullptr;
  for (const Run& r : sim_art.runs)
    if (!longest || r.sim.t.size() > longest->sim.t.size()) longest = &r;
  for (std::size_t i = 0; i < rows; ++i) {
    sim << longest->sim.t[i];
    for (const Run& r : sim_art.runs) {
      sim << ",";
      if (i < r.sim.state_norm.size()) sim << r.sim.state_norm[i];
    }
    sim << "\n";
  }
  files["simulation.csv"] = sim.str();

  std::ostringstream gp;
  gp << "set datafile separator ','\nset terminal pngcairo size 900,700\nset grid\n"
        "set output 'nyquist.png'\nset title 'eigenloci of L(jw) (solid w > 0, dashed w < 0) "
        "and the critical point -1'\nset xlabel 'Re'\nset ylabel 'Im'\nset size ratio -1\n"
        "set xrange [-4:2]\nset yrange [-3:3]\nplot ";
  for (Eigen::Index i = 0; i < m; ++i) {
    gp << "'nyquist.csv' u " << 2 + 2 * i << ":" << 3 + 2 * i << " w l lw 2 t 'l" << i + 1
       << "', '' u " << 2 + 2 * i << ":(-$" << 3 + 2 * i << ") w l dt 2 notitle, ";
  }
  gp << "'-' w p pt 7 ps 2 t 'critical point -1'\n-1,0\ne\n"
        "set output 'det.png'\nset title 'det(I + L) with radius r -> r/(1 + r); critical point "
        "0'\nset xrange [-1:1]\nset yrange [-1:1]\n";
  const int cdet = 2 + 2 * static_cast<int>(m) + 2;
  gp << "plot 'nyquist.csv' u " << cdet << ":" << cdet + 1 << " w l lw 2 t 'w > 0', '' u " << cdet
     << ":(-$" << cdet + 1 << ") w l dt 2 t 'w < 0', '-' w p pt 7 ps 2 t 'origin'\n0,0\ne\n"
     << "set output 'circle.png'\nset title 'circle criterion: Nyquist plot of L and the disk "
        "D(k1, k2) of the certified sector'\nset xrange [-4:2]\nset yrange [-3:3]\nplot ";
  for (Eigen::Index i = 0; i < m; ++i) {
    gp << "'nyquist.csv' u " << 2 + 2 * i << ":" << 3 + 2 * i << " w l lw 2 t 'l" << i + 1
       << "', '' u " << 2 + 2 * i << ":(-$" << 3 + 2 * i << ") w l dt 2 notitle, ";
  }
  gp << (art.sector.exists ? "'circle.csv' u 2:3 w l lw 2 lc rgb 'red' t 'disk D(k1,k2)', " : "")
     << "'-' w p pt 7 ps 1.5 t '-1'\n-1,0\ne\n"
     << "set output 'simulation.png'\nset size noratio\nset autoscale\nset logscale y\n"
        "set title 'state norm (inside the sector: should decay; outside: grows)'\n"
        "set xlabel 't (s)'\nset ylabel '||x||'\nset key autotitle columnhead\n";
  if (!sim_art.runs.empty()) {
    gp << "plot ";
    for (std::size_t i = 0; i < sim_art.runs.size(); ++i) {
      gp << (i ? ", " : "") << "'simulation.csv' u 1:" << i + 2 << " w l lw 2";
    }
    gp << "\n";
  }
  files["plots.gp"] = gp.str();
  std::vector<std::string> pngs{"nyquist.png", "det.png", "circle.png"};
  if (!sim_art.runs.empty()) pngs.push_back("simulation.png");
  render_gnuplot(files, "plots.gp", pngs);
  files["analysis.json"] = a.dump(2);
  files["report.md"] = stability_analysis_markdown(a);
  return files;
}

}  // namespace keel::studies
