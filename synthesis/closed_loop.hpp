// Closed loop of a plant and a dynamic output-feedback controller in the A_cl = M0 + M1 X M2
// form (docs/references.md section 3; seed section 3.2).
#pragma once

#include "synthesis/eigen.hpp"

#include "synthesis/state_space.hpp"

namespace keel {

/// Plant (A_p, B_p, C_p, D_p = 0) with input u and measured output y; controller
/// x_c' = A_c x_c + B_c y, u = D_c y + C_c x_c. Sign convention: the controller output is
/// ADDED to the plant input (u = +controller(y)); a negative-feedback controller carries its
/// own minus sign. Controller parameters X = [D_c C_c; B_c A_c]; closed-loop state [x_p; x_c].
///   A_cl = M0 + M1 X M2,  M0 = [A_p 0; 0 0],  M1 = [B_p 0; 0 I],  M2 = [C_p 0; 0 I].
struct ClosedLoop {
  Eigen::MatrixXd M0, M1, M2, X;
  Eigen::Index plant_order = 0, controller_order = 0;
  double sample_time = 0.0;
  /// M0 + M1 X M2.
  Eigen::MatrixXd A_cl() const;
  /// Closed-loop matrix for another controller parameter matrix of the same shape.
  Eigen::MatrixXd A_cl(const Eigen::Ref<const Eigen::MatrixXd>& X_other) const;
};

/// X = [D_c C_c; B_c A_c] ((m + n_c) x (p + n_c) for a controller with p inputs, m outputs).
Eigen::MatrixXd controller_matrix(const StateSpace& controller);

/// Forms the closed loop. Requirements (InvalidArgument otherwise): plant D = 0, controller
/// inputs == plant outputs, controller outputs == plant inputs, equal sample times.
ClosedLoop form_closed_loop(const StateSpace& plant, const StateSpace& controller);

}  // namespace keel
