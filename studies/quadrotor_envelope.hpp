// `keel quadrotor envelope`: the one-state-at-a-time envelope sweep of the attitude LQR, its gain
// schedule, and a comparison from large initial conditions of the hover-only LQR against the
// scheduled gains (and, as a reference, the LQR recomputed at the current state), in the
// nonlinear closed loop (docs/quadrotor-envelope.md).
#pragma once

#include <map>
#include <string>

namespace keel::studies {

struct QuadrotorEnvelopeReportOptions {
  double t_end = 10.0;       ///< s, simulated time of each comparison run
  double max_omega = 400.0;  ///< rad/s; > 0 adds runs with the rotor speeds clamped to it
  double attitude = 1.0;     ///< rad, phi = theta = psi of the main comparison initial condition
  double rate = 1.5;         ///< rad/s, phid = thetad = psid of it
  int points = 13;           ///< grid points per swept state (odd >= 3)
};

/// Files of the report (name -> contents): envelope.md (grid, per swept state and point the
/// coupling terms, closed-loop poles, abscissa, damping and margins, the K ranges, and the
/// comparison table), envelope.csv (one row per grid point), comparison.csv (one row per run),
/// envelope.json ({"options", "comparison": the rows of comparison.csv, null where undefined}),
/// hover.csv, scheduled.csv, pointwise.csv (the trajectories from the main initial condition,
/// unsaturated, columns as keel quadrotor simulate), plots.gp and envelope.png, margins.png,
/// attitudes.png, rotors.png (gnuplot). The comparison runs from the seed's initial condition
/// and from s * (attitude, rate) for s = 0.5, 0.75, 1, 1.25. Throws keel::InvalidArgument for
/// bad options, std::runtime_error if gnuplot fails.
std::map<std::string, std::string> quadrotor_envelope_report(
    const QuadrotorEnvelopeReportOptions& options = {});

}  // namespace keel::studies
