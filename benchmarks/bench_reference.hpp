// The `reference` benchmark suite: keel's solvers against SLICOT (benchmarks/slicot.hpp) on the
// same inputs in one run, time and accuracy side by side:
//   care, dare   solve_care / solve_dare against SB02OD on every CAREX/DAREX case of the
//                fixture tests/fixtures/riccati.json and on random stabilizable problems;
//   lyapunov     solve_lyapunov against SB03MD; sylvester: solve_sylvester against SB04MD;
//   hinf, r_C    hinf_norm / complex_stability_radius against AB13DD on the UH-60 loops, the
//                random suite loops and the chain/heat loops;
//   r_R          real_stability_radius against a dense brute-force grid (no SLICOT routine).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "synthesis/closed_loop.hpp"

namespace keel::bench {

/// What reference_benchmark measures and how often.
struct ReferenceOptions {
  /// Orders of the random CARE/DARE/Lyapunov/Sylvester problems and plant orders of the chain
  /// and heat loops (the chain rounds up to even; loops below 4 states are left out).
  std::vector<Eigen::Index> sizes{10, 50, 200, 500, 1000};
  /// Timed solves per side and row (median); fewer once `time_budget` s have been spent on that
  /// side (at least one).
  int repetitions = 3;
  double time_budget = 10.0;  ///< s per side and row (see repetitions)
  /// r_R rows only for loops of at most this many closed-loop states.
  Eigen::Index real_radius_limit = 200;
  /// Frequencies of the brute-force r_R grid (mu_R at each, no pruning, the best point refined;
  /// 20,000 as in the tests that check real_stability_radius against it). >= 100.
  int grid_points = 20000;
  unsigned seed = 1;  ///< of the random problems (std::mt19937(seed + n))
};

/// A CARE/DARE instance: A n x n, B n x m, Q = C^T C (m x n C), R = I_m, no cross term.
struct RiccatiProblem {
  Eigen::MatrixXd A, B, Q, R;
};

/// Random stabilizable and detectable Riccati data of order n, m = max(1, n / 10) inputs, from
/// std::mt19937(seed + n): A = G / sqrt(n) for the CARE (about half its eigenvalues unstable),
/// 1.2 G / sqrt(n) for the DARE (spectral radius about 1.2), G, B, C standard normal.
RiccatiProblem reference_riccati_problem(Eigen::Index n, bool discrete, unsigned seed = 1);

/// Random stable A (G / sqrt(n) - 1.5 I, eigenvalues in the disc of radius ~1 about -1.5) and
/// symmetric positive semidefinite Q = W W^T / n of order n (seed as above), for A X + X A^T + Q
/// = 0.
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> reference_lyapunov_problem(Eigen::Index n,
                                                                       unsigned seed = 1);

/// A X + X B = C with A, B as the Lyapunov A (independent draws, n x n) and C standard normal:
/// every eigenvalue sum has real part below -1, so the solution is unique and well conditioned.
struct SylvesterProblem {
  Eigen::MatrixXd A, B, C;
};
SylvesterProblem reference_sylvester_problem(Eigen::Index n, unsigned seed = 1);

/// A closed loop of the suite with its name ("uh60-modal", "uh60-modal-d", "random-6",
/// "chain-200", ...) and family ("uh60", "random", "chain", "heat").
struct ReferenceLoop {
  std::string name, family;
  ClosedLoop loop;
};
/// The UH-60 pitch loop in four controller realizations (companion, normalized modal, balanced,
/// modal), continuous and discretized (h = 0.01 s, Tustin controller); the eight random suite
/// loops (models/random_loops.hpp, seed 1); the chain and heat loops at each size (dense,
/// models/large_plants.hpp with a third-order controller).
std::vector<ReferenceLoop> reference_loops(const std::vector<Eigen::Index>& sizes);

/// Relative residual of a CARE (discrete false) or DARE solution X, in long double:
/// ||Res||_F / (sum of the Frobenius norms of the terms), the measure of keel::solve_care and
/// solve_dare (RiccatiOptions), from the data alone. S empty means 0.
double riccati_relative_residual(bool discrete, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                 const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                 const Eigen::MatrixXd& S, const Eigen::MatrixXd& X);

/// ||A X + X A^T + Q||_F / (2 ||A||_F ||X||_F + ||Q||_F), in long double.
double lyapunov_relative_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q,
                                  const Eigen::MatrixXd& X);

/// ||A X + X B - C||_F / ((||A||_F + ||B||_F) ||X||_F + ||C||_F), in long double.
double sylvester_relative_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                   const Eigen::MatrixXd& C, const Eigen::MatrixXd& X);

/// sigma_max(G) of G = M2 (s I - A_cl)^-1 M1 at s = jw (continuous) or exp(jwh) (discrete), by a
/// complex LU of s I - A_cl: a lower bound on ||G||_inf, attained at w (rad/s).
double loop_gain_at(const ClosedLoop& loop, double w);

/// Every row of the suite. SlicotNotBuilt when this build has no SLICOT; InvalidArgument for
/// repetitions < 1, time_budget <= 0, grid_points < 100 or a size < 1. Row fields:
///   "kind": "care" | "dare" | "lyapunov" | "sylvester" | "hinf" | "r_C" | "r_R"; "case";
///   "family" ("carex", "darex", "random", "uh60", "chain", "heat"); "n" (states), "m";
///   "reference": "SB02OD" | "SB03MD" | "SB04MD" | "AB13DD" | "grid";
///   "accuracy": what keel_accuracy / ref_accuracy measure (see reference_markdown);
///   for side in {keel, ref}: SIDE_status ("solved" | "failed"), SIDE_message, SIDE_time_s
///   (median wall time, s), SIDE_solves, SIDE_value (norm or radius; null for equations),
///   SIDE_accuracy (null when failed);
///   "ratio" (keel_time_s / ref_time_s, null unless both solved), "accuracy_goal_met",
///   "speed_goal_met" (true / false, null where the goal does not apply or a side failed),
///   "note" (why a goal is missed; empty otherwise).
/// The r_C rows reuse the AB13DD run of their loop's hinf row (ref_time_s is the same).
nlohmann::json reference_benchmark(const ReferenceOptions& options = {});

/// "## keel against SLICOT": the goals, the table (medians, ratio keel/reference, both accuracy
/// figures, goals met) and the plot reference.png of median time against n for keel and SLICOT
/// on the random equations and the chain/heat loops (added to `files` with reference.gp).
/// std::runtime_error if gnuplot fails.
std::string reference_markdown(const nlohmann::json& rows,
                               std::map<std::string, std::string>& files);

/// CSV of reference_benchmark, one row per row, every field.
std::string reference_csv(const nlohmann::json& rows);

}  // namespace keel::bench
