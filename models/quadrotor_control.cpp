#include "models/quadrotor_control.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <string>

#include <boost/numeric/odeint.hpp>

#include "base/error.hpp"

namespace keel::models {

namespace {
constexpr std::array<int, 6> kRot{kPhi, kPhid, kTheta, kThetad, kPsi, kPsid};
}

StateSpace rotational_subsystem(const QuadrotorLinearization& lin) {
  Eigen::MatrixXd A(6, 6), B(6, 3), C = Eigen::MatrixXd::Zero(3, 6);
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) A(i, j) = lin.A(kRot[i], kRot[j]);
    B.row(i) = lin.B.row(kRot[i]).tail(3);
  }
  C(0, 0) = C(1, 2) = C(2, 4) = 1.0;
  return StateSpace(A, B, C, Eigen::MatrixXd::Zero(3, 3));
}

Eigen::MatrixXd default_attitude_q() {
  return Eigen::VectorXd((Eigen::VectorXd(6) << 10, 1, 10, 1, 10, 1).finished()).asDiagonal();
}

Eigen::MatrixXd default_attitude_r() {
  return Eigen::Vector3d(10, 10, 100).asDiagonal();
}

RiccatiSolution hover_attitude_lqr(const QuadrotorParameters& p) {
  const StateSpace rot =
      rotational_subsystem(linearize_quadrotor(QuadrotorState::Zero(), hover_input(p), p));
  return lqr(rot, default_attitude_q(), default_attitude_r());
}

QuadrotorState seed_initial_condition() {
  QuadrotorState X = QuadrotorState::Zero();
  for (int i : {kPhi, kTheta, kPsi}) X[i] = 0.5;
  for (int i : {kPhid, kThetad, kPsid}) X[i] = 0.5;
  return X;
}

namespace {

// The closed-loop integration for any gain source: gain(X) returns the 3 x 6 K at X (by value
// or by reference).
template <class Gain>
QuadrotorTrajectory simulate_closed_loop(const QuadrotorState& X0, const Gain& gain,
                                         const QuadrotorParameters& p,
                                         const QuadrotorSimulationOptions& o) {
  if (!(o.t_end > 0.0) || !(o.output_step > 0.0) || o.output_step > o.t_end) {
    throw InvalidArgument(
        "QuadrotorSimulationOptions: need t_end > 0 and 0 < output_step <= t_end");
  }
  const QuadrotorLinearization hover =
      linearize_quadrotor(QuadrotorState::Zero(), hover_input(p), p);
  const QuadrotorInput u_hover = hover_input(p);
  const Eigen::PartialPivLU<Eigen::Matrix4d> mixing(rotor_mixing_matrix(p));
  auto control = [&](const QuadrotorState& X) {
    Eigen::Matrix<double, 6, 1> xr;
    for (int i = 0; i < 6; ++i) xr[i] = X[kRot[i]];
    QuadrotorInput u = u_hover;
    u.tail(3) -= gain(X) * xr;
    if (o.max_omega_squared > 0.0) {
      // Saturate each rotor: solve for Omega^2 without the feasibility check, clamp, map back.
      Eigen::Vector4d o2 = mixing.solve(u);
      o2 = o2.cwiseMax(0.0).cwiseMin(o.max_omega_squared);
      u = rotor_inputs(o2, p);
    }
    return u;
  };
  using State = std::array<double, 12>;
  auto rhs = [&](const State& s, State& ds, double) {
    const QuadrotorState X = Eigen::Map<const QuadrotorState>(s.data());
    const QuadrotorInput u = control(X);
    QuadrotorState f;
    if (o.linear) {
      f = hover.A * X + hover.B * (u - u_hover);
    } else {
      f = quadrotor_dynamics<double>(X, u, p);
    }
    Eigen::Map<QuadrotorState>(ds.data()) = f;
  };
  QuadrotorTrajectory out;
  auto observe = [&](const State& s, double t) {
    const QuadrotorState X = Eigen::Map<const QuadrotorState>(s.data());
    const QuadrotorInput u = control(X);
    const Eigen::Vector4d o2 = mixing.solve(u);
    out.t.push_back(t);
    out.X.push_back(X);
    out.u.push_back(u);
    out.omega.push_back(o2.cwiseMax(0.0).cwiseSqrt());
  };
  namespace ode = boost::numeric::odeint;
  State s;
  Eigen::Map<QuadrotorState>(s.data()) = X0;
  const auto stepper =
      ode::make_dense_output(o.abs_tolerance, o.rel_tolerance, ode::runge_kutta_dopri5<State>());
  const std::size_t n = static_cast<std::size_t>(std::floor(o.t_end / o.output_step + 1e-9));
  std::vector<double> times(n + 1);
  for (std::size_t i = 0; i <= n; ++i) times[i] = o.output_step * static_cast<double>(i);
  ode::integrate_times(stepper, rhs, s, times.begin(), times.end(), o.output_step, observe);
  // Settling: the last sample with an attitude above 1e-3 rad.
  out.settling_time_1mrad = 0.0;
  for (std::size_t i = out.t.size(); i-- > 0;) {
    const QuadrotorState& X = out.X[i];
    if (std::max({std::abs(X[kPhi]), std::abs(X[kTheta]), std::abs(X[kPsi])}) >= 1e-3) {
      out.settling_time_1mrad =
          i + 1 < out.t.size() ? out.t[i + 1] : std::numeric_limits<double>::quiet_NaN();
      break;
    }
  }
  return out;
}

}  // namespace

QuadrotorTrajectory simulate_quadrotor(const QuadrotorState& X0, const Eigen::MatrixXd& K,
                                       const QuadrotorParameters& p,
                                       const QuadrotorSimulationOptions& o) {
  if (K.rows() != 3 || K.cols() != 6) {
    throw InvalidArgument("simulate_quadrotor: K is " + std::to_string(K.rows()) + "x" +
                          std::to_string(K.cols()) + ", expected 3x6 (u2..u4 from x_r)");
  }
  return simulate_closed_loop(
      X0, [&K](const QuadrotorState&) -> const Eigen::MatrixXd& { return K; }, p, o);
}

QuadrotorTrajectory simulate_quadrotor_scheduled(const QuadrotorState& X0,
                                                 const QuadrotorGainFunction& K,
                                                 const QuadrotorParameters& p,
                                                 const QuadrotorSimulationOptions& o) {
  if (!K) throw InvalidArgument("simulate_quadrotor_scheduled: empty gain function");
  auto checked = [&K](const QuadrotorState& X) {
    Eigen::MatrixXd k = K(X);
    if (k.rows() != 3 || k.cols() != 6) {
      std::string msg("simulate_quadrotor_scheduled: K(X) is ");
      msg += std::to_string(k.rows());
      msg += "x";
      msg += std::to_string(k.cols());
      msg += ", expected 3x6 (u2..u4 from x_r)";
      throw InvalidArgument(msg);
    }
    return k;
  };
  return simulate_closed_loop(X0, checked, p, o);
}

}  // namespace keel::models
