// Google Benchmark timings of the sparse path against the dense one on the `large` loops
// (models/large_plants.hpp; docs/large-plants.md): r_R and a 1,000-frequency Nyquist
// sweep for the mass-spring chain and the heat rod at n = 10^2, 400, 10^3, 10^4 plant states.
// The dense r_R runs up to n = 10^3 (at 10^4 it needs the eigen-decomposition of a 10^4 x 10^4
// matrix), the dense Nyquist sweep up to 400 (1,000 dense complex LUs of sI - A_p, O(n^3) each).
// Arguments: {family (0 chain, 1 heat), n, path (0 dense, 1 sparse)}.
// BM_SparseSearchSetup / BM_SparseSearchPsiGradient: the realization search on the chain with the
// passive controller of order n_c (3, 10, 30, 100): building the search (spectrum, eigenvectors,
// radius grid, starts) and one evaluation of f = log Psi(T) with its gradient. Arguments: {n,
// n_c}.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "models/large_plants.hpp"
#include "problems/realization_search.hpp"
#include "synthesis/nyquist.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/stability_radius.hpp"

namespace {

using namespace keel;

models::LargeLoop make_loop(long family, long n) {
  for (models::LargeLoop& l : models::large_suite_loops({n}, 3)) {
    if ((family == 0) == (l.family == "chain")) return l;
  }
  throw std::runtime_error("no such loop");
}

std::vector<double> sweep_frequencies() {
  std::vector<double> w(1000);
  for (int i = 0; i < 1000; ++i) w[i] = 1e-3 * std::pow(10.0, 5.0 * i / 999.0);
  return w;
}

void label(benchmark::State& state, const models::LargeLoop& l, bool sparse) {
  state.SetLabel(l.name + (sparse ? " sparse" : " dense"));
  state.counters["n"] = static_cast<double>(l.plant.order());
}

void BM_LargeRealRadius(benchmark::State& state) {
  const models::LargeLoop l = make_loop(state.range(0), state.range(1));
  const bool sparse = state.range(2) == 1;
  const SparseClosedLoop sl = form_sparse_closed_loop(l.plant, l.controller);
  const ClosedLoop dl = sparse ? ClosedLoop{} : to_dense(sl);
  double r = 0.0;
  for (auto _ : state) {
    r = sparse ? real_stability_radius(sl).radius : real_stability_radius(dl).radius;
    benchmark::DoNotOptimize(r);
  }
  label(state, l, sparse);
  state.counters["r_R"] = r;
}

void BM_LargeNyquist(benchmark::State& state) {
  const models::LargeLoop l = make_loop(state.range(0), state.range(1));
  const bool sparse = state.range(2) == 1;
  const SparseClosedLoop sl = form_sparse_closed_loop(l.plant, l.controller);
  const StateSpace dense_plant =
      sparse ? StateSpace::gain(Eigen::MatrixXd::Zero(1, 1)) : l.plant.to_dense();
  const std::vector<double> w = sweep_frequencies();
  double m = 0.0;
  for (auto _ : state) {
    m = sparse ? nyquist_sweep(sl, w).min_abs_det
               : nyquist_sweep(dense_plant, l.controller, w).min_abs_det;
    benchmark::DoNotOptimize(m);
  }
  label(state, l, sparse);
  state.counters["min_abs_det"] = m;
}

// Sparse at every size; dense r_R up to 1000, dense Nyquist up to 400 (one sweep is ~60 s there).
void radius_args(benchmark::internal::Benchmark* b) {
  for (long family : {0L, 1L}) {
    for (long n : {100L, 400L, 1000L, 10000L}) {
      b->Args({family, n, 1});
      if (n <= 1000) b->Args({family, n, 0});
    }
  }
}

void nyquist_args(benchmark::internal::Benchmark* b) {
  for (long family : {0L, 1L}) {
    for (long n : {100L, 400L, 1000L, 10000L}) {
      b->Args({family, n, 1});
      if (n <= 400) b->Args({family, n, 0});
    }
  }
}

RealizationSearch chain_search(long n, long nc) {
  return RealizationSearch(models::mass_spring_chain(n),
                           models::passive_lowpass_controller(static_cast<int>(nc), 0.5, 0.5, 5.0));
}

void BM_SparseSearchSetup(benchmark::State& state) {
  long found = 0;
  for (auto _ : state) {
    const RealizationSearch s = chain_search(state.range(0), state.range(1));
    found = static_cast<long>(s.closed_loop_eigenvalues().size());
    benchmark::DoNotOptimize(found);
  }
  state.counters["n"] = static_cast<double>(state.range(0));
  state.counters["n_c"] = static_cast<double>(state.range(1));
  state.counters["eigenvalues"] = static_cast<double>(found);
}

void BM_SparseSearchPsiGradient(benchmark::State& state) {
  const RealizationSearch s = chain_search(state.range(0), state.range(1));
  const Eigen::VectorXd x = s.starting_points().front().x;  // identity
  for (auto _ : state) {
    const double f = s.objective(x);
    const Eigen::VectorXd g = s.gradient(x);
    benchmark::DoNotOptimize(f);
    benchmark::DoNotOptimize(g.data());
  }
  state.counters["n"] = static_cast<double>(state.range(0));
  state.counters["n_c"] = static_cast<double>(state.range(1));
  state.counters["eigenvalues"] = static_cast<double>(s.closed_loop_eigenvalues().size());
}

void order_args(benchmark::internal::Benchmark* b) {
  for (long nc : {3L, 10L, 30L, 100L}) b->Args({10000, nc});
}

}  // namespace

BENCHMARK(BM_SparseSearchSetup)->Apply(order_args)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SparseSearchPsiGradient)->Apply(order_args)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LargeRealRadius)->Apply(radius_args)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LargeNyquist)->Apply(nyquist_args)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
