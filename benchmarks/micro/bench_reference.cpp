// Google Benchmark timings of keel against SLICOT on the same inputs
// (benchmarks/bench_reference.hpp builds them; benchmarks/slicot.hpp calls SLICOT), keel and SLICOT
// in the same run:
//   BM_Care / BM_Dare     solve_care / solve_dare against SB02OD, random problems of order n;
//   BM_Lyapunov           solve_lyapunov against SB03MD;  BM_Sylvester: solve_sylvester / SB04MD;
//   BM_Hinf               hinf_norm against AB13DD on the chain and heat loops (plant order n);
//   BM_ComplexRadius      complex_stability_radius on the same loops (AB13DD gives 1 / ||G||).
// Arguments: {n, side (0 keel, 1 SLICOT)} (BM_Hinf: {family (0 chain, 1 heat), n, side}). Counters:
// the relative residual (long double, the same function for both sides) or the norm. The n = 500
// and 1000 rows take seconds per solve: run with --benchmark_filter and --benchmark_repetitions
// as needed, e.g. --benchmark_filter='BM_Care/200' --benchmark_repetitions=3.
#include <benchmark/benchmark.h>

#include <stdexcept>
#include <string>

#include "benchmarks/bench_reference.hpp"
#include "benchmarks/slicot.hpp"
#include "synthesis/lyapunov.hpp"
#include "synthesis/riccati.hpp"
#include "synthesis/stability_radius.hpp"

namespace {

using namespace keel;
using Eigen::MatrixXd;

const char* side_name(long side) {
  return side == 0 ? "keel" : "SLICOT";
}

void riccati(benchmark::State& state, bool discrete) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const bench::RiccatiProblem p = bench::reference_riccati_problem(n, discrete);
  const MatrixXd none;
  MatrixXd X;
  for (auto _ : state) {
    if (state.range(1) == 0) {
      X = (discrete ? solve_dare(p.A, p.B, p.Q, p.R) : solve_care(p.A, p.B, p.Q, p.R)).P;
    } else {
      X = discrete ? bench::slicot_dare(p.A, p.B, p.Q, p.R)
                   : bench::slicot_care(p.A, p.B, p.Q, p.R);
    }
    benchmark::DoNotOptimize(X.data());
  }
  state.SetLabel(side_name(state.range(1)));
  state.counters["residual"] =
      bench::riccati_relative_residual(discrete, p.A, p.B, p.Q, p.R, none, X);
}

void BM_Care(benchmark::State& state) {
  riccati(state, false);
}
void BM_Dare(benchmark::State& state) {
  riccati(state, true);
}

void BM_Lyapunov(benchmark::State& state) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const auto problem = bench::reference_lyapunov_problem(n);
  const MatrixXd &A = problem.first, &Q = problem.second;
  MatrixXd X;
  for (auto _ : state) {
    X = state.range(1) == 0 ? solve_lyapunov(A, Q) : bench::slicot_lyapunov(A, Q);
    benchmark::DoNotOptimize(X.data());
  }
  state.SetLabel(side_name(state.range(1)));
  state.counters["residual"] = bench::lyapunov_relative_residual(A, Q, X);
}

void BM_Sylvester(benchmark::State& state) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const bench::SylvesterProblem p = bench::reference_sylvester_problem(n);
  MatrixXd X;
  for (auto _ : state) {
    X = state.range(1) == 0 ? solve_sylvester(p.A, p.B, p.C)
                            : bench::slicot_sylvester(p.A, p.B, p.C);
    benchmark::DoNotOptimize(X.data());
  }
  state.SetLabel(side_name(state.range(1)));
  state.counters["residual"] = bench::sylvester_relative_residual(p.A, p.B, p.C, X);
}

bench::ReferenceLoop large_loop(long family, long n) {
  for (bench::ReferenceLoop& l : bench::reference_loops({n})) {
    if (l.family == (family == 0 ? "chain" : "heat")) return l;
  }
  throw std::runtime_error("no such loop");
}

void BM_Hinf(benchmark::State& state) {
  const bench::ReferenceLoop l = large_loop(state.range(0), state.range(1));
  const ClosedLoop& cl = l.loop;
  const MatrixXd A = cl.A_cl(), D = MatrixXd::Zero(cl.M2.rows(), cl.M1.cols());
  const StateSpace G(A, cl.M1, cl.M2, D, cl.sample_time);
  double norm = 0.0;
  for (auto _ : state) {
    norm = state.range(2) == 0 ? hinf_norm(G, 1e-10).norm
                               : bench::slicot_linf_norm(A, cl.M1, cl.M2, D, 0.0, 1e-10).norm;
    benchmark::DoNotOptimize(norm);
  }
  state.SetLabel(l.name + " " + side_name(state.range(2)));
  state.counters["norm"] = norm;
}

void BM_ComplexRadius(benchmark::State& state) {
  const bench::ReferenceLoop l = large_loop(state.range(0), state.range(1));
  double r = 0.0;
  for (auto _ : state) {
    r = complex_stability_radius(l.loop).radius;
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel(l.name + " keel");
  state.counters["r_C"] = r;
}

void sizes(benchmark::internal::Benchmark* b) {
  for (long n : {10, 50, 200, 500, 1000})
    for (long side : {0, 1}) b->Args({n, side});
}

void loop_sizes(benchmark::internal::Benchmark* b) {
  for (long family : {0, 1})
    for (long n : {10, 50, 200, 500, 1000})
      for (long side : {0, 1}) b->Args({family, n, side});
}

void loop_sizes_keel(benchmark::internal::Benchmark* b) {
  for (long family : {0, 1})
    for (long n : {10, 50, 200, 500, 1000}) b->Args({family, n});
}

BENCHMARK(BM_Care)->Apply(sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Dare)->Apply(sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Lyapunov)->Apply(sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Sylvester)->Apply(sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Hinf)->Apply(loop_sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ComplexRadius)->Apply(loop_sizes_keel)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
