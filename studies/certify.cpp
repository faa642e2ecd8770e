#include "studies/certify.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "base/error.hpp"
#include "models/quadrotor_lqg.hpp"
#include "models/uh60.hpp"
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
  std::ifstream in(path);
  if (!in) throw InvalidArgument("--realization: " + path + ": cannot be read");
  std::stringstream buf;
  buf << in.rdbuf();
  const json j = json::parse(buf.str(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    throw InvalidArgument("--realization: " + path + ": not a JSON object");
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
