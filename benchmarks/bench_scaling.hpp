// The `large` benchmark suite (docs/large-plants.md): r_R and a Nyquist sweep on the
// sparse loops of models/large_plants.hpp (mass-spring chain, heat rod) at growing plant order,
// by the sparse path (synthesis/sparse_loop.hpp: KLU + Schur complement, shift-invert Arnoldi)
// and, up to a size limit, by the dense one (synthesis/stability_radius.hpp, nyquist.hpp), for
// the scaling table and plot of the benchmark report.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace keel::bench {

struct ScalingOptions {
  /// Plant states (the chain rounds up to even).
  std::vector<Eigen::Index> sizes{100, 400, 1000, 4000, 10000};
  Eigen::Index dense_limit = 1000;  ///< the dense r_R runs for n <= dense_limit
  /// The dense Nyquist sweep (a dense complex LU of sI - A_p per frequency, O(n^3) each: about
  /// 60 s for 1,000 frequencies at n = 400 on the development machine, so ~15 min at 1,000) runs
  /// for n <= nyquist_dense_limit.
  Eigen::Index nyquist_dense_limit = 400;
  /// Of the Nyquist sweep, log-spaced over [1e-3, 1e2] rad/s.
  int frequencies = 1000;
  /// Timed runs per measurement (median); 1 once a run takes > 1 s.
  int repetitions = 3;
};

/// One row per (loop, path, measure): {"family", "name", "n", "nonzeros", "path": "sparse" |
/// "dense", "measure": "r_R" | "nyquist", "value" (r_R, or min |det(I + L)| over the sweep),
/// "median_time_s", "runs"}; "median_time_s" and "runs" are timing fields (timings.json).
/// InvalidArgument for an empty or bad size list, frequencies < 2 or repetitions < 1.
nlohmann::json scaling_benchmark(const ScalingOptions& options = {});

/// "## Scaling: sparse and dense paths": the time table, the sparse/dense agreement of the
/// values, where the sparse path starts to win and its growth exponent in n, and the plot
/// scaling.png (added to `files` with scaling.csv and scaling.gp). `rows` as returned by
/// scaling_benchmark, timing fields included. std::runtime_error if gnuplot fails.
std::string scaling_markdown(const nlohmann::json& rows, std::map<std::string, std::string>& files);

}  // namespace keel::bench
