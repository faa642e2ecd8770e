// keel certify (studies/certify.hpp): exact verdicts of the implemented UH-60 and quadrotor loops,
// consistent with the rigorous floating-point margin wherever that decides; realization files.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "base/error.hpp"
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

}  // namespace
}  // namespace keel::studies
