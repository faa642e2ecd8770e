// keel against SLICOT (benchmarks/slicot.hpp, bench_reference.hpp): on small problems the two
// agree within what the conditioning allows, both against independent oracles (Octave's refined
// CAREX/DAREX solutions, a Kronecker-product solve, the gain attained on the imaginary axis), and
// the `reference` suite at small sizes gives a complete table, its CSV and its plot.
#include "benchmarks/bench_reference.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include <Eigen/Dense>

#include "base/error.hpp"
#include "benchmarks/bench_report.hpp"
#include "benchmarks/bench_riccati.hpp"
#include "benchmarks/embedded_data.hpp"
#include "benchmarks/slicot.hpp"
#include "studies/report.hpp"
#include "synthesis/lyapunov.hpp"
#include "synthesis/riccati.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel::bench {
namespace {

using Eigen::MatrixXd;
using json = nlohmann::json;
constexpr double kEps = std::numeric_limits<double>::epsilon();

#define REQUIRE_SLICOT() \
  if (!slicot_built_in()) GTEST_SKIP() << "SLICOT not built in"

double rel(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).norm() / b.norm();
}

// Every CAREX/DAREX case of the fixture: keel and SB02OD agree with each other and with Octave's
// Newton-refined reference to first order in the condition number: |dX| / |X| <= kappa x
// (relative residual), with a factor 10 for the estimate and 100 eps for the rounding of X.
TEST(SlicotReference, RiccatiAgreesWithKeelAndTheRefinedReferenceOnCarexDarex) {
  REQUIRE_SLICOT();
  const json fixture = json::parse(riccati_fixture_json());
  int cases = 0;
  for (const char* equation : {"care", "dare"}) {
    const bool discrete = std::string(equation) == "dare";
    for (const json& c : fixture.at(equation)) {
      const MatrixXd A = riccati_fixture_matrix(c.at("A")), B = riccati_fixture_matrix(c.at("B"));
      const MatrixXd Q = riccati_fixture_matrix(c.at("Q")), R = riccati_fixture_matrix(c.at("R"));
      const MatrixXd S = riccati_fixture_matrix(c.at("S"));
      const MatrixXd ref = riccati_fixture_matrix(c.at("P_ref"));
      const double kappa = c.at("kappa_estimate").get<double>();
      const MatrixXd Xs = discrete ? slicot_dare(A, B, Q, R, S) : slicot_care(A, B, Q, R, S);
      const MatrixXd Xk = (discrete ? solve_dare(A, B, Q, R, S) : solve_care(A, B, Q, R, S)).P;
      const double rs = riccati_relative_residual(discrete, A, B, Q, R, S, Xs);
      const double rk = riccati_relative_residual(discrete, A, B, Q, R, S, Xk);
      const std::string name = c.at("name");
      EXPECT_LE(rel(Xs, ref), 10 * kappa * rs + 100 * kEps) << equation << " " << name;
      EXPECT_LE(rel(Xk, Xs), 10 * kappa * (rs + rk) + 100 * kEps) << equation << " " << name;
      ++cases;
    }
  }
  EXPECT_EQ(cases, 31);
}

// The residual function on the fixture's exact solutions (rounded to double: residual of order
// eps) and on a perturbed one (the residual grows with the perturbation).
TEST(SlicotReference, RiccatiResidualIsSmallAtTheExactSolutionOnly) {
  const json fixture = json::parse(riccati_fixture_json());
  int checked = 0;
  for (const char* equation : {"care", "dare"}) {
    for (const json& c : fixture.at(equation)) {
      const MatrixXd X = riccati_fixture_matrix(c.value("P_exact", json(nullptr)));
      if (X.size() == 0 || c.at("kappa_estimate").get<double>() > 100) continue;
      const bool discrete = std::string(equation) == "dare";
      const MatrixXd A = riccati_fixture_matrix(c.at("A")), B = riccati_fixture_matrix(c.at("B"));
      const MatrixXd Q = riccati_fixture_matrix(c.at("Q")), R = riccati_fixture_matrix(c.at("R"));
      const MatrixXd S = riccati_fixture_matrix(c.at("S"));
      EXPECT_LE(riccati_relative_residual(discrete, A, B, Q, R, S, X), 1e-14) << c.at("name");
      const MatrixXd Xp = X + 1e-6 * X.norm() * MatrixXd::Identity(X.rows(), X.cols());
      EXPECT_GE(riccati_relative_residual(discrete, A, B, Q, R, S, Xp), 1e-9) << c.at("name");
      ++checked;
    }
  }
  EXPECT_GE(checked, 3);
}

// An unstabilizable pair (A = 1, B = 0): SB02OD reports INFO != 0 and the wrapper throws with it.
TEST(SlicotReference, FailedSolveThrowsWithTheInfoCode) {
  REQUIRE_SLICOT();
  const MatrixXd A = MatrixXd::Constant(1, 1, 1.0), B = MatrixXd::Zero(1, 1);
  const MatrixXd Q = MatrixXd::Zero(1, 1), R = MatrixXd::Identity(1, 1);
  try {
    const MatrixXd X = slicot_care(A, B, Q, R);
    // SB02OD may also return an X: then it is not a stabilizing solution (A - B K = A = 1).
    ADD_FAILURE() << "SB02OD returned X = " << X(0, 0) << " for an unstabilizable pair";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("SB02OD: INFO = "), std::string::npos) << e.what();
  }
}

// Oracle: vec(A X + X B) = (I kron A + B^T kron I) vec(X), solved by a dense LU.
MatrixXd kronecker_sylvester(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C) {
  const Eigen::Index n = A.rows(), m = B.rows();
  MatrixXd K = MatrixXd::Zero(n * m, n * m);
  for (Eigen::Index j = 0; j < m; ++j) {
    K.block(j * n, j * n, n, n) += A;
    for (Eigen::Index i = 0; i < m; ++i) {
      K.block(j * n, i * n, n, n) += B(i, j) * MatrixXd::Identity(n, n);
    }
  }
  const Eigen::VectorXd x =
      K.partialPivLu().solve(Eigen::Map<const Eigen::VectorXd>(C.data(), n * m));
  return Eigen::Map<const MatrixXd>(x.data(), n, m);
}

// The random problems have every eigenvalue sum with real part below -1 (sep >= ~1), so the
// solution is well conditioned: 1e-12 relative covers n^2 eps with room.
TEST(SlicotReference, LyapunovAndSylvesterAgreeWithAKroneckerSolve) {
  REQUIRE_SLICOT();
  for (Eigen::Index n : {3, 8, 20}) {
    const auto lp = reference_lyapunov_problem(n);
    const MatrixXd &A = lp.first, &Q = lp.second;
    const MatrixXd oracle = kronecker_sylvester(A, A.transpose(), -Q);
    const MatrixXd Xs = slicot_lyapunov(A, Q), Xk = solve_lyapunov(A, Q);
    EXPECT_LE(rel(Xs, oracle), 1e-12) << "n = " << n;
    EXPECT_LE(rel(Xk, oracle), 1e-12) << "n = " << n;
    EXPECT_LE(lyapunov_relative_residual(A, Q, Xs), 1e-14) << "n = " << n;

    const SylvesterProblem sp = reference_sylvester_problem(n);
    const MatrixXd so = kronecker_sylvester(sp.A, sp.B, sp.C);
    const MatrixXd Ys = slicot_sylvester(sp.A, sp.B, sp.C), Yk = solve_sylvester(sp.A, sp.B, sp.C);
    EXPECT_LE(rel(Ys, so), 1e-12) << "n = " << n;
    EXPECT_LE(rel(Yk, so), 1e-12) << "n = " << n;
    EXPECT_LE(sylvester_relative_residual(sp.A, sp.B, sp.C, Ys), 1e-14) << "n = " << n;
  }
  // A rectangular Sylvester equation (n != m) through the wrapper.
  std::mt19937 rng(5);
  std::normal_distribution<double> d;
  MatrixXd A = -3 * MatrixXd::Identity(4, 4), B = -2 * MatrixXd::Identity(2, 2), C(4, 2);
  for (Eigen::Index i = 0; i < 4; ++i) {
    for (Eigen::Index j = 0; j < 4; ++j) A(i, j) += 0.3 * d(rng);
    for (Eigen::Index j = 0; j < 2; ++j) C(i, j) = d(rng);
  }
  B(0, 1) = 0.5;
  EXPECT_LE(rel(slicot_sylvester(A, B, C), kronecker_sylvester(A, B, C)), 1e-13);
}

// AB13DD and hinf_norm on the UH-60 loops (continuous and discrete) and small random and chain
// loops. Oracles: a norm is at least the gain attained on a 1,000-point log grid, and the gain
// attained at the frequency it reports; best = the larger of the two attained gains. keel's norm
// and 1 / r_C are within 1e-9 of best (its tolerance 2 x 1e-10, plus the evaluation's rounding).
// AB13DD (TOL = 1e-10) is within 1e-9 of best except on the discretized UH-60 modal loop, a
// peak of 3.2e6 so sharp that its reported frequency loses 5.6e-8 of the gain: 1e-7 there.
TEST(SlicotReference, HinfNormAgreesWithKeelAndTheAttainedGain) {
  REQUIRE_SLICOT();
  int loops = 0;
  for (const ReferenceLoop& l : reference_loops({10})) {
    const ClosedLoop& cl = l.loop;
    const MatrixXd A = cl.A_cl(), D = MatrixXd::Zero(cl.M2.rows(), cl.M1.cols());
    const SlicotNorm s = slicot_linf_norm(A, cl.M1, cl.M2, D, cl.sample_time, 1e-10);
    const HinfNorm k = hinf_norm(StateSpace(A, cl.M1, cl.M2, D, cl.sample_time), 1e-10);
    const double top = cl.sample_time > 0 ? std::acos(-1.0) / cl.sample_time : 1e4;
    double grid = loop_gain_at(cl, 0.0);
    for (int i = 0; i <= 1000; ++i) {
      grid = std::max(grid, loop_gain_at(cl, 1e-4 * std::pow(top / 1e-4, i / 1000.0)));
    }
    const double best = std::max(loop_gain_at(cl, s.frequency), loop_gain_at(cl, k.frequency));
    EXPECT_GE(best, grid * (1 - 1e-12)) << l.name;
    EXPECT_NEAR(k.norm, best, 1e-9 * best) << l.name;
    EXPECT_NEAR(1.0 / complex_stability_radius(cl).radius, best, 1e-9 * best) << l.name;
    const double slicot_tol = l.name == "uh60-modal-d" ? 1e-7 : 1e-9;
    EXPECT_NEAR(s.norm, best, slicot_tol * best) << l.name;
    ++loops;
  }
  EXPECT_EQ(loops, 18);  // 8 UH-60, 8 random, chain-10, heat-10
}

// The suite at small sizes: every row solved on both sides with its figures, the goals judged,
// and the markdown, CSV and plot (a PNG) produced.
TEST(SlicotReference, SmallSuiteGivesTheTableCsvAndPlot) {
  REQUIRE_SLICOT();
  ReferenceOptions o;
  o.sizes = {6};
  o.repetitions = 1;
  o.real_radius_limit = 8;
  o.grid_points = 400;
  const json rows = reference_benchmark(o);
  std::map<std::string, int> kinds;
  for (const json& r : rows) {
    kinds[r["kind"]]++;
    EXPECT_EQ(r["keel_status"], "solved") << r.dump();
    EXPECT_EQ(r["ref_status"], "solved") << r.dump();
    EXPECT_TRUE(r["keel_time_s"].is_number() && r["ref_time_s"].is_number()) << r.dump();
    EXPECT_TRUE(r["keel_accuracy"].is_number() && r["ref_accuracy"].is_number()) << r.dump();
    EXPECT_TRUE(r["ratio"].is_number()) << r.dump();
    EXPECT_TRUE(r["accuracy_goal_met"].is_boolean()) << r.dump();
    // The speed goal applies to CARE/DARE from n = 200 and to every H-infinity / r_C row.
    const bool speed = r["kind"] == "hinf" || r["kind"] == "r_C";
    EXPECT_EQ(r["speed_goal_met"].is_boolean(), speed) << r.dump();
    if (r["accuracy_goal_met"] == false || r["speed_goal_met"] == false) {
      EXPECT_FALSE(r["note"].get<std::string>().empty()) << r.dump();
    }
  }
  EXPECT_EQ(kinds["care"], 19 + 1);  // the fixture's CARE cases and random-6
  EXPECT_EQ(kinds["dare"], 12 + 1);
  EXPECT_EQ(kinds["lyapunov"], 1);
  EXPECT_EQ(kinds["sylvester"], 1);
  EXPECT_EQ(kinds["hinf"], 18);  // 8 UH-60, 8 random, chain-6, heat-6
  EXPECT_EQ(kinds["r_C"], 18);
  // r_R on the loops of at most 8 closed-loop states: the 8 UH-60 loops (3 + 3), random-2
  // (4 + 2) and random-3 (5 + 3); chain-6 and heat-6 have 6 + 3.
  EXPECT_EQ(kinds["r_R"], 10);
  std::map<std::string, std::string> files;
  const std::string md = reference_markdown(rows, files);
  EXPECT_NE(md.find("## keel against SLICOT"), std::string::npos);
  EXPECT_NE(md.find("| care | CAREX 1.1 | 2 |"), std::string::npos);
  EXPECT_NE(md.find("reference.png"), std::string::npos);
  ASSERT_TRUE(files.count("reference.png"));
  EXPECT_EQ(files["reference.png"].substr(1, 3), "PNG");
  EXPECT_TRUE(files.count("reference.gp"));
  const std::string csv = reference_csv(rows);
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line.rfind("kind,case,family,n,m,reference,keel_status,keel_time_s", 0), 0u);
  std::size_t count = 0;
  while (std::getline(lines, line)) ++count;
  EXPECT_EQ(count, rows.size());
  // Written as keel bench writes a report folder.
  files["report.md"] = md;
  files["reference.csv"] = csv;
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("keel-reference-test-" + std::to_string(::getpid()));
  studies::write_files_atomically(dir, files);
  for (const char* f : {"report.md", "reference.csv", "reference.png", "reference.gp"}) {
    EXPECT_GT(std::filesystem::file_size(dir / f), 100u) << f;
  }
  std::filesystem::remove_all(dir);
  // results.json keeps the values and accuracy goals, timings.json the times, counts and notes.
  const json results = {{"records", json::array()}, {"reference", rows}};
  const json without = bench_results_without_timings(results);
  const json timings = bench_timings(results);
  ASSERT_EQ(without["reference"].size(), rows.size());
  ASSERT_EQ(timings["reference"].size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_FALSE(without["reference"][i].contains("keel_time_s"));
    EXPECT_FALSE(without["reference"][i].contains("ratio"));
    EXPECT_EQ(without["reference"][i]["keel_accuracy"], rows[i]["keel_accuracy"]);
    EXPECT_EQ(timings["reference"][i]["case"], rows[i]["case"]);
    EXPECT_EQ(timings["reference"][i]["ref_time_s"], rows[i]["ref_time_s"]);
  }
}

TEST(SlicotReference, BadOptionsAreRefused) {
  REQUIRE_SLICOT();
  ReferenceOptions o;
  o.repetitions = 0;
  EXPECT_THROW(reference_benchmark(o), InvalidArgument);
  o = ReferenceOptions();
  o.sizes = {0};
  EXPECT_THROW(reference_benchmark(o), InvalidArgument);
  o = ReferenceOptions();
  o.grid_points = 10;
  EXPECT_THROW(reference_benchmark(o), InvalidArgument);
}

TEST(SlicotReference, WithoutSlicotEveryWrapperSaysSo) {
  if (slicot_built_in()) GTEST_SKIP() << "SLICOT built in";
  EXPECT_THROW(reference_benchmark(), SlicotNotBuilt);
  EXPECT_THROW(slicot_lyapunov(MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1)), SlicotNotBuilt);
}

}  // namespace
}  // namespace keel::bench
