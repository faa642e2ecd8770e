#include "models/quadrotor.hpp"

#include <string>

#include <unsupported/Eigen/AutoDiff>

#include "base/error.hpp"

namespace keel::models {

Eigen::Matrix4d rotor_mixing_matrix(const QuadrotorParameters& p) {
  Eigen::Matrix4d M;
  M << p.b, p.b, p.b, p.b,  //
      0, -p.b, 0, p.b,      //
      -p.b, 0, p.b, 0,      //
      -p.d, p.d, -p.d, p.d;
  return M;
}

QuadrotorInput rotor_inputs(const Eigen::Vector4d& o, const QuadrotorParameters& p) {
  return rotor_mixing_matrix(p) * o;
}

Eigen::Vector4d rotor_speeds_squared(const QuadrotorInput& u, const QuadrotorParameters& p) {
  const Eigen::Vector4d o = rotor_mixing_matrix(p).partialPivLu().solve(u);
  for (int i = 0; i < 4; ++i) {
    if (o[i] < 0.0) {
      throw InvalidArgument("rotor_speeds_squared: rotor " + std::to_string(i + 1) +
                            " would need Omega^2 = " + std::to_string(o[i]) + " < 0 for u = (" +
                            std::to_string(u[0]) + ", " + std::to_string(u[1]) + ", " +
                            std::to_string(u[2]) + ", " + std::to_string(u[3]) + ")");
    }
  }
  return o;
}

QuadrotorInput hover_input(const QuadrotorParameters& p) {
  return QuadrotorInput(p.m * p.g, 0.0, 0.0, 0.0);
}

QuadrotorLinearization linearize_quadrotor(const QuadrotorState& X_e, const QuadrotorInput& u_e,
                                           const QuadrotorParameters& p) {
  using Derivs = Eigen::Matrix<double, 16, 1>;
  using AD = Eigen::AutoDiffScalar<Derivs>;
  Eigen::Matrix<AD, 12, 1> X;
  Eigen::Matrix<AD, 4, 1> u;
  for (int i = 0; i < 12; ++i) X[i] = AD(X_e[i], 16, i);
  for (int i = 0; i < 4; ++i) u[i] = AD(u_e[i], 16, 12 + i);
  const Eigen::Matrix<AD, 12, 1> f = quadrotor_dynamics<AD>(X, u, p);
  QuadrotorLinearization out;
  for (int r = 0; r < 12; ++r) {
    out.A.row(r) = f[r].derivatives().head<12>().transpose();
    out.B.row(r) = f[r].derivatives().tail<4>().transpose();
  }
  return out;
}

StateSpace quadrotor_attitude_model(const QuadrotorLinearization& lin) {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3, 12);
  C(0, kPhi) = C(1, kTheta) = C(2, kPsi) = 1.0;
  return StateSpace(lin.A, lin.B.rightCols(3), C, Eigen::MatrixXd::Zero(3, 3));
}

}  // namespace keel::models
