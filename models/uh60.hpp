// UH-60 (Black Hawk) hover, longitudinal pitch-hold loop (seed section 4; docs/references.md
// section 1).
#pragma once

#include <string>

#include "synthesis/state_space.hpp"
#include "synthesis/transfer_function.hpp"

namespace keel::models {

/// Which set of stability derivatives to use.
enum class Uh60Variant {
  /// Default. Angles in radians throughout: X_Blc and M_u converted from the tabulated degree
  /// units (X_Blc = 0.478 * 180/pi, M_u = 2.3493 * pi/180), so u' = X_u u - g theta is consistent.
  RadianConsistent,
  /// The derivatives exactly as tabulated (mixed degree units), kept as the named variant
  /// "uh60-deg" for comparison with the seed.
  Tabulated,
};

/// Near-hover longitudinal stability derivatives (ControlTheoryPro "Helicopter Hover Example",
/// credited to C.-I. Lim, Arizona State University).
struct Uh60Derivatives {
  double X_u;    ///< 1/s
  double M_q;    ///< 1/s
  double X_Blc;  ///< ft/s^2 per rad of cyclic (per deg in the tabulated variant)
  double M_u;    ///< rad/s^2 per ft/s (deg/s^2 per ft/s in the tabulated variant)
  double M_Blc;  ///< 1/s^2 (pitch acceleration per cyclic input)
  double g;      ///< ft/s^2
};

Uh60Derivatives uh60_derivatives(Uh60Variant variant = Uh60Variant::RadianConsistent);

/// Hover longitudinal plant, seed eqs. (15)-(16) in state space:
///   u' = X_u u - g theta + X_Blc B_lc,  q' = M_u u + M_q q + M_Blc B_lc,  theta' = q.
/// States [u (ft/s), q (rad/s), theta (rad)], input B_lc (longitudinal cyclic), output theta.
StateSpace uh60_plant(Uh60Variant variant = Uh60Variant::RadianConsistent);

/// Pitch-hold controller of seed eq. (17): B_lc = (K_theta/s)(theta_c - F(s) theta),
/// F(s) = 50^2 (s + b)^2 / ((s + 50)^2 b^2). Returned is the realized feedback map
/// theta -> B_lc = -K_theta F(s)/s (keel's convention: controller output added to the plant
/// input, the controller carries its own sign). Defaults b = 2, K_theta = -1 give
/// +625 (s + 2)^2 / (s (s + 50)^2). Requires b > 0 and K_theta <= 0 (seed section 4).
TransferFunction uh60_pitch_controller(double b = 2.0, double K_theta = -1.0);

/// Name of the variant as used on the command line: "uh60" or "uh60-deg".
std::string uh60_variant_name(Uh60Variant variant);

}  // namespace keel::models
