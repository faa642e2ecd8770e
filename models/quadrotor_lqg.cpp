#include "models/quadrotor_lqg.hpp"

#include <string>

#include "base/error.hpp"
#include "models/quadrotor_control.hpp"

namespace keel::models {

namespace {

std::string dims(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

// K from `regulator`; the Kalman filter is the LQR of the dual system (A^T, C^T) with state
// weight W and input weight V, so L = (V^-1 C P)^T.
AttitudeLqg assemble(const StateSpace& plant, RiccatiSolution regulator, const Eigen::MatrixXd& W,
                     const Eigen::MatrixXd& V) {
  RiccatiSolution estimator = solve_care(plant.A().transpose(), plant.C().transpose(), W, V);
  const Eigen::MatrixXd K = regulator.K;
  const Eigen::MatrixXd L = estimator.K.transpose();
  StateSpace controller = observer_based_controller(plant, K, L);
  return AttitudeLqg{plant, std::move(regulator), std::move(estimator), K, L, W,
                     V,     std::move(controller)};
}

}  // namespace

Eigen::MatrixXd default_attitude_process_noise(const QuadrotorParameters& p,
                                               const AttitudeNoiseModel& noise) {
  const double s_tau = noise.torque_rms * noise.torque_rms * noise.noise_period;
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(6, 6);
  W(1, 1) = s_tau / (p.Jx * p.Jx);
  W(3, 3) = s_tau / (p.Jy * p.Jy);
  W(5, 5) = s_tau / (p.Jz * p.Jz);
  return W;
}

Eigen::MatrixXd default_attitude_measurement_noise(const AttitudeNoiseModel& noise) {
  return noise.attitude_rms * noise.attitude_rms * noise.noise_period *
         Eigen::MatrixXd::Identity(3, 3);
}

StateSpace observer_based_controller(const StateSpace& plant, const Eigen::MatrixXd& K,
                                     const Eigen::MatrixXd& L) {
  const Eigen::Index n = plant.order(), m = plant.inputs(), p = plant.outputs();
  if (K.rows() != m || K.cols() != n) {
    std::string msg("observer_based_controller: K is ");
    msg.append(dims(K)).append(", expected ").append(std::to_string(m)).append("x");
    msg.append(std::to_string(n)).append(" (plant inputs x states)");
    throw InvalidArgument(msg);
  }
  if (L.rows() != n || L.cols() != p) {
    std::string msg("observer_based_controller: L is ");
    msg.append(dims(L)).append(", expected ").append(std::to_string(n)).append("x");
    msg.append(std::to_string(p)).append(" (plant states x outputs)");
    throw InvalidArgument(msg);
  }
  if (plant.D().cwiseAbs().maxCoeff() != 0.0) {
    throw InvalidArgument("observer_based_controller: the plant has D != 0");
  }
  const Eigen::MatrixXd Ac = plant.A() - plant.B() * K - L * plant.C();
  return StateSpace(Ac, L, -K, Eigen::MatrixXd::Zero(m, p), plant.sample_time());
}

AttitudeLqg attitude_lqg(const StateSpace& plant, const Eigen::MatrixXd& Q,
                         const Eigen::MatrixXd& R, const Eigen::MatrixXd& W,
                         const Eigen::MatrixXd& V) {
  return assemble(plant, lqr(plant, Q, R), W, V);
}

AttitudeLqg hover_attitude_lqg(const QuadrotorParameters& p, const AttitudeNoiseModel& noise) {
  const StateSpace plant =
      rotational_subsystem(linearize_quadrotor(QuadrotorState::Zero(), hover_input(p), p));
  return assemble(plant, hover_attitude_lqr(p), default_attitude_process_noise(p, noise),
                  default_attitude_measurement_noise(noise));
}

}  // namespace keel::models
