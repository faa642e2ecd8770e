#include "studies/certify.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include "base/error.hpp"
#include "models/quadrotor_lqg.hpp"
#include "models/uh60.hpp"
#include "problems/case_file.hpp"
#include "problems/input_file.hpp"
#include "studies/json_util.hpp"
#include "studies/quadrotor_realize.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/exact_stability.hpp"
#include "synthesis/finite_precision.hpp"

namespace keel::studies {

using nlohmann::json;

namespace {

Eigen::MatrixXd matrix_field(const json& j, const std::string& where, const char* key) {
  if (!j.contains(key)) throw InvalidArgument(where + ": " + key + ": missing");
  const json& rows = j[key];
  const std::string field = where + ": " + key;
  if (!rows.is_array()) throw InvalidArgument(field + ": expected an array of rows");
  const std::size_t cols = rows.empty() ? 0 : (rows[0].is_array() ? rows[0].size() : 0);
  Eigen::MatrixXd M(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].is_array() || rows[i].size() != cols) {
      throw InvalidArgument(field + ": row " + std::to_string(i) + " is not an array of " +
                            std::to_string(cols) + " numbers");
    }
    for (std::size_t k = 0; k < cols; ++k) {
      if (!rows[i][k].is_number() || !std::isfinite(rows[i][k].get<double>())) {
        throw InvalidArgument(field + ": entry (" + std::to_string(i) + ", " + std::to_string(k) +
                              ") is not a finite number");
      }
      M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = rows[i][k].get<double>();
    }
  }
  return M;
}

std::string sci_or_dash(const json& v, int prec = 3) {
  if (!v.is_number()) return "-";
  std::ostringstream os;
  os << std::scientific << std::setprecision(prec) << v.get<double>();
  return os.str();
}

}  // namespace

CertifyCase builtin_certify_case(const std::string& name) {
  if (name == "uh60") {
    return {name, models::uh60_plant(models::Uh60Variant::RadianConsistent),
            uh60_controller_forms()};
  }
  if (name == "uh60-deg") {
    return {name, models::uh60_plant(models::Uh60Variant::Tabulated), uh60_controller_forms()};
  }
  if (name == "quadrotor") {
    return {name, models::hover_attitude_lqg().plant, quadrotor_controller_forms()};
  }
  throw InvalidArgument("certify: unknown case '" + name +
                        "', expected uh60, uh60-deg, quadrotor or a case file (FILE.json)");
}

StateSpace read_realization_file(const std::string& path) {
  const std::string text =
      read_input_file(path, kMaxRealizationFileBytes, "--realization", "a realization file");
  const json j = parse_json_document(text, "--realization: " + path);
  if (!j.is_object()) {
    throw InvalidArgument("--realization: " + path + ": not a JSON object (got " +
                          std::string(j.type_name()) + ")");
  }
  const bool report = j.contains("best");
  if (report && !j["best"].is_object()) {
    throw InvalidArgument("--realization: " + path +
                          ": best: null (the realize run accepted no realization)");
  }
  const json& r = report ? j["best"] : j;
  const std::string where = "--realization: " + path + (report ? ": best" : "");
  double h = 0.0;
  const json& hs = report ? j : r;
  if (hs.contains("sample_time")) {
    if (!hs["sample_time"].is_number() || !(hs["sample_time"].get<double>() >= 0.0)) {
      throw InvalidArgument("--realization: " + path +
                            ": sample_time: expected a number of seconds >= 0");
    }
    h = hs["sample_time"].get<double>();
  }
  const Eigen::MatrixXd A = matrix_field(r, where, "A"), D = matrix_field(r, where, "D");
  Eigen::MatrixXd B = matrix_field(r, where, "B"), C = matrix_field(r, where, "C");
  const Eigen::Index n = A.rows();
  // A static gain (no states): JSON cannot give the sizes of the empty B (0 x inputs) and C
  // (outputs x 0), so they come from D.
  if (n == 0 && B.size() == 0 && C.size() == 0) {
    B.resize(0, D.cols());
    C.resize(D.rows(), 0);
  }
  if (A.cols() != n) throw InvalidArgument(where + ": A: not square");
  if (B.rows() != n && n > 0) {
    throw InvalidArgument(where + ": B: " + std::to_string(B.rows()) + " rows, A has " +
                          std::to_string(n));
  }
  if (C.cols() != n && n > 0) {
    throw InvalidArgument(where + ": C: " + std::to_string(C.cols()) + " columns, A has " +
                          std::to_string(n));
  }
  if (D.rows() != C.rows() || D.cols() != B.cols()) {
    throw InvalidArgument(where + ": D: " + std::to_string(D.rows()) + " x " +
                          std::to_string(D.cols()) + ", expected outputs x inputs = " +
                          std::to_string(C.rows()) + " x " + std::to_string(B.cols()));
  }
  return StateSpace(A, B, C, D, h);
}

namespace {

// The largest entry of M in magnitude, 0 for an empty M.
double max_abs(const Eigen::MatrixXcd& M) {
  return M.size() == 0 ? 0.0 : M.cwiseAbs().maxCoeff();
}

// s (continuous) or z (discrete) points at which two realizations of `reference` are compared:
// radii at the scale of the reference's poles (their magnitudes, or their distances to z = 1),
// at two angles off the real axis and off the stability boundary.
std::vector<std::complex<double>> comparison_points(const StateSpace& reference) {
  const std::complex<double> centre = reference.is_discrete() ? 1.0 : 0.0;
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  if (reference.order() > 0) {
    const Eigen::VectorXcd p = reference.poles();
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      const double r = std::abs(p[i] - centre);
      if (r > 0.0 && std::isfinite(r)) {
        lo = std::min(lo, r);
        hi = std::max(hi, r);
      }
    }
  }
  std::vector<double> radii{1.0};
  if (hi > 0.0) radii = {lo, std::sqrt(lo * hi), hi, 1.0};
  std::vector<std::complex<double>> points;
  for (double r : radii) {
    for (double angle : {1.1, 2.3}) points.push_back(centre + std::polar(r, angle));
  }
  return points;
}

}  // namespace

void require_realization_of(const StateSpace& realization, const StateSpace& controller,
                            const std::string& where) {
  auto mismatch = [&](const std::string& what, Eigen::Index got, Eigen::Index want) {
    throw InvalidArgument(where + ": " + std::to_string(got) + " " +
                          (got == 1 ? what.substr(0, what.size() - 1) : what) +
                          ", the controller has " + std::to_string(want) +
                          " (a realization of the controller has its inputs, outputs and order)");
  };
  if (realization.inputs() != controller.inputs()) {
    mismatch("inputs", realization.inputs(), controller.inputs());
  }
  if (realization.outputs() != controller.outputs()) {
    mismatch("outputs", realization.outputs(), controller.outputs());
  }
  if (realization.order() != controller.order()) {
    mismatch("states", realization.order(), controller.order());
  }
  // Both in one domain: a continuous model is taken to the other's sample time by Tustin, as
  // certify_report does; two discrete models at different sample times are refused there.
  StateSpace a = realization, b = controller;
  if (a.is_discrete() != b.is_discrete()) {
    if (a.is_discrete()) {
      b = discretize(b, a.sample_time(), Discretization::Tustin);
    } else {
      a = discretize(a, b.sample_time(), Discretization::Tustin);
    }
  } else if (a.is_discrete() && std::abs(a.sample_time() - b.sample_time()) >
                                    1e-12 * std::max(a.sample_time(), b.sample_time())) {
    return;
  }
  // The difference at each point relative to the larger of the two responses there (0 when
  // both are 0): a mode of the controller that the realization lacks shows where it dominates.
  double relative = 0.0;
  std::complex<double> at = 0.0;
  int compared = 0;
  const std::vector<std::complex<double>> points = comparison_points(b);
  for (const std::complex<double>& p : points) {
    Eigen::MatrixXcd ga, gb;
    try {
      ga = a.evaluate(p);
      gb = b.evaluate(p);
    } catch (const NumericalError&) {
      continue;  // (numerically) a pole of one of them: the other points decide
    }
    ++compared;
    const double local = std::max(max_abs(ga), max_abs(gb)), d = max_abs(ga - gb);
    const double r = d == 0.0 ? 0.0 : d / local;
    if (!(r <= relative)) {
      relative = r;
      at = p;
    }
  }
  if (compared == 0 || !(relative <= kRealizationTolerance)) {
    std::ostringstream os;
    os << std::setprecision(3);
    os << where << ": not a realization of the controller: its transfer function differs";
    if (compared == 0) {
      os << " (no comparison point is clear of the poles)";
    } else {
      os << " by " << relative << " relative to the larger response (at "
         << (a.is_discrete() ? "z = " : "s = ") << at.real() << (at.imag() < 0 ? " - " : " + ")
         << std::abs(at.imag()) << "j; compared at " << compared
         << " points with relative tolerance " << kRealizationTolerance << ")";
    }
    throw InvalidArgument(os.str());
  }
}

ControllerForm realization_form(const CertifyCase& c, const std::string& path) {
  ControllerForm f{"file " + path, read_realization_file(path), 0.0};
  if (!c.forms.empty())
    require_realization_of(f.system, c.forms.front().system, "--realization: " + path);
  return f;
}

json certify_report(const CertifyCase& c, double h, int bits) {
  if (!(h >= 0.0) || !std::isfinite(h)) {
    throw InvalidArgument("--h: sample time " + std::to_string(h) +
                          " s, expected 0 (continuous) or a positive number of seconds");
  }
  if (bits != 0 && (bits < 2 || bits > 32)) {
    throw InvalidArgument("--bits: " + std::to_string(bits) +
                          ", expected a fixed-point word length of 2..32 bits (0 = doubles)");
  }
  if (bits != 0 && h == 0.0) {
    throw InvalidArgument("--bits: fixed-point coefficients need a discrete loop (--h > 0)");
  }
  auto at_h = [h](const StateSpace& s, Discretization method, const std::string& what) {
    if (s.is_discrete()) {
      if (h == 0.0 || std::abs(s.sample_time() - h) > 1e-12 * h) {
        throw InvalidArgument(what + " is discrete with sample time " +
                              std::to_string(s.sample_time()) + " s, the loop's is " +
                              std::to_string(h) + " s (--h)");
      }
      return s;
    }
    return h > 0.0 ? discretize(s, h, method) : s;
  };
  const auto start = std::chrono::steady_clock::now();
  const StateSpace plant = at_h(c.plant, Discretization::ZeroOrderHold, "the plant");
  json rows = json::array();
  for (const ControllerForm& f : c.forms) {
    StateSpace k = at_h(f.system, Discretization::Tustin, "realization '" + f.name + "'");
    if (bits > 0) k = quantize_realization(k, coefficient_formats(k, bits)).values;
    const StabilityCertificate s = certify_closed_loop(form_closed_loop(plant, k));
    rows.push_back({{"name", f.name},
                    {"verdict", s.stable ? "stable" : "unstable"},
                    {"method", s.method},
                    {"degree", s.degree},
                    {"max_coefficient_bits", s.max_coefficient_bits},
                    {"fp_distance", number_or_null(s.fp_distance)},
                    {"eigenvalue_error_bound", number_or_null(s.eigenvalue_error_bound)},
                    {"margin_lower_bound", number_or_null(s.margin_lower_bound)},
                    {"floating_point_decides", s.floating_point_decides},
                    {"seconds", s.seconds},
                    {"characteristic_polynomial", s.characteristic_polynomial}});
  }
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return {{"case", c.name},
          {"sample_time", h},
          {"implementation", bits > 0 ? "fixed point, W = " + std::to_string(bits) +
                                            " bits per coefficient (one format per matrix)"
                                      : std::string("double coefficients (exact rationals)")},
          {"rows", rows},
          {"total_seconds", total}};
}

std::string certify_markdown(const json& r) {
  std::ostringstream md;
  const double h = r["sample_time"].get<double>();
  md << "# keel certify " << r["case"].get<std::string>() << "\n\n"
     << (h > 0.0 ? "Discrete loop, h = " + (std::ostringstream() << h).str() +
                       " s (plant ZOH, controller Tustin); Schur-Cohn/Jury test"
                 : std::string("Continuous loop; Routh-Hurwitz test"))
     << ". Controller: " << r["implementation"].get<std::string>()
     << ". The characteristic polynomial of the closed loop is formed in exact rational "
        "arithmetic from the implemented coefficients; the verdict is exact. The margin is a "
        "rigorous lower bound on the distance of every closed-loop eigenvalue to the stability "
        "boundary (1 - |z| or -Re s), from a Bauer-Fike enclosure of radius r around the "
        "floating-point eigenvalues; \"FP decides\" says whether that enclosure alone settles "
        "stability (docs/certificates.md).\n\n"
     << "| realization | exact verdict | margin lower bound | FP distance | enclosure r | FP "
        "decides | coefficient bits | time (ms) |\n|---|---|---|---|---|---|---|---|\n";
  for (const json& row : r["rows"]) {
    md << "| " << row["name"].get<std::string>() << " | " << row["verdict"].get<std::string>()
       << " (exact) | " << sci_or_dash(row["margin_lower_bound"]) << " | "
       << sci_or_dash(row["fp_distance"]) << " | " << sci_or_dash(row["eigenvalue_error_bound"])
       << " | " << (row["floating_point_decides"].get<bool>() ? "yes" : "no") << " | "
       << row["max_coefficient_bits"].get<int>() << " | " << std::fixed << std::setprecision(2)
       << 1e3 * row["seconds"].get<double>() << std::defaultfloat << " |\n";
  }
  md << "\nTotal " << std::fixed << std::setprecision(3) << r["total_seconds"].get<double>()
     << " s.\n";
  return md.str();
}

}  // namespace keel::studies
