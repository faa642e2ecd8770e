// The `carex` benchmark suite: keel's CARE and DARE solvers (synthesis/riccati.hpp) on
// the SLICOT CAREX/DAREX examples and the extra cases of the Octave fixture
// tests/fixtures/riccati.json, for accuracy (residual, error against the refined reference and
// the exact solution where the generator gives one, next to Octave's own figures) and speed.
#pragma once

#include <string>
#include <string_view>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "benchmarks/embedded_data.hpp"

namespace keel::bench {

/// A matrix of the fixture (tests/fixture_io.hpp's convention): an array of rows; a bare number is
/// 1 x 1, a flat array of numbers one row, [] or null empty. InvalidArgument otherwise.
Eigen::MatrixXd riccati_fixture_matrix(const nlohmann::json& j);

/// Every "care" and "dare" case of the fixture solved by solve_care / solve_dare. JSON:
///   [{"equation": "care"|"dare", "name", "source", "n", "m", "status": "solved"|"failed",
///     "message", "relative_residual", "error_vs_reference", "error_vs_exact" (or null),
///     "octave_relative_residual", "octave_error_vs_exact" (or null), "kappa_estimate",
///     "median_time_s", "solves"}]
/// Errors are ||P - P_ref||_F / ||P_ref||_F (relative, Frobenius); time: median wall time of up to
/// `repetitions` solves (fewer once 0.2 s are spent). A solver exception gives "failed" with its
/// message (the case stays in the table). InvalidArgument for repetitions < 1.
nlohmann::json riccati_benchmark(int repetitions = 5);

/// Markdown section ("## Riccati solvers (CAREX / DAREX)") with the table of riccati_benchmark.
std::string riccati_markdown(const nlohmann::json& rows);

/// CSV of riccati_benchmark (one row per case).
std::string riccati_csv(const nlohmann::json& rows);

}  // namespace keel::bench
