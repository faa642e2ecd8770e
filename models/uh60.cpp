#include "models/uh60.hpp"

#include <cmath>
#include <string>

#include "base/error.hpp"

namespace keel::models {

Uh60Derivatives uh60_derivatives(Uh60Variant variant) {
  const double pi = std::acos(-1.0);
  Uh60Derivatives d{-0.06, -3.1, 0.478, 2.3493, -47.24, 32.283};
  if (variant == Uh60Variant::RadianConsistent) {
    d.X_Blc = 0.478 * 180.0 / pi;
    d.M_u = 2.3493 * pi / 180.0;
  }
  return d;
}

StateSpace uh60_plant(Uh60Variant variant) {
  const Uh60Derivatives d = uh60_derivatives(variant);
  Eigen::MatrixXd A(3, 3), B(3, 1), C(1, 3), D = Eigen::MatrixXd::Zero(1, 1);
  A << d.X_u, 0.0, -d.g,  //
      d.M_u, d.M_q, 0.0,  //
      0.0, 1.0, 0.0;
  B << d.X_Blc, d.M_Blc, 0.0;
  C << 0.0, 0.0, 1.0;
  return StateSpace(A, B, C, D);
}

TransferFunction uh60_pitch_controller(double b, double K_theta) {
  if (!(b > 0.0) || !std::isfinite(b)) {
    throw InvalidArgument("uh60_pitch_controller: b is " + std::to_string(b) +
                          ", expected a positive design parameter");
  }
  if (!(K_theta <= 0.0) || !std::isfinite(K_theta)) {
    throw InvalidArgument("uh60_pitch_controller: K_theta is " + std::to_string(K_theta) +
                          ", expected K_theta <= 0 (seed section 4)");
  }
  const double k = -K_theta * 2500.0 / (b * b);
  // k (s + b)^2 / (s (s + 50)^2)
  return TransferFunction({k, 2.0 * b * k, b * b * k}, {1.0, 100.0, 2500.0, 0.0});
}

std::string uh60_variant_name(Uh60Variant variant) {
  return variant == Uh60Variant::RadianConsistent ? "uh60" : "uh60-deg";
}

}  // namespace keel::models
