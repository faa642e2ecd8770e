// Rendering of gnuplot scripts to PNG for the report builders (studies/quadrotor.cpp,
// studies/quadrotor_envelope.cpp), and the trajectory CSV they share.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "models/quadrotor_control.hpp"

namespace keel::studies {

/// Writes every entry of `files` into a private temporary folder, runs `gnuplot script` there
/// and adds the listed PNG outputs to `files` (name -> bytes). The folder is removed afterwards.
/// Throws std::runtime_error (with gnuplot's first log line) if gnuplot fails or a PNG is
/// missing.
void render_gnuplot(std::map<std::string, std::string>& files, const std::string& script,
                    const std::vector<std::string>& pngs);

/// CSV of a trajectory: columns t, the 12 states, u1..u4, omega1..omega4 (10 significant
/// digits).
std::string quadrotor_trajectory_csv(const models::QuadrotorTrajectory& tr);

}  // namespace keel::studies
