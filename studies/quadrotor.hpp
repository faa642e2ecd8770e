// `keel quadrotor simulate`: the hover-LQR attitude loop of the quadrotor from the seed's
// initial condition, nonlinear and linearized, with CSV data, gnuplot PNG plots and a report.
#pragma once

#include <map>
#include <string>

#include "models/quadrotor_control.hpp"

namespace keel::studies {

/// Files of the report (name -> contents): report.md, report.json ({"t_end", "max_omega",
/// "initial_state", "lqr_gain", "closed_loop_eigenvalues": [[re, im]], "runs": [{"model":
/// "nonlinear"|"linearized", "settling_time_1mrad" (s, null if never), "final_time",
/// "final_state" (12 states), nonlinear only: "max_rotor_speed" (rad/s),
/// "min_commanded_omega_squared" (rad^2/s^2)}]}), nonlinear.csv, linear.csv (columns t,
/// the 12 states, u1..u4, Omega1..4), plots.gp, attitudes.png, rates.png, rotors.png (rendered
/// by gnuplot in a temporary folder). Throws std::runtime_error if gnuplot fails.
/// max_omega (rad/s, 0 = none) saturates the rotor speeds.
std::map<std::string, std::string> quadrotor_simulation_report(double t_end, double max_omega);

}  // namespace keel::studies
