#include "models/quadrotor.hpp"

#include <string>

#include <unsupported/Eigen/AutoDiff>

#include "synthesis/error.hpp"

namespace keel::models {

QuadrotorInput rotor_inputs(const Eigen::Vector4d& o, const QuadrotorParameters& p) {
  return QuadrotorInput(p.b * o.sum(), p.b * (o[3] - o[1]), p.b * (o[2] - o[0]),
                        p.d * (o[1] + o[3] - o[0] - o[2]));
}

Eigen::Vector4d rotor_speeds_squared(const QuadrotorInput& u, const QuadrotorParameters& p) {
  // Solve the 4x4 linear map of rotor_inputs: M o = u.
  Eigen::Matrix4d M;
  M << p.b, p.b, p.b, p.b,  //
      0, -p.b, 0, p.b,      //
      -p.b, 0, p.b, 0,      //
      -p.d, p.d, -p.d, p.d;
  const Eigen::Vector4d o = M.partialPivLu().solve(u);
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
