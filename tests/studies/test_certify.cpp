// keel certify (studies/certify.hpp): exact verdicts of the implemented UH-60 and quadrotor loops,
// consistent with the rigorous floating-point margin wherever that decides; realization files.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "base/error.hpp"
#include "studies/bounds.hpp"
#include "studies/certify.hpp"
#include "studies/json_util.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"

namespace keel::studies {
namespace {

using nlohmann::json;

// Where the Bauer-Fike enclosure decides, the exact verdict must say the same; a certified
// positive margin means stable.
void expect_consistent(const json& report) {
  for (const json& r : report["rows"]) {
    const std::string name = r["name"].get<std::string>();
    if (r["margin_lower_bound"].is_number() && r["margin_lower_bound"].get<double>() > 0.0) {
      EXPECT_EQ(r["verdict"], "stable") << name;
      EXPECT_TRUE(r["floating_point_decides"].get<bool>()) << name;
    }
    if (r["floating_point_decides"].get<bool>() && r["margin_lower_bound"].is_number() &&
        r["margin_lower_bound"].get<double>() <= 0.0) {
      EXPECT_EQ(r["verdict"], "unstable") << name;
    }
  }
}

TEST(Certify, Uh60FormsAsDoublesAreStableAndCertified) {
  const CertifyCase c = builtin_certify_case("uh60");
  const json r = certify_report(c, 0.01, 0);
  ASSERT_EQ(r["rows"].size(), c.forms.size());
  for (const json& row : r["rows"]) {
    // docs/references.md section 1: the continuous loop is stable with poles between -70.4 and
    // -0.035; at h = 0.01 they map to |z| in [0.49, 0.99965], far from z = 1 in double precision.
    EXPECT_EQ(row["verdict"], "stable") << row["name"];
    EXPECT_EQ(row["method"], "Schur-Cohn/Jury");
    EXPECT_EQ(row["degree"], 6);
    EXPECT_NEAR(row["fp_distance"].get<double>(), 1.0 - std::exp(-0.0352 * 0.01), 2e-6)
        << row["name"];
  }
  expect_consistent(r);
  // The balanced form is well conditioned: the enclosure certifies it on its own.
  bool certified = false;
  for (const json& row : r["rows"]) certified = certified || row["floating_point_decides"];
  EXPECT_TRUE(certified);
}

TEST(Certify, QuantizedWordLengthsAgreeWithTheEnclosureAndFloatingPoint) {
  const CertifyCase c = builtin_certify_case("uh60");
  const StateSpace plant = discretize(c.plant, 0.01);
  int unstable = 0, stable = 0;
  for (int bits = 4; bits <= 20; bits += 2) {
    const json r = certify_report(c, 0.01, bits);
    expect_consistent(r);
    for (std::size_t i = 0; i < c.forms.size(); ++i) {
      const json& row = r["rows"][i];
      (row["verdict"] == "stable" ? stable : unstable) += 1;
      // Independent floating-point check of the same quantized loop: where its eigenvalues are
      // farther than 1e-6 from the unit circle, they give the exact verdict.
      const StateSpace k = discretize(c.forms[i].system, 0.01, Discretization::Tustin);
      const StateSpace q = quantize_realization(k, coefficient_formats(k, bits)).values;
      const Eigen::VectorXcd ev = form_closed_loop(plant, q).A_cl().eigenvalues();
      const double rho = ev.cwiseAbs().maxCoeff();
      if (std::abs(1.0 - rho) > 1e-6) {
        EXPECT_EQ(row["verdict"], rho < 1.0 ? "stable" : "unstable")
            << c.forms[i].name << " W = " << bits << ", rho = " << rho;
      }
    }
  }
  EXPECT_GT(stable, 10);
  EXPECT_GT(unstable, 3);
}

TEST(Certify, QuadrotorLoopIsStable) {
  const json r = certify_report(builtin_certify_case("quadrotor"), 0.01, 0);
  ASSERT_FALSE(r["rows"].empty());
  for (const json& row : r["rows"]) {
    EXPECT_EQ(row["verdict"], "stable") << row["name"];
    EXPECT_EQ(row["degree"], 12);
  }
  expect_consistent(r);
  const json c = certify_report(builtin_certify_case("quadrotor"), 0.0, 0);
  for (const json& row : c["rows"]) {
    EXPECT_EQ(row["verdict"], "stable") << row["name"];
    EXPECT_EQ(row["method"], "Routh-Hurwitz");
  }
}

TEST(Certify, RealizationFileRoundTripAndErrors) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("keel-certify-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const CertifyCase c = builtin_certify_case("uh60");
  const StateSpace k = discretize(c.forms.front().system, 0.01, Discretization::Tustin);
  const std::string good = (dir / "good.json").string();
  std::ofstream(good) << json{
      {"A", matrix_json(k.A())},
      {"B", matrix_json(k.B())},
      {"C", matrix_json(k.C())},
      {"D", matrix_json(k.D())},
      {"sample_time", 0.01}}.dump();
  const StateSpace back = read_realization_file(good);
  EXPECT_EQ(back.A(), k.A());
  EXPECT_EQ(back.sample_time(), 0.01);
  CertifyCase one{c.name, c.plant, {{"file", back, 0.0}}};
  const json a = certify_report(one, 0.01, 12), b = certify_report(c, 0.01, 12);
  EXPECT_EQ(a["rows"][0]["verdict"], b["rows"][0]["verdict"]);
  EXPECT_EQ(a["rows"][0]["characteristic_polynomial"], b["rows"][0]["characteristic_polynomial"]);
  // A discrete realization at another sample time is refused, naming --h.
  EXPECT_THROW(certify_report(one, 0.02, 0), InvalidArgument);
  auto message = [&](const std::string& text) {
    const std::string f = (dir / "bad.json").string();
    std::ofstream(f) << text;
    try {
      read_realization_file(f);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // A static gain: the empty B and C take their sizes from D.
  const std::string gain = (dir / "gain.json").string();
  std::ofstream(gain) << R"({"A": [], "B": [], "C": [], "D": [[0.5, 1]], "sample_time": 0.01})";
  const StateSpace g = read_realization_file(gain);
  EXPECT_EQ(g.order(), 0);
  EXPECT_EQ(g.inputs(), 2);
  EXPECT_EQ(g.outputs(), 1);
  EXPECT_NE(message("[1, 2]").find("not a JSON object"), std::string::npos);
  EXPECT_NE(message(R"({"A": [[1]], "B": [[1]], "C": [[1]]})").find("D: missing"),
            std::string::npos);
  EXPECT_NE(message(R"({"A": [[1]], "B": [[1]], "C": [[1]], "D": [[0, 1]]})").find("D: 1 x 2"),
            std::string::npos);
  EXPECT_NE(message(R"({"A": [[1, "x"]], "B": [[1]], "C": [[1]], "D": [[0]]})")
                .find("A: entry (0, 1) is not a finite number"),
            std::string::npos);
  EXPECT_NE(message(R"({"best": null})").find("accepted no realization"), std::string::npos);
  EXPECT_THROW(certify_report(c, 0.01, 1), InvalidArgument);
  EXPECT_THROW(certify_report(c, 0.0, 12), InvalidArgument);
  EXPECT_THROW(certify_report(c, -1.0, 0), InvalidArgument);
  EXPECT_THROW(builtin_certify_case("nowhere"), InvalidArgument);
  std::filesystem::remove_all(dir);
}

// certify --realization (issue 37): a realization must have the controller's sizes, order and
// transfer function. An integer similarity T (det 1, so T^-1 is integer too) gives the same
// transfer function exactly in real arithmetic; scaling C and D by 2 doubles it (a difference of
// 1/2 of the larger response at every point); another order or input
// count is refused by the count.
TEST(Certify, RealizationMustRealizeTheController) {
  const CertifyCase c = builtin_certify_case("uh60");
  const StateSpace& k = c.forms.front().system;
  ASSERT_EQ(k.order(), 3);
  Eigen::Matrix3d T;
  T << 1, 2, 0, 0, 1, 0, 1, 0, 1;
  ASSERT_DOUBLE_EQ(T.determinant(), 1.0);
  const Eigen::Matrix3d Ti = T.inverse();
  const StateSpace similar(Ti * k.A() * T, Ti * k.B(), k.C() * T, k.D(), 0.0);
  EXPECT_NO_THROW(require_realization_of(similar, k, "--realization: f"));
  // Every standard form of the controller realizes it, and so does its Tustin discretization
  // (compared with the controller discretized the same way).
  for (const ControllerForm& f : c.forms) {
    EXPECT_NO_THROW(require_realization_of(f.system, k, "--realization: f")) << f.name;
  }
  EXPECT_NO_THROW(
      require_realization_of(discretize(similar, 0.01, Discretization::Tustin), k, "w"));
  auto message = [&](const StateSpace& r) {
    try {
      require_realization_of(r, k, "--realization: f");
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const StateSpace doubled(similar.A(), similar.B(), 2.0 * similar.C(), 2.0 * similar.D(), 0.0);
  const std::string m = message(doubled);
  EXPECT_EQ(m.rfind("--realization: f: not a realization of the controller: its transfer "
                    "function differs by 0.5 relative to the larger response",
                    0),
            0u)
      << m;
  EXPECT_NE(m.find("relative tolerance 1e-06)"), std::string::npos) << m;
  // A tiny change of one entry beyond the tolerance is seen; rounding-size changes are not.
  Eigen::MatrixXd A = similar.A();
  A(0, 0) *= 1.0 + 1e-3;
  EXPECT_NE(message(StateSpace(A, similar.B(), similar.C(), similar.D(), 0.0)), "accepted");
  A = similar.A();
  A(0, 0) *= 1.0 + 1e-15;
  EXPECT_EQ(message(StateSpace(A, similar.B(), similar.C(), similar.D(), 0.0)), "accepted");
  const StateSpace one(Eigen::MatrixXd::Constant(1, 1, -1.0), Eigen::MatrixXd::Ones(1, 1),
                       Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1), 0.0);
  EXPECT_EQ(message(one).rfind("--realization: f: 1 state, the controller has 3 ", 0), 0u);
  const StateSpace gain(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 1), Eigen::MatrixXd(1, 0),
                        Eigen::MatrixXd::Constant(1, 1, 0.5), 0.0);
  EXPECT_EQ(message(gain).rfind("--realization: f: 0 states, the controller has 3 ", 0), 0u);
  const StateSpace two_in(similar.A(), Eigen::MatrixXd::Ones(3, 2), similar.C(),
                          Eigen::MatrixXd::Zero(1, 2), 0.0);
  EXPECT_EQ(message(two_in).rfind("--realization: f: 2 inputs, the controller has 1 ", 0), 0u);
}

// The certified gap Psi_total / bound - 1 (studies/bounds.hpp) is never negative by rounding
// alone: Psi at the bound times (1 - 2^-52) gives 0, not -2.2e-16; a gap that is negative
// beyond rounding (Psi at half the bound, -0.5) is kept, as it would show an error.
TEST(Certify, CertifiedGapIsNotNegativeByRounding) {
  const json bounds = {{"psi_lower_bound", 3.0}, {"real_radius_upper_bound", nullptr}};
  EXPECT_EQ(certified_gaps_json(bounds, 3.0 * (1.0 - 0x1p-52), nullptr)["psi_certified_gap"], 0.0);
  EXPECT_EQ(certified_gaps_json(bounds, 3.0, nullptr)["psi_certified_gap"], 0.0);
  EXPECT_EQ(certified_gaps_json(bounds, 6.0, nullptr)["psi_certified_gap"], 1.0);
  // A real violation is not printed as a value (tests/studies/test_certified_gaps.cpp).
  EXPECT_TRUE(certified_gaps_json(bounds, 1.5, nullptr)["psi_certified_gap"].is_null());
}

}  // namespace
}  // namespace keel::studies
