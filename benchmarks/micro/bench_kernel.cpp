// Kernel micro-benchmarks: CARE by the ordered Schur method at n = 10, 50, 200, closed-loop
// formation (A_cl = M0 + M1 X M2), Psi_total(T) with its analytic gradient vs central
// differences and against the controller order, and the real and complex stability radii of the
// UH-60 loop. Run:
//   build/benchmarks/keel_bench_kernel --benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "models/quadrotor.hpp"
#include "models/quadrotor_control.hpp"
#include "models/random_loops.hpp"
#include "models/uh60.hpp"
#include "problems/lqr_tuning.hpp"
#include "problems/realization_search.hpp"
#include "solvers/registry.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/random_matrix.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/riccati.hpp"
#include "synthesis/stability_radius.hpp"

namespace {

using Eigen::MatrixXd;

// Random CARE data: A with entries N(0, 1/n) (spectral radius about 1, some unstable modes),
// B n x m with m = n/5 + 1, Q = I, R = I: stabilizable and detectable with probability one.
void BM_Care(benchmark::State& state) {
  const Eigen::Index n = state.range(0), m = n / 5 + 1;
  std::mt19937 rng(42);
  const MatrixXd A = keel::standard_normal_matrix(rng, n, n) / std::sqrt(static_cast<double>(n));
  const MatrixXd B = keel::standard_normal_matrix(rng, n, m);
  const MatrixXd Q = MatrixXd::Identity(n, n), R = MatrixXd::Identity(m, m);
  double residual = 0.0;
  for (auto _ : state) {
    const keel::RiccatiSolution s = keel::solve_care(A, B, Q, R);
    residual = s.relative_residual;
    benchmark::DoNotOptimize(s.P.data());
  }
  state.counters["relative_residual"] = residual;
}
BENCHMARK(BM_Care)->Arg(10)->Arg(50)->Arg(200)->Unit(benchmark::kMicrosecond);

// Closed loop of the UH-60 plant and the TF-form pitch-hold controller (3 + 3 states).
void BM_ClosedLoopUh60(benchmark::State& state) {
  const keel::StateSpace plant = keel::models::uh60_plant();
  const keel::StateSpace ctrl = keel::controllable_companion(keel::models::uh60_pitch_controller());
  for (auto _ : state) {
    const keel::ClosedLoop cl = keel::form_closed_loop(plant, ctrl);
    const MatrixXd A = cl.A_cl();
    benchmark::DoNotOptimize(A.data());
  }
}
BENCHMARK(BM_ClosedLoopUh60)->Unit(benchmark::kNanosecond);

// Closed loop of a random plant of order n (2 inputs, 2 outputs) and an order-n/5 controller.
void BM_ClosedLoopRandom(benchmark::State& state) {
  const Eigen::Index np = state.range(0), nc = np / 5 + 1;
  std::mt19937 rng(7);
  // Drawn in sequence (the order of evaluation of function arguments is unspecified).
  const MatrixXd Ap = keel::standard_normal_matrix(rng, np, np),
                 Bp = keel::standard_normal_matrix(rng, np, 2),
                 Cp = keel::standard_normal_matrix(rng, 2, np);
  const MatrixXd Ac = keel::standard_normal_matrix(rng, nc, nc),
                 Bc = keel::standard_normal_matrix(rng, nc, 2),
                 Cc = keel::standard_normal_matrix(rng, 2, nc),
                 Dc = keel::standard_normal_matrix(rng, 2, 2);
  const keel::StateSpace plant(Ap, Bp, Cp, MatrixXd::Zero(2, 2));
  const keel::StateSpace ctrl(Ac, Bc, Cc, Dc);
  for (auto _ : state) {
    const keel::ClosedLoop cl = keel::form_closed_loop(plant, ctrl);
    const MatrixXd A = cl.A_cl();
    benchmark::DoNotOptimize(A.data());
  }
}
BENCHMARK(BM_ClosedLoopRandom)->Arg(10)->Arg(50)->Arg(200)->Unit(benchmark::kMicrosecond);

// The UH-60 loop with the TF-form controller, and a fixed non-trivial T for Psi(T).
keel::ClosedLoop uh60_tf_loop() {
  return keel::form_closed_loop(
      keel::models::uh60_plant(),
      keel::controllable_companion(keel::models::uh60_pitch_controller()));
}

MatrixXd sample_transform() {
  MatrixXd T = MatrixXd::Identity(3, 3);
  T(0, 1) = 0.3;
  T(2, 0) = -0.2;
  return T;
}

// Psi_total(T) and its analytic gradient for the UH-60 loop (TF-form controller, n_c = 3, N = 6),
// from the one eigen-decomposition at T = I.
void BM_PsiGradientUh60(benchmark::State& state) {
  const keel::PsiOfTransform psi(uh60_tf_loop());
  const MatrixXd T = sample_transform();
  MatrixXd g;
  for (auto _ : state) {
    benchmark::DoNotOptimize(psi.value_and_gradient(T, g));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PsiGradientUh60)->Unit(benchmark::kNanosecond);

// The same gradient by central differences (2 n_c^2 = 18 evaluations of Psi(T)).
void BM_PsiCentralDifferenceUh60(benchmark::State& state) {
  const keel::PsiOfTransform psi(uh60_tf_loop());
  const MatrixXd T = sample_transform();
  MatrixXd g(3, 3);
  for (auto _ : state) {
    for (Eigen::Index i = 0; i < 3; ++i) {
      for (Eigen::Index j = 0; j < 3; ++j) {
        const double h = 1e-6 * std::max(1.0, std::abs(T(i, j)));
        MatrixXd Tp = T, Tm = T;
        Tp(i, j) += h;
        Tm(i, j) -= h;
        g(i, j) = (psi.value(Tp) - psi.value(Tm)) / (2 * h);
      }
    }
    benchmark::DoNotOptimize(g.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PsiCentralDifferenceUh60)->Unit(benchmark::kNanosecond);

// Psi_total(T) with its analytic gradient against the controller order n_c: a random
// stable 4-state SISO plant and a random stable controller of order n_c (A_c = -2 I + R /
// sqrt(n_c), R with N(0, 1) entries, so its eigenvalues lie near the disc |s + 2| <= 1; B_c, C_c
// scaled by 0.3 / sqrt(n_c)), T = I + 0.1 R' / sqrt(n_c). One evaluation is O(N (m + p + n_c) n_c)
// plus one n_c x n_c LU (synthesis/fragility.hpp), N = 4 + n_c. Counters: n_c and N.
void BM_PsiGradientOrder(benchmark::State& state) {
  const Eigen::Index nc = state.range(0), np = 4;
  std::mt19937 rng(static_cast<unsigned>(nc));
  const double s = 1.0 / std::sqrt(static_cast<double>(nc));
  const MatrixXd Ap =
      -2.0 * MatrixXd::Identity(np, np) + 0.5 * keel::standard_normal_matrix(rng, np, np);
  const MatrixXd Bp = keel::standard_normal_matrix(rng, np, 1),
                 Cp = keel::standard_normal_matrix(rng, 1, np);
  const MatrixXd Ac =
      -2.0 * MatrixXd::Identity(nc, nc) + s * keel::standard_normal_matrix(rng, nc, nc);
  const MatrixXd Bc = 0.3 * s * keel::standard_normal_matrix(rng, nc, 1);
  const MatrixXd Cc = 0.3 * s * keel::standard_normal_matrix(rng, 1, nc);
  const keel::ClosedLoop cl =
      keel::form_closed_loop(keel::StateSpace(Ap, Bp, Cp, MatrixXd::Zero(1, 1)),
                             keel::StateSpace(Ac, Bc, Cc, MatrixXd::Zero(1, 1)));
  const keel::PsiOfTransform psi(cl);
  const MatrixXd T =
      MatrixXd::Identity(nc, nc) + 0.1 * s * keel::standard_normal_matrix(rng, nc, nc);
  MatrixXd g;
  for (auto _ : state) {
    benchmark::DoNotOptimize(psi.value_and_gradient(T, g));
  }
  state.counters["n_c"] = static_cast<double>(nc);
  state.counters["N"] = static_cast<double>(np + nc);
}
BENCHMARK(BM_PsiGradientOrder)->Arg(3)->Arg(10)->Arg(30)->Arg(100)->Unit(benchmark::kMicrosecond);

// Real stability radius r_R of the UH-60 loop. Arg 0: TF-form controller, arg 1: balanced
// controller; continuous loop (this benchmark) and the discrete loop at h = 0.01 s (next one).
keel::StateSpace uh60_controller(int form) {
  const keel::StateSpace tf = keel::controllable_companion(keel::models::uh60_pitch_controller());
  return form == 0 ? tf : keel::balanced_realization(tf).system;
}

void BM_RealRadiusUh60(benchmark::State& state) {
  const keel::ClosedLoop cl = keel::form_closed_loop(
      keel::models::uh60_plant(), uh60_controller(static_cast<int>(state.range(0))));
  double r = 0.0;
  for (auto _ : state) {
    r = keel::real_stability_radius(cl).radius;
    benchmark::DoNotOptimize(r);
  }
  state.counters["r_R"] = r;
}
BENCHMARK(BM_RealRadiusUh60)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

keel::ClosedLoop uh60_discrete_loop(int form, double h) {
  const keel::StateSpace plant =
      keel::discretize(keel::models::uh60_plant(), h, keel::Discretization::ZeroOrderHold);
  const keel::StateSpace ctrl =
      keel::discretize(uh60_controller(form), h, keel::Discretization::Tustin);
  return keel::form_closed_loop(plant, ctrl);
}

void BM_RealRadiusUh60Discrete(benchmark::State& state) {
  const keel::ClosedLoop cl = uh60_discrete_loop(static_cast<int>(state.range(0)), 0.01);
  double r = 0.0;
  for (auto _ : state) {
    r = keel::real_stability_radius(cl).radius;
    benchmark::DoNotOptimize(r);
  }
  state.counters["r_R"] = r;
}
BENCHMARK(BM_RealRadiusUh60Discrete)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// r_R(T) of the UH-60 loop (TF-form controller) from the one grid of G (StabilityRadiiOfTransform),
// against forming the transformed loop and computing r_R from scratch.
void BM_RealRadiusOfTransformUh60(benchmark::State& state) {
  const keel::StabilityRadiiOfTransform radii(uh60_tf_loop());
  const MatrixXd T = sample_transform();
  double r = 0.0;
  for (auto _ : state) {
    r = radii.real(T).radius;
    benchmark::DoNotOptimize(r);
  }
  state.counters["r_R"] = r;
}
BENCHMARK(BM_RealRadiusOfTransformUh60)->Unit(benchmark::kMicrosecond);

void BM_RealRadiusTransformedLoopUh60(benchmark::State& state) {
  const keel::StateSpace ctrl = keel::controllable_companion(keel::models::uh60_pitch_controller());
  const MatrixXd T = sample_transform();
  double r = 0.0;
  for (auto _ : state) {
    const keel::ClosedLoop cl =
        keel::form_closed_loop(keel::models::uh60_plant(), keel::similarity_transform(ctrl, T));
    r = keel::real_stability_radius(cl).radius;
    benchmark::DoNotOptimize(r);
  }
  state.counters["r_R"] = r;
}
BENCHMARK(BM_RealRadiusTransformedLoopUh60)->Unit(benchmark::kMicrosecond);

// r_R with the level-set certificate of the peak (range(1) = 1) against the frequency scan alone
// (range(1) = 0), side by side in one run: range(0) 0-3 are the UH-60 loops (TF form and
// balanced, continuous and at h = 0.01 s), 4-11 the loops of the `random` suite (n_c = 2 ... 20).
keel::ClosedLoop certificate_bench_loop(int which) {
  if (which < 4) {
    return which < 2 ? keel::form_closed_loop(keel::models::uh60_plant(), uh60_controller(which))
                     : uh60_discrete_loop(which - 2, 0.01);
  }
  static const std::vector<keel::models::RandomLoop> loops = keel::models::random_suite_loops(1);
  const keel::models::RandomLoop& l = loops.at(static_cast<std::size_t>(which - 4));
  return keel::form_closed_loop(l.plant, l.controller);
}

void BM_RealRadiusCertificate(benchmark::State& state) {
  const keel::ClosedLoop cl = certificate_bench_loop(static_cast<int>(state.range(0)));
  keel::StabilityRadiusOptions o;
  o.certify = state.range(1) != 0;
  keel::RealStabilityRadius r;
  for (auto _ : state) {
    r = keel::real_stability_radius(cl, o);
    benchmark::DoNotOptimize(r.radius);
  }
  state.counters["r_R"] = r.radius;
  state.counters["certified"] = r.certified ? 1.0 : 0.0;
  state.counters["N"] = static_cast<double>(cl.A_cl().rows());
}
BENCHMARK(BM_RealRadiusCertificate)
    ->ArgsProduct({benchmark::CreateDenseRange(0, 11, 1), {0, 1}})
    ->Unit(benchmark::kMicrosecond);

// Complex stability radius r_C = 1/||G||_inf (level-set H-infinity norm) of the same loops.
void BM_ComplexRadiusUh60(benchmark::State& state) {
  const keel::ClosedLoop cl = keel::form_closed_loop(
      keel::models::uh60_plant(), uh60_controller(static_cast<int>(state.range(0))));
  double r = 0.0;
  for (auto _ : state) {
    r = keel::complex_stability_radius(cl).radius;
    benchmark::DoNotOptimize(r);
  }
  state.counters["r_C"] = r;
}
BENCHMARK(BM_ComplexRadiusUh60)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

// LQR weight tuning of the quadrotor (problems/lqr_tuning.hpp): one evaluation of f, c and their
// derivatives at a fresh point (the problem caches the last point, so x alternates between two
// points). Arg 0: min Psi; 1: max r_R (critical frequency refined to full precision).
static void BM_LqrTuningEvaluation(benchmark::State& state) {
  keel::LqrTuningOptions o;
  o.objective =
      state.range(0) ? keel::LqrTuningObjective::RealRadius : keel::LqrTuningObjective::Psi;
  const keel::models::QuadrotorParameters p;
  const keel::StateSpace rot = keel::models::rotational_subsystem(keel::models::linearize_quadrotor(
      keel::models::QuadrotorState::Zero(), keel::models::hover_input(p), p));
  const keel::LqrWeightTuning t(rot, keel::models::default_attitude_q().diagonal(),
                                keel::models::default_attitude_r().diagonal(),
                                Eigen::VectorXd::Constant(6, 0.5), o);
  const Eigen::VectorXd x[2] = {t.nominal_point(), t.nominal_point().array() + 0.1};
  int k = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& xi = x[k++ & 1];
    benchmark::DoNotOptimize(t.objective(xi));
    benchmark::DoNotOptimize(t.gradient(xi));
    benchmark::DoNotOptimize(t.constraint_jacobian(xi));
  }
}
BENCHMARK(BM_LqrTuningEvaluation)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The whole min-Psi search of the UH-60 loop (TF-form controller) from T = I with nlopt:lbfgs, as
// `keel realize` runs it per start (tolerance 1e-10, the registry's recommended options), and the
// objective + gradient evaluations it makes, timed alone: counters "evaluations" (per solve) and
// "evaluations_s" (their cost, at the time of one Psi + gradient evaluation at T = I measured in
// the same run), so that solve / evaluations_s is the search's overhead factor; "psi" the
// optimum. benchmarks/octave/uh60_fminunc.m is the fminunc-style peer of the same search.
void BM_Uh60SearchFromIdentity(benchmark::State& state) {
  const keel::RealizationSearch search(
      keel::models::uh60_plant(),
      keel::controllable_companion(keel::models::uh60_pitch_controller()));
  const std::unique_ptr<keel::Solver> solver = keel::make_solver("nlopt:lbfgs");
  keel::SolverOptions o;
  o.tolerance = 1e-10;
  o.backend_options = keel::recommended_options("nlopt:lbfgs", search);
  const Eigen::VectorXd x0 = keel::vec(MatrixXd::Identity(3, 3));
  long evaluations = 0;
  double objective = 0.0;
  for (auto _ : state) {
    const keel::SolverResult r = solver->solve(search, x0, o);
    evaluations = r.objective_evaluations;
    objective = r.objective;
    benchmark::DoNotOptimize(r.objective);
  }
  // The evaluations alone: as many objective + gradient calls at T = I, timed in this run.
  const auto a = std::chrono::steady_clock::now();
  const int reps = 200;
  for (int k = 0; k < reps; ++k) {
    for (long e = 0; e < evaluations; ++e) {
      benchmark::DoNotOptimize(search.objective(x0));
      benchmark::DoNotOptimize(search.gradient(x0).data());
    }
  }
  const double each = std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count() /
                      (reps * static_cast<double>(std::max(evaluations, 1L)));
  state.counters["psi"] = std::exp(objective);  // the objective is log Psi_total
  state.counters["evaluations"] = static_cast<double>(evaluations);
  state.counters["evaluations_s"] = each * static_cast<double>(evaluations);
}
BENCHMARK(BM_Uh60SearchFromIdentity)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
