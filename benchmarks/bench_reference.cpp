#include "benchmarks/bench_reference.hpp"
#include "synthesis/random_matrix.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <iomanip>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <utility>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "base/error.hpp"
#include "benchmarks/bench_limits.hpp"
#include "benchmarks/bench_riccati.hpp"
#include "benchmarks/embedded_data.hpp"
#include "benchmarks/slicot.hpp"
#include "models/large_plants.hpp"
#include "models/random_loops.hpp"
#include "models/uh60.hpp"
#include "studies/gnuplot.hpp"
#include "studies/json_util.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/lyapunov.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/riccati.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel::bench {

using json = nlohmann::json;
using Eigen::Index;
using Eigen::MatrixXd;
using MatrixXl = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
// The H-infinity tolerance of both sides (keel's hinf_norm default; AB13DD's TOL).
constexpr double kHinfTolerance = 1e-10;

MatrixXd stable_matrix(std::mt19937& rng, Index n) {
  return standard_normal_matrix(rng, n, n) / std::sqrt(static_cast<double>(n)) -
         1.5 * MatrixXd::Identity(n, n);
}

// One side of a row: up to `repetitions` timed runs (fewer once `budget` s are spent), the median
// time and the last result; an exception makes the side "failed" with its message.
struct Side {
  bool solved = false;
  std::string message;
  std::vector<double> times;
  double median() const {
    std::vector<double> t = times;
    std::sort(t.begin(), t.end());
    return t.empty() ? 0.0 : t[t.size() / 2];
  }
};

Side timed(const std::function<void()>& run, int repetitions, double budget) {
  Side s;
  double spent = 0.0;
  try {
    for (int k = 0; k < repetitions && (k == 0 || spent < budget); ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      run();
      s.times.push_back(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      spent += s.times.back();
    }
    s.solved = true;
  } catch (const std::exception& e) {
    s.solved = false;
    s.message = e.what();
    s.times.clear();
  }
  return s;
}

void put_side(json& row, const std::string& side, const Side& s, const json& value,
              const json& accuracy) {
  row[side + "_status"] = s.solved ? "solved" : "failed";
  row[side + "_message"] = s.message;
  row[side + "_time_s"] = s.solved ? json(s.median()) : json(nullptr);
  row[side + "_solves"] = s.times.size();
  row[side + "_value"] = s.solved ? value : json(nullptr);
  row[side + "_accuracy"] = s.solved ? accuracy : json(nullptr);
}

json base_row(const std::string& kind, const std::string& name, const std::string& family, Index n,
              Index m, const std::string& reference, const std::string& accuracy) {
  return {{"kind", kind},
          {"case", name},
          {"family", family},
          {"n", n},
          {"m", m},
          {"reference", reference},
          {"accuracy", accuracy},
          {"ratio", nullptr},
          {"accuracy_goal_met", nullptr},
          {"speed_goal_met", nullptr},
          {"note", ""}};
}

bool both_solved(const json& row) {
  return row["keel_status"] == "solved" && row["ref_status"] == "solved";
}

// The goals of a row and, when one is missed, the sentence on why (the kind's known reason).
// Accuracy: keel's figure at most max(the reference's, 4 eps = 8.9e-16), the rounding level of a
// residual (H-infinity and r_C: at most max(AB13DD's, 2 x 1e-10), the common tolerance; r_R:
// keel's radius at most 1e-9 above the grid's, which can only overestimate, and within 1e-6 of
// it). Speed: keel at least as fast, for CARE/DARE with n >= 200 and for hinf / r_C.
void judge(json& row) {
  if (!both_solved(row)) {
    row["note"] = row["keel_status"] == "failed"
                      ? "keel failed: " + row["keel_message"].get<std::string>()
                      : row["reference"].get<std::string>() +
                            " failed: " + row["ref_message"].get<std::string>();
    return;
  }
  const std::string kind = row["kind"];
  const double kt = row["keel_time_s"], rt = row["ref_time_s"];
  row["ratio"] = rt > 0 ? json(kt / rt) : json(nullptr);
  const double ka = row["keel_accuracy"], ra = row["ref_accuracy"];
  bool acc = true;
  if (kind == "hinf" || kind == "r_C") {
    acc = ka <= std::max(ra, 2 * kHinfTolerance);
  } else if (kind == "r_R") {
    acc = ka <= 1e-9 && std::abs(ka) <= 1e-6;
  } else {
    acc = ka <= std::max(ra, 4 * kEps);
  }
  row["accuracy_goal_met"] = acc;
  const bool speed_applies = ((kind == "care" || kind == "dare") && row["n"].get<Index>() >= 200) ||
                             kind == "hinf" || kind == "r_C";
  if (speed_applies) row["speed_goal_met"] = kt <= rt;
  std::string note;
  if (!acc) {
    if (kind == "care" || kind == "dare") {
      note =
          "keel's residual is above SB02OD's: keel refines (Newton) only while the residual "
          "exceeds 10 n eps, so residuals between rounding level and 10 n eps are kept as the "
          "Schur (CARE) or QZ (DARE) step left them";
    } else if (kind == "lyapunov" || kind == "sylvester") {
      note =
          "both are backward-stable Schur-based solvers (keel: LAPACK dtrsyl on the real Schur "
          "forms); the residuals differ at the level of rounding in the Schur factors";
    } else if (kind == "r_R") {
      note = "keel's radius differs from the grid's by more than 1e-6 relative";
    } else {
      note = "the two norms differ by more than the common tolerance";
    }
  }
  if (speed_applies && kt > rt) {
    if (!note.empty()) note += "; ";
    if (kind == "care" || kind == "dare") {
      note +=
          "slower than SB02OD: besides the Schur (CARE) or QZ (DARE) step SB02OD also takes, keel "
          "computes a Jacobi SVD of U11 (its condition number), the eigenvalues of A - B K (the "
          "stabilization check) and the residual in long double, O(n^3) steps SB02OD does not "
          "take";
    } else if (kind == "r_C") {
      note +=
          "slower than AB13DD: r_C is hinf_norm (see the hinf row) after one more check that the "
          "eigenvalues of A_cl are clear of the boundary";
    } else {
      note +=
          "slower than AB13DD: keel's hinf_norm computes the eigenvalues of A twice (stability "
          "check, starting frequency), evaluates G by a complex LU at 66 starting frequencies and "
          "takes unstructured eigenvalues of the 2n x 2n Hamiltonian each step, where AB13DD "
          "(continuous) uses a structure-exploiting Hamiltonian solver";
    }
  }
  row["note"] = note;
}

StateSpace loop_system(const ClosedLoop& cl) {
  return StateSpace(cl.A_cl(), cl.M1, cl.M2, MatrixXd::Zero(cl.M2.rows(), cl.M1.cols()),
                    cl.sample_time);
}

}  // namespace

RiccatiProblem reference_riccati_problem(Index n, bool discrete, unsigned seed) {
  if (n < 1) throw InvalidArgument("reference_riccati_problem: n " + std::to_string(n));
  std::mt19937 rng(seed + static_cast<unsigned>(n));
  const Index m = std::max<Index>(1, n / 10);
  RiccatiProblem p;
  p.A = (discrete ? 1.2 : 1.0) * standard_normal_matrix(rng, n, n) /
        std::sqrt(static_cast<double>(n));
  p.B = standard_normal_matrix(rng, n, m);
  const MatrixXd C = standard_normal_matrix(rng, m, n);
  p.Q = C.transpose() * C;
  p.R = MatrixXd::Identity(m, m);
  return p;
}

std::pair<MatrixXd, MatrixXd> reference_lyapunov_problem(Index n, unsigned seed) {
  if (n < 1) throw InvalidArgument("reference_lyapunov_problem: n " + std::to_string(n));
  std::mt19937 rng(seed + static_cast<unsigned>(n));
  const MatrixXd A = stable_matrix(rng, n);
  const MatrixXd W = standard_normal_matrix(rng, n, n);
  return {A, W * W.transpose() / static_cast<double>(n)};
}

SylvesterProblem reference_sylvester_problem(Index n, unsigned seed) {
  if (n < 1) throw InvalidArgument("reference_sylvester_problem: n " + std::to_string(n));
  std::mt19937 rng(seed + 7919u + static_cast<unsigned>(n));
  SylvesterProblem p;
  p.A = stable_matrix(rng, n);
  p.B = stable_matrix(rng, n);
  p.C = standard_normal_matrix(rng, n, n);
  return p;
}

std::vector<ReferenceLoop> reference_loops(const std::vector<Index>& sizes) {
  std::vector<ReferenceLoop> out;
  const StateSpace tf = controllable_companion(models::uh60_pitch_controller());
  const std::vector<std::pair<std::string, StateSpace>> forms{
      {"tf", tf},
      {"normalized-modal", normalized_modal_form(tf).system},
      {"balanced", balanced_realization(tf).system},
      {"modal", modal_form(tf).system}};
  const double h = 0.01;
  for (const auto& [name, k] : forms) {
    out.push_back({"uh60-" + name, "uh60", form_closed_loop(models::uh60_plant(), k)});
  }
  for (const auto& [name, k] : forms) {
    out.push_back({"uh60-" + name + "-d", "uh60",
                   form_closed_loop(discretize(models::uh60_plant(), h),
                                    discretize(k, h, Discretization::Tustin))});
  }
  for (const models::RandomLoop& l : models::random_suite_loops(1)) {
    out.push_back({l.name, "random", form_closed_loop(l.plant, l.controller)});
  }
  std::vector<Index> loop_sizes;
  for (Index n : sizes) {
    if (n >= 4) loop_sizes.push_back(n);
  }
  if (!loop_sizes.empty()) {
    for (const models::LargeLoop& l : models::large_suite_loops(loop_sizes, 3)) {
      out.push_back({l.name, l.family, to_dense(form_sparse_closed_loop(l.plant, l.controller))});
    }
  }
  return out;
}

double riccati_relative_residual(bool discrete, const MatrixXd& A, const MatrixXd& B,
                                 const MatrixXd& Q, const MatrixXd& R, const MatrixXd& S,
                                 const MatrixXd& X) {
  const MatrixXl Al = A.cast<long double>(), Bl = B.cast<long double>(), Ql = Q.cast<long double>(),
                 Rl = R.cast<long double>(), Xl = X.cast<long double>();
  const MatrixXl Sl =
      S.size() ? MatrixXl(S.cast<long double>()) : MatrixXl::Zero(A.rows(), B.cols());
  if (!discrete) {
    // A^T X + X A - (X B + S) R^-1 (B^T X + S^T) + Q
    const MatrixXl AtX = Al.transpose() * Xl;
    const MatrixXl N = Xl * Bl + Sl;
    const MatrixXl quad = N * Rl.ldlt().solve(MatrixXl(N.transpose()));
    const MatrixXl r = AtX + AtX.transpose() - quad + Ql;
    const long double terms = 2.0L * AtX.norm() + quad.norm() + Ql.norm();
    return static_cast<double>(r.norm() / std::max(terms, 1e-300L));
  }
  // A^T X A - X - (A^T X B + S)(R + B^T X B)^-1 (B^T X A + S^T) + Q
  const MatrixXl XB = Xl * Bl;
  const MatrixXl AtXA = Al.transpose() * Xl * Al;
  const MatrixXl N = Al.transpose() * XB + Sl;
  const MatrixXl Rb = Rl + Bl.transpose() * XB;
  const MatrixXl quad = N * Rb.ldlt().solve(MatrixXl(N.transpose()));
  const MatrixXl r = AtXA - Xl - quad + Ql;
  const long double terms = AtXA.norm() + Xl.norm() + quad.norm() + Ql.norm();
  return static_cast<double>(r.norm() / std::max(terms, 1e-300L));
}

double lyapunov_relative_residual(const MatrixXd& A, const MatrixXd& Q, const MatrixXd& X) {
  const MatrixXl Al = A.cast<long double>(), Xl = X.cast<long double>(), Ql = Q.cast<long double>();
  const MatrixXl AX = Al * Xl;
  const MatrixXl r = AX + Xl * Al.transpose() + Ql;
  const long double terms = 2.0L * Al.norm() * Xl.norm() + Ql.norm();
  return static_cast<double>(r.norm() / std::max(terms, 1e-300L));
}

double sylvester_relative_residual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C,
                                   const MatrixXd& X) {
  const MatrixXl Al = A.cast<long double>(), Bl = B.cast<long double>(), Cl = C.cast<long double>(),
                 Xl = X.cast<long double>();
  const MatrixXl r = Al * Xl + Xl * Bl - Cl;
  const long double terms = (Al.norm() + Bl.norm()) * Xl.norm() + Cl.norm();
  return static_cast<double>(r.norm() / std::max(terms, 1e-300L));
}

double loop_gain_at(const ClosedLoop& loop, double w) {
  const MatrixXd A = loop.A_cl();
  const Index n = A.rows();
  if (!std::isfinite(w)) return 0.0;  // strictly proper: G(inf) = 0
  const std::complex<double> s = loop.sample_time > 0
                                     ? std::exp(std::complex<double>(0.0, w * loop.sample_time))
                                     : std::complex<double>(0.0, w);
  const Eigen::MatrixXcd M = s * Eigen::MatrixXcd::Identity(n, n) - A.cast<std::complex<double>>();
  const Eigen::MatrixXcd G =
      loop.M2.cast<std::complex<double>>() *
      Eigen::PartialPivLU<Eigen::MatrixXcd>(M).solve(loop.M1.cast<std::complex<double>>());
  return Eigen::JacobiSVD<Eigen::MatrixXcd>(G).singularValues()(0);
}

json reference_benchmark(const ReferenceOptions& o) {
  if (!slicot_built_in()) throw SlicotNotBuilt();
  check_repetitions(o.repetitions);
  if (!(o.time_budget > 0)) {
    throw InvalidArgument("reference_benchmark: time_budget must be > 0 s");
  }
  for (Index n : o.sizes) {
    if (n < 1) throw InvalidArgument("reference_benchmark: size " + std::to_string(n));
  }
  if (o.grid_points < 100) {
    throw InvalidArgument("reference_benchmark: grid_points " + std::to_string(o.grid_points) +
                          ", expected >= 100");
  }
  const int reps = o.repetitions;
  const double budget = o.time_budget;
  json rows = json::array();

  // CARE / DARE: the fixture, then the random problems.
  auto riccati_row = [&](bool discrete, const std::string& name, const std::string& family,
                         const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                         const MatrixXd& S) {
    json row = base_row(discrete ? "dare" : "care", name, family, A.rows(), B.cols(), "SB02OD",
                        "relative residual (long double)");
    MatrixXd Xk, Xs;
    const Side k =
        timed([&] { Xk = (discrete ? solve_dare(A, B, Q, R, S) : solve_care(A, B, Q, R, S)).P; },
              reps, budget);
    const Side s =
        timed([&] { Xs = discrete ? slicot_dare(A, B, Q, R, S) : slicot_care(A, B, Q, R, S); },
              reps, budget);
    put_side(row, "keel", k, nullptr,
             k.solved ? json(riccati_relative_residual(discrete, A, B, Q, R, S, Xk)) : json());
    put_side(row, "ref", s, nullptr,
             s.solved ? json(riccati_relative_residual(discrete, A, B, Q, R, S, Xs)) : json());
    judge(row);
    rows.push_back(row);
  };
  const json fixture = json::parse(riccati_fixture_json());
  for (const char* equation : {"care", "dare"}) {
    const bool discrete = std::string(equation) == "dare";
    for (const json& c : fixture.at(equation)) {
      const std::string name = c.at("name");
      const std::string family = name.rfind("CAREX", 0) == 0 || name.rfind("DAREX", 0) == 0
                                     ? (discrete ? "darex" : "carex")
                                     : "fixture";
      riccati_row(discrete, name, family, riccati_fixture_matrix(c.at("A")),
                  riccati_fixture_matrix(c.at("B")), riccati_fixture_matrix(c.at("Q")),
                  riccati_fixture_matrix(c.at("R")), riccati_fixture_matrix(c.at("S")));
    }
  }
  for (bool discrete : {false, true}) {
    for (Index n : o.sizes) {
      const RiccatiProblem p = reference_riccati_problem(n, discrete, o.seed);
      riccati_row(discrete, "random-" + std::to_string(n), "random", p.A, p.B, p.Q, p.R,
                  MatrixXd());
    }
  }

  // Lyapunov and Sylvester on the random problems.
  for (Index n : o.sizes) {
    const auto problem = reference_lyapunov_problem(n, o.seed);
    const MatrixXd &A = problem.first, &Q = problem.second;
    json row = base_row("lyapunov", "random-" + std::to_string(n), "random", n, n, "SB03MD",
                        "relative residual (long double)");
    MatrixXd Xk, Xs;
    const Side k = timed([&] { Xk = solve_lyapunov(A, Q); }, reps, budget);
    const Side s = timed([&] { Xs = slicot_lyapunov(A, Q); }, reps, budget);
    put_side(row, "keel", k, nullptr,
             k.solved ? json(lyapunov_relative_residual(A, Q, Xk)) : json());
    put_side(row, "ref", s, nullptr,
             s.solved ? json(lyapunov_relative_residual(A, Q, Xs)) : json());
    judge(row);
    rows.push_back(row);
  }
  for (Index n : o.sizes) {
    const SylvesterProblem p = reference_sylvester_problem(n, o.seed);
    json row = base_row("sylvester", "random-" + std::to_string(n), "random", n, n, "SB04MD",
                        "relative residual (long double)");
    MatrixXd Xk, Xs;
    const Side k = timed([&] { Xk = solve_sylvester(p.A, p.B, p.C); }, reps, budget);
    const Side s = timed([&] { Xs = slicot_sylvester(p.A, p.B, p.C); }, reps, budget);
    put_side(row, "keel", k, nullptr,
             k.solved ? json(sylvester_relative_residual(p.A, p.B, p.C, Xk)) : json());
    put_side(row, "ref", s, nullptr,
             s.solved ? json(sylvester_relative_residual(p.A, p.B, p.C, Xs)) : json());
    judge(row);
    rows.push_back(row);
  }

  // H-infinity norm and r_C against AB13DD; r_R against the brute-force grid.
  for (const ReferenceLoop& l : reference_loops(o.sizes)) {
    const ClosedLoop& cl = l.loop;
    const Index n = cl.M0.rows();
    const StateSpace G = loop_system(cl);
    const std::string accuracy =
        "relative distance to the largest sigma_max(G) attained at any side's frequency";
    HinfNorm hk;
    ComplexStabilityRadius rk;
    SlicotNorm hs;
    const Side k = timed([&] { hk = hinf_norm(G, kHinfTolerance); }, reps, budget);
    const Side kc = timed([&] { rk = complex_stability_radius(cl); }, reps, budget);
    const Side s = timed(
        [&] { hs = slicot_linf_norm(G.A(), G.B(), G.C(), G.D(), G.sample_time(), kHinfTolerance); },
        reps, budget);
    // The best lower bound on ||G||_inf: the gain attained at the frequencies reported.
    double attained = 0.0;
    if (k.solved) attained = std::max(attained, loop_gain_at(cl, hk.frequency));
    if (kc.solved) attained = std::max(attained, loop_gain_at(cl, rk.frequency));
    if (s.solved) attained = std::max(attained, loop_gain_at(cl, hs.frequency));
    auto err = [&](double norm) { return std::abs(norm - attained) / attained; };
    json h = base_row("hinf", l.name, l.family, n, cl.M1.cols(), "AB13DD", accuracy);
    put_side(h, "keel", k, hk.norm, k.solved ? json(err(hk.norm)) : json());
    put_side(h, "ref", s, hs.norm, s.solved ? json(err(hs.norm)) : json());
    judge(h);
    rows.push_back(h);
    json c = base_row("r_C", l.name, l.family, n, cl.M1.cols(), "AB13DD", accuracy + " (1 / r_C)");
    put_side(c, "keel", kc, rk.radius, kc.solved ? json(err(1.0 / rk.radius)) : json());
    put_side(c, "ref", s, 1.0 / hs.norm, s.solved ? json(err(hs.norm)) : json());
    judge(c);
    rows.push_back(c);
    if (n > o.real_radius_limit) continue;
    StabilityRadiusOptions grid;  // the tests' brute force: mu_R at every grid point
    grid.use_bounds = false;
    grid.grid_points = o.grid_points;
    grid.refine_fraction = 1.0;  // refine only the best grid point
    grid.certify = false;
    double rr = 0.0, rg = 0.0;
    const Side kr = timed([&] { rr = real_stability_radius(cl).radius; }, reps, budget);
    const Side g = timed([&] { rg = real_stability_radius(cl, grid).radius; }, reps, budget);
    json r = base_row("r_R", l.name, l.family, n, cl.M1.cols(), "grid",
                      "(r_R keel - r_R grid) / r_R grid, grid of " + std::to_string(o.grid_points) +
                          " frequencies (it can only overestimate r_R)");
    const json diff = kr.solved && g.solved ? json((rr - rg) / rg) : json(nullptr);
    put_side(r, "keel", kr, rr, diff);
    put_side(r, "ref", g, rg, g.solved ? json(0.0) : json());
    judge(r);
    rows.push_back(r);
  }
  return rows;
}

std::string reference_markdown(const json& rows, std::map<std::string, std::string>& files) {
  std::ostringstream md;
  md << "\n## keel against SLICOT\n\n"
        "keel and SLICOT 5.0 (Debian libslicot) on the same inputs in one run, sharing the BLAS/"
        "LAPACK of this build: CARE/DARE by solve_care / solve_dare against SB02OD (the CAREX/"
        "DAREX cases of tests/fixtures/riccati.json and random stabilizable problems), Lyapunov "
        "by solve_lyapunov against SB03MD, Sylvester by solve_sylvester against SB04MD, the "
        "H-infinity norm of G = M2 (sI - A_cl)^-1 M1 by hinf_norm and the complex radius r_C by "
        "complex_stability_radius against AB13DD (both at tolerance 1e-10; r_C rows reuse the "
        "AB13DD run of the hinf row), and r_R by real_stability_radius against a dense "
        "brute-force grid (mu_R at each of 20,000 log-spaced frequencies by default, the best one "
        "refined; SLICOT has no real-radius "
        "routine).\n\n"
        "Accuracy: equations, the relative residual ||Res||_F / (sum of the norms of the terms) "
        "in long double, the same function for both sides; hinf and r_C, |norm - g*| / g* where "
        "g* is the largest sigma_max(G(jw)) attained at any frequency either side reports (a "
        "lower bound on the true norm); r_R, (r_keel - r_grid) / r_grid. Goals: keel's figure "
        "at most max(the reference's, 4 eps = 8.9e-16), a residual's rounding level (hinf/r_C: at "
        "most max(AB13DD's, 2e-10), the common tolerance; r_R: keel at most 1e-9 above the grid "
        "and within 1e-6); keel at least as fast for CARE/"
        "DARE with n >= 200 and for hinf/r_C. Times: median wall time (s) of the solves shown.\n\n"
        "| kind | case | n | keel time (s) | ref time (s) | ratio keel/ref | keel accuracy | "
        "ref accuracy | reference | solves keel/ref | goals | note |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  int met = 0, missed = 0;
  for (const json& r : rows) {
    auto side = [&](const std::string& s, const char* field) {
      return r[s + "_status"] == "solved" ? studies::number_text(r[s + field])
                                          : "failed: " + r[s + "_message"].get<std::string>();
    };
    std::string goals;
    for (const char* g : {"accuracy_goal_met", "speed_goal_met"}) {
      if (!r[g].is_boolean()) continue;
      const bool ok = r[g].get<bool>();
      (ok ? met : missed)++;
      goals += std::string(goals.empty() ? "" : ", ") + (g[0] == 'a' ? "accuracy " : "speed ") +
               (ok ? "met" : "MISSED");
    }
    md << "| " << r["kind"].get<std::string>() << " | " << r["case"].get<std::string>() << " | "
       << r["n"] << " | " << side("keel", "_time_s") << " | " << side("ref", "_time_s") << " | "
       << studies::number_text(r["ratio"]) << " | " << studies::number_text(r["keel_accuracy"])
       << " | " << studies::number_text(r["ref_accuracy"]) << " | "
       << r["reference"].get<std::string>() << " | " << r["keel_solves"] << "/" << r["ref_solves"]
       << " | " << (goals.empty() ? "-" : goals) << " | " << r["note"].get<std::string>() << " |\n";
  }
  md << "\n" << met << " goals met, " << missed << " missed, over " << rows.size() << " rows.\n";

  // The plot: median time against n, keel solid and the reference dashed, for the random
  // equations and the chain/heat H-infinity rows.
  std::ostringstream plot;
  std::vector<std::string> series;
  const std::vector<std::pair<std::string, std::string>> groups{
      {"care", "random"},      {"dare", "random"}, {"lyapunov", "random"},
      {"sylvester", "random"}, {"hinf", "chain"},  {"hinf", "heat"}};
  for (const auto& [kind, family] : groups) {
    for (const std::string side : {"keel", "ref"}) {
      std::vector<std::pair<double, double>> pts;
      std::string ref_name;
      for (const json& r : rows) {
        if (r["kind"] != kind || r["family"] != family || !r[side + "_time_s"].is_number())
          continue;
        pts.push_back({r["n"].get<double>(), r[side + "_time_s"].get<double>()});
        ref_name = r["reference"];
      }
      if (pts.size() < 1) continue;
      plot << "$S" << series.size() << " << EOD\n";
      for (const auto& [x, y] : pts) plot << x << " " << std::max(y, 1e-7) << "\n";
      plot << "EOD\n";
      series.push_back(kind + " " + family + " " + (side == "keel" ? "keel" : ref_name));
    }
  }
  if (!series.empty()) {
    std::ostringstream gp;
    gp << "# keel bench reference: time against n; data inline. Redraw: gnuplot reference.gp\n"
       << plot.str()
       << "set terminal pngcairo size 820,540 noenhanced font ',10'\nset output 'reference.png'\n"
          "set logscale xy\nset format xy '%g'\nset xlabel 'order n (states)'\n"
          "set ylabel 'median wall time, s'\n"
          "set key outside right\nset grid\nplot ";
    for (std::size_t i = 0; i < series.size(); ++i) {
      const bool keel = series[i].find(" keel") != std::string::npos;
      gp << (i ? ", " : "") << "$S" << i << " using 1:2 with linespoints lt " << (i / 2 + 1)
         << " dt " << (keel ? 1 : 2) << " pt " << (keel ? 7 : 6) << " title '" << series[i] << "'";
    }
    gp << "\n";
    files["reference.gp"] = gp.str();
    studies::render_gnuplot(files, "reference.gp", {"reference.png"});
    md << "\n![median time against n, keel solid, SLICOT dashed](reference.png)\n";
  }
  return md.str();
}

std::string reference_csv(const json& rows) {
  static const std::vector<std::string> fields{"kind",
                                               "case",
                                               "family",
                                               "n",
                                               "m",
                                               "reference",
                                               "keel_status",
                                               "keel_time_s",
                                               "keel_solves",
                                               "keel_value",
                                               "keel_accuracy",
                                               "ref_status",
                                               "ref_time_s",
                                               "ref_solves",
                                               "ref_value",
                                               "ref_accuracy",
                                               "ratio",
                                               "accuracy_goal_met",
                                               "speed_goal_met",
                                               "keel_message",
                                               "ref_message",
                                               "note",
                                               "accuracy"};
  std::ostringstream os;
  os << std::setprecision(10);
  for (std::size_t i = 0; i < fields.size(); ++i) os << (i ? "," : "") << fields[i];
  os << "\n";
  auto quoted = [](const std::string& s) {
    std::string q = "\"";
    for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  };
  for (const json& r : rows) {
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const json& v = r[fields[i]];
      os << (i ? "," : "");
      if (v.is_string()) {
        os << quoted(v.get<std::string>());
      } else if (v.is_boolean()) {
        os << (v.get<bool>() ? "true" : "false");
      } else if (v.is_number_integer() || v.is_number_unsigned()) {
        os << v.dump();
      } else if (v.is_number()) {
        os << v.get<double>();
      }
    }
    os << "\n";
  }
  return os.str();
}

}  // namespace keel::bench
