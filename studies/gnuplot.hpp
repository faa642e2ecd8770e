// Rendering of gnuplot scripts to PNG for the report builders (studies/quadrotor.cpp,
// studies/quadrotor_envelope.cpp), and the trajectory CSV they share.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "models/quadrotor_control.hpp"

namespace keel::studies {

/// The report file that says which plots gnuplot could not draw and why (render_gnuplot);
/// write_files_atomically adds its text to every Markdown page of the report.
inline constexpr const char* kPlotsMissing = "plots-missing.txt";

/// Writes every entry of `files` into a private temporary folder (mkdtemp in TMPDIR when that is
/// a writable folder where one can be made, else in /tmp), runs gnuplot there on `script`
/// (posix_spawnp with an argument vector, no shell: any character in the paths is fine; stdin
/// /dev/null, its output in a log in that folder) and adds the listed PNG outputs to `files` (name
/// -> bytes). The folder is removed afterwards. A failure (no usable temporary folder, gnuplot
/// missing, its exit status or signal and the first line it printed, a PNG not written) does not
/// throw: the plots are left out, the reason is appended to files[kPlotsMissing] (the script and
/// its data stay in `files`, so the plots can be drawn later) and printed on stderr as one "keel:
/// warning: ..." line.
void render_gnuplot(std::map<std::string, std::string>& files, const std::string& script,
                    const std::vector<std::string>& pngs);

/// CSV of a trajectory: columns t, the 12 states, u1..u4, omega1..omega4 (10 significant
/// digits).
std::string quadrotor_trajectory_csv(const models::QuadrotorTrajectory& tr);

}  // namespace keel::studies
