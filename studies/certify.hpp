// `keel certify`: exact stability verification of the controller as it is implemented
// (docs/certificates.md). The plant is discretized (ZOH) and every controller realization
// Tustin-discretized at the sample time, the controller coefficients are quantized to a
// fixed-point word length (or kept as doubles), and the closed loop's characteristic polynomial is
// formed and tested in exact rational arithmetic (synthesis/exact_stability.hpp), each double
// being the exact rational it is. Beside the exact verdict, a rigorous bound on the distance of
// the closed-loop eigenvalues to the stability boundary.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "studies/report.hpp"
#include "synthesis/state_space.hpp"

namespace keel::studies {

/// A loop to certify: the plant and the controller realizations (all of one controller, or a
/// single one read from a file), continuous or discrete.
struct CertifyCase {
  std::string name;
  StateSpace plant;
  std::vector<ControllerForm> forms;
};

/// The built-in cases: "uh60", "uh60-deg" (plant and uh60_controller_forms()) and "quadrotor"
/// (hover attitude plant and quadrotor_controller_forms()). InvalidArgument for another name.
CertifyCase builtin_certify_case(const std::string& name);

/// A controller realization from a JSON file: either {"A", "B", "C", "D": arrays of rows,
/// "sample_time": seconds (optional, 0 = continuous)} or a `keel realize` report.json, whose
/// "best" realization (at the report's "sample_time") is taken. InvalidArgument naming the file
/// and the field for anything else (unreadable, not JSON, missing or ragged matrices, sizes that
/// do not form a state-space model).
StateSpace read_realization_file(const std::string& path);

/// The largest file read_realization_file reads (64 MiB; a realize report.json of the UH-60
/// search is about 30 KB). Larger files, and anything but a regular file (/dev/zero, a FIFO),
/// are refused before reading.
inline constexpr std::uintmax_t kMaxRealizationFileBytes = 64u << 20;

/// Relative tolerance of require_realization_of: at each comparison point, the largest entry (in
/// magnitude) of the difference of the two transfer matrices over the largest entry of either.
inline constexpr double kRealizationTolerance = 1e-6;

/// Throws InvalidArgument "<where>: ..." unless `realization` realizes `controller`: the same
/// number of inputs, outputs and states, and the same transfer function, compared at 8 points
/// (s, or z for discrete models, at radii of the scale of the controller's poles, off the real
/// axis) to the relative tolerance kRealizationTolerance. A continuous model is compared with a
/// discrete one after Tustin discretization at the discrete one's sample time; two discrete
/// models at different sample times are left to certify_report, which refuses them.
void require_realization_of(const StateSpace& realization, const StateSpace& controller,
                            const std::string& where);

/// The realization of `--realization FILE` as the one form to certify of `c`:
/// read_realization_file(path), checked with require_realization_of against c's first form (the
/// controller), where = "--realization: <path>".
ControllerForm realization_form(const CertifyCase& c, const std::string& path);

/// Certifies every realization of `c` at sample time h (> 0: discrete loop, plant by ZOH and a
/// continuous realization by Tustin; a discrete plant or realization must already have sample
/// time h; 0: continuous loop, Routh-Hurwitz). bits > 0 quantizes the controller coefficients to
/// W = bits fixed-point (coefficient_formats: one fractional-bit count per matrix, no saturation;
/// discrete loops only); 0 keeps them as doubles. JSON with stable keys:
///   {"case", "sample_time", "implementation", "rows": [{"name", "verdict" ("stable" |
///    "unstable"), "method", "degree", "max_coefficient_bits", "fp_distance",
///    "eigenvalue_error_bound", "margin_lower_bound", "floating_point_decides", "seconds",
///    "characteristic_polynomial"}], "total_seconds"}
/// Unbounded figures are null. InvalidArgument for bad h, bits or mismatched models.
nlohmann::json certify_report(const CertifyCase& c, double h, int bits);

/// Markdown rendering of certify_report (a table and how to read it).
std::string certify_markdown(const nlohmann::json& report);

}  // namespace keel::studies
