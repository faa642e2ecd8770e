#include "studies/quadrotor_realize.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <iomanip>
#include <limits>
#include <memory>
#include <sstream>

#include "base/error.hpp"
#include "models/quadrotor_lqg.hpp"
#include "solvers/registry.hpp"
#include "studies/bounds.hpp"
#include "studies/json_util.hpp"
#include "studies/realize.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/sensitivity_balancing.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel::studies {

namespace {

using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A form together with the similarity T (relative to the given realization) that produced it.
struct Form {
  std::string name;
  StateSpace system;
  Eigen::MatrixXd T;
};

StateSpace given_controller() {
  return models::hover_attitude_lqg().controller;
}

StateSpace hover_plant() {
  return models::hover_attitude_lqg().plant;
}

// The forms of quadrotor_controller_forms() with their T; `skipped` gets "name: reason" for a
// form that does not exist for this controller.
std::vector<Form> forms_with_transforms(std::vector<std::string>* skipped) {
  const models::AttitudeLqg lqg = models::hover_attitude_lqg();
  const StateSpace& k = lqg.controller;
  const Eigen::Index n = k.order();
  std::vector<Form> out;
  out.push_back(
      {"observer form (given: A - B K - L C, L, -K, 0)", k, Eigen::MatrixXd::Identity(n, n)});
  auto add_krylov = [&](const std::string& name, const Eigen::MatrixXd& T) {
    // Only when the block Krylov matrix is square and well conditioned enough to be a form.
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(T);
    const double rcond = svd.singularValues()(n - 1) / svd.singularValues()(0);
    if (T.rows() != n || T.cols() != n || !(rcond > 1e-12)) {
      if (skipped) skipped->push_back(name + ": Krylov matrix singular or not square");
      return;
    }
    out.push_back({name, similarity_transform(k, T), T});
  };
  if (k.inputs() * 2 == n) {
    Eigen::MatrixXd Tc(n, n);
    Tc << k.B(), k.A() * k.B();
    add_krylov("block controllable companion (T = [B_c, A_c B_c])", Tc);
  }
  if (k.outputs() * 2 == n) {
    Eigen::MatrixXd O(n, n);
    O << k.C(), k.C() * k.A();
    add_krylov("block observable companion (T^-1 = [C_c; C_c A_c])", O.inverse());
  }
  auto add = [&](const std::string& name, const TransformedRealization& r) {
    out.push_back({name, r.system, r.T});
  };
  add("modal (real, unscaled)", modal_form(k));
  add("normalized modal (equal input/output norm)", normalized_modal_form(k));
  ModalOptions unit;
  unit.scaling = ModalScaling::UnitOutputGain;
  add("modal, unit output gains", modal_form(k, unit));
  try {
    add("balanced", balanced_realization(k));
  } catch (const std::exception& e) {
    if (skipped) skipped->push_back(std::string("balanced: ").append(e.what()));
  }
  add("ordered real Schur", schur_form(k));
  const Eigen::MatrixXd Tsb =
      sensitivity_balancing_transform(form_closed_loop(lqg.plant, k), SensitivityBalancingOptions{})
          .T;
  out.push_back({"Schur/QR sensitivity-balanced start", similarity_transform(k, Tsb), Tsb});
  return out;
}

double tf_error(const StateSpace& a, const StateSpace& ref) {
  double worst = 0.0;
  for (int i = 0; i <= 40; ++i) {
    const double w = std::pow(10.0, -2.0 + 5.0 * i / 40.0);
    const Eigen::MatrixXcd ga = a.frequency_response(w), gr = ref.frequency_response(w);
    const Eigen::JacobiSVD<Eigen::MatrixXcd> d(ga - gr), r(gr);
    worst = std::max(worst, d.singularValues()(0) / r.singularValues()(0));
  }
  return worst;
}

double condition(const Eigen::MatrixXd& T) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(T);
  return svd.singularValues()(0) / svd.singularValues()(svd.singularValues().size() - 1);
}

struct Measure {
  double psi = kNaN, rr = kNaN;
};

Measure measure(const StateSpace& plant, const StateSpace& controller,
                const RealizationSearchOptions& o) {
  Measure m;
  const ClosedLoop cl = form_closed_loop(plant, controller);
  m.psi = psi_total(cl, o.fragility);
  m.rr = real_stability_radius(cl, o.radius).radius;
  return m;
}

// One row: the continuous realization similarity_transform(given, T), measured in the
// continuous loop and (h > 0) Tustin-discretized in the ZOH loop.
json row(const std::string& name, const std::string& kind, const std::string& source,
         const StateSpace& realization, const Eigen::MatrixXd& T, const StateSpace& plant,
         const StateSpace& given, double h, const RealizationSearchOptions& o) {
  const Measure c = measure(plant, realization, o);
  Measure d;
  if (h > 0.0) {
    d = measure(discretize(plant, h), discretize(realization, h, Discretization::Tustin), o);
  }
  return {{"name", name},
          {"kind", kind},
          {"source", source},
          {"psi_total", number_or_null(c.psi)},
          {"real_radius", number_or_null(c.rr)},
          {"psi_total_discrete", number_or_null(d.psi)},
          {"real_radius_discrete", number_or_null(d.rr)},
          {"tf_max_rel_error", tf_error(realization, given)},
          {"condition", condition(T)}};
}

std::string sci_or_blank(const json& v, int prec = 4) {
  if (!v.is_number()) return "";
  std::ostringstream os;
  os << std::setprecision(prec) << std::scientific << v.get<double>();
  return os.str();
}

std::string fixed(double v, int prec) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(prec) << v;
  return os.str();
}

}  // namespace

RealizationSearch quadrotor_realization_search(double sample_time,
                                               const RealizationSearchOptions& options) {
  if (!(sample_time >= 0.0) || !std::isfinite(sample_time)) {
    std::string msg("--h: sample time ");
    msg.append(std::to_string(sample_time))
        .append(" s, expected 0 (continuous) or a positive number of seconds");
    throw InvalidArgument(msg);
  }
  StateSpace plant = hover_plant();
  StateSpace ctrl = given_controller();
  if (sample_time > 0.0) {
    plant = discretize(plant, sample_time);
    ctrl = discretize(ctrl, sample_time, Discretization::Tustin);
  }
  return RealizationSearch(plant, ctrl, options);
}

std::vector<ControllerForm> quadrotor_controller_forms() {
  std::vector<ControllerForm> out;
  for (Form& f : forms_with_transforms(nullptr)) out.push_back({f.name, f.system, 0.0});
  return out;
}

json quadrotor_realization_table(const QuadrotorRealizeOptions& opt) {
  if (opt.discrete_search && !(opt.sample_time > 0.0)) {
    throw InvalidArgument("quadrotor realization table: a discrete search needs sample_time > 0");
  }
  const models::AttitudeLqg lqg = models::hover_attitude_lqg();
  const StateSpace& plant = lqg.plant;
  const StateSpace& given = lqg.controller;
  const double h = opt.sample_time;

  json out;
  out["case"] = "quadrotor-hover-lqg";
  out["sample_time"] = h;
  out["controller"] = {{"A", matrix_json(given.A())},
                       {"B", matrix_json(given.B())},
                       {"C", matrix_json(given.C())},
                       {"D", matrix_json(given.D())},
                       {"K", matrix_json(lqg.K)},
                       {"L", matrix_json(lqg.L)},
                       {"W", matrix_json(lqg.W)},
                       {"V", matrix_json(lqg.V)},
                       {"regulator_poles", poles_json(lqg.regulator.closed_loop_eigenvalues)},
                       {"estimator_poles", poles_json(lqg.estimator.closed_loop_eigenvalues)},
                       {"controller_poles", poles_json(given.poles())}};

  std::vector<std::string> skipped;
  const std::vector<Form> forms = forms_with_transforms(&skipped);
  std::vector<ControllerForm> cforms;
  json rows = json::array();
  for (const Form& f : forms) {
    cforms.push_back({f.name, f.system, 0.0});
    rows.push_back(row(f.name, "standard", "", f.system, f.T, plant, given, h, {}));
  }
  out["skipped_forms"] = skipped;
  // Bounds over every realization for the default measures (studies/bounds.hpp).
  out["certificates"] = {
      {"continuous", realization_bounds_json(form_closed_loop(plant, given), FragilityOptions{})}};
  if (h > 0.0) {
    out["certificates"]["discrete"] = realization_bounds_json(
        form_closed_loop(discretize(plant, h), discretize(given, h, Discretization::Tustin)),
        FragilityOptions{});
  }

  struct Objective {
    RealizationObjective objective;
    const std::vector<std::string>* solvers;
    const char* label;
  };
  const std::vector<Objective> objectives{
      {RealizationObjective::Psi, &opt.psi_solvers, "min Psi_total"},
      {RealizationObjective::RealRadius, &opt.radius_solvers, "max r_R"},
      {RealizationObjective::Mixed, &opt.mixed_solvers, "mixed (0.5 log Psi - 0.5 log r_R)"}};
  json searches = json::array();
  json skipped_starts = json::array();
  for (const bool discrete : {false, true}) {
    if (discrete && !opt.discrete_search) continue;
    const double hs = discrete ? h : 0.0;
    const std::string loop = discrete ? "discrete" : "continuous";
    for (const Objective& obj : objectives) {
      if (obj.solvers->empty()) continue;
      RealizationSearchOptions so;
      so.objective = obj.objective;
      so.random_starts = opt.random_starts;
      const RealizationSearch search = quadrotor_realization_search(hs, so);
      if (skipped_starts.empty()) skipped_starts = search.skipped_starts();
      double best_f = std::numeric_limits<double>::infinity(), best_psi = best_f;
      std::string best_solver, best_start;
      Eigen::MatrixXd best_T;
      for (const std::string& name : *obj.solvers) {
        const std::unique_ptr<Solver> solver = make_solver(name);
        const RealizeResult result =
            realize_search(out["case"].get<std::string>(), search, *solver,
                           realization_solver_options(name, search, opt.tolerance), cforms);
        const json& r = result.report;
        json s = {{"loop", loop},
                  {"objective", to_string(obj.objective)},
                  {"solver", name},
                  {"runs", r["runs"]},
                  {"best", nullptr}};
        if (result.best) {
          const json& b = r["best"];
          s["best"] = {{"start", b["start"]},
                       {"psi_total", b["psi_total"]},
                       {"real_radius", b["real_radius"]}};
          const double psi = std::isfinite(result.best_psi) ? result.best_psi : kNaN;
          const double rr = std::isfinite(result.best_real_radius) ? result.best_real_radius : kNaN;
          const double f =
              obj.objective == RealizationObjective::Psi ? std::log(psi)
              : obj.objective == RealizationObjective::RealRadius
                  ? -std::log(rr)
                  : so.mix_weight * std::log(psi) - (1.0 - so.mix_weight) * std::log(rr);
          // Ties (r_R is flat along many T): within 1e-6 in f, the lower Psi wins.
          if (f < best_f - 1e-6 || (f <= best_f + 1e-6 && psi < best_psi)) {
            best_f = std::min(f, best_f);
            best_psi = psi;
            best_T = result.best_T;
            best_start = result.best_start;
            best_solver = name;
          }
        }
        searches.push_back(s);
      }
      if (best_solver.empty()) continue;
      const Eigen::MatrixXd& T = best_T;
      std::string source(loop);
      source.append(" search, ").append(best_solver).append(" from ");
      source.append(best_start);
      std::string name(obj.label);
      name.append(" optimum (").append(loop).append(" loop)");
      rows.push_back(
          row(name, "optimum", source, similarity_transform(given, T), T, plant, given, h, {}));
    }
  }
  out["rows"] = rows;
  out["searches"] = searches;
  out["skipped_starts"] = skipped_starts;
  return out;
}

std::string quadrotor_realization_markdown(const json& t) {
  std::ostringstream md;
  const double h = t["sample_time"].get<double>();
  md << "# keel: quadrotor hover LQG attitude controller, realization table\n\n"
     << "Plant: rotational subsystem at hover (states phi, phid, theta, thetad, psi, psid; inputs "
        "u2..u4; outputs phi, theta, psi). Controller: hover LQR on a steady-state Kalman filter, "
        "order 6, 3 inputs, 3 outputs (docs/quadrotor-lqg.md).\n\n";
  auto poles = [&](const json& p) {
    std::string s;
    for (const json& z : p) {
      if (!s.empty()) s.append(", ");
      const double re = z[0], im = z[1];
      s.append(fixed(re, 3));
      if (im != 0.0) s.append(im < 0 ? " - " : " + ").append(fixed(std::abs(im), 3)).append("j");
    }
    return s;
  };
  md << "- regulator poles eig(A - B K): " << poles(t["controller"]["regulator_poles"]) << "\n"
     << "- estimator poles eig(A - L C): " << poles(t["controller"]["estimator_poles"]) << "\n"
     << "- controller poles eig(A_c): " << poles(t["controller"]["controller_poles"]) << "\n\n";
  md << "## Realizations\n\nPsi_total: additive perturbations of every entry of X = [D_c C_c; "
        "B_c A_c], unit eigenvalue weights. r_R: real stability radius for unstructured real "
        "perturbations of X. Discrete columns: plant by ZOH, controller by Tustin, h = "
     << h << " s.\n\n";
  md << "| realization | Psi_total | r_R | Psi_total (h) | r_R (h) | cond(T) | max rel. TF error "
        "|\n|---|---|---|---|---|---|---|\n";
  for (const json& r : t["rows"]) {
    std::string name = r["name"].get<std::string>();
    if (r["kind"] == "optimum") name = std::string("**").append(name).append("**");
    md << "| " << name << " | " << sci_or_blank(r["psi_total"]) << " | "
       << sci_or_blank(r["real_radius"]) << " | " << sci_or_blank(r["psi_total_discrete"]) << " | "
       << sci_or_blank(r["real_radius_discrete"]) << " | " << sci_or_blank(r["condition"], 2)
       << " | " << sci_or_blank(r["tf_max_rel_error"], 1) << " |\n";
  }
  for (const json& r : t["rows"]) {
    if (r["kind"] == "optimum") {
      md << "\n- " << r["name"].get<std::string>() << ": " << r["source"].get<std::string>();
    }
  }
  md << "\n\nBounds over every realization (docs/certificates.md):";
  for (const char* loop : {"continuous", "discrete"}) {
    if (!t["certificates"].contains(loop)) continue;
    md << "\n- " << loop << " loop: " << bounds_text(t["certificates"][loop]);
  }
  if (!t["skipped_forms"].empty()) {
    md << "\n\nForms not built:";
    for (const json& s : t["skipped_forms"]) md << "\n- " << s.get<std::string>();
  }
  md << "\n\n## Solver runs\n\n| loop | objective | solver | start | status | Psi_total | r_R | "
        "iters | f evals | g evals | ms |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& s : t["searches"]) {
    for (const json& run : s["runs"]) {
      md << "| " << s["loop"].get<std::string>() << " | " << s["objective"].get<std::string>()
         << " | " << s["solver"].get<std::string>() << " | " << run["start"].get<std::string>()
         << " | " << run["status"].get<std::string>() << " | " << sci_or_blank(run["psi_total"])
         << " | " << sci_or_blank(run["real_radius"]) << " | " << run["iterations"] << " | "
         << run["objective_evaluations"] << " | " << run["gradient_evaluations"] << " | "
         << fixed(1e3 * run["wall_time_s"].get<double>(), 2) << " |\n";
    }
  }
  return md.str();
}

std::map<std::string, std::string> quadrotor_realization_report(
    const QuadrotorRealizeOptions& options) {
  const json t = quadrotor_realization_table(options);
  return {{"report.md", quadrotor_realization_markdown(t)}, {"table.json", t.dump(2) + "\n"}};
}

}  // namespace keel::studies
