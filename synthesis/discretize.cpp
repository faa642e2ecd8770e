#include "synthesis/discretize.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <unsupported/Eigen/MatrixFunctions>

#include "base/error.hpp"

namespace keel {

using Eigen::MatrixXd;

StateSpace discretize(const StateSpace& sys, double h, Discretization method,
                      double prewarp_frequency) {
  if (sys.is_discrete()) {
    throw InvalidArgument("discretize: system is already discrete (sample_time " +
                          std::to_string(sys.sample_time()) + ")");
  }
  if (!std::isfinite(h) || h <= 0.0) {
    throw InvalidArgument("discretize: sample time h is " + std::to_string(h) +
                          ", expected a positive number of seconds");
  }
  const double pi = std::acos(-1.0);
  if (!std::isfinite(prewarp_frequency) || prewarp_frequency < 0.0 || prewarp_frequency >= pi / h) {
    throw InvalidArgument("discretize: prewarp_frequency is " + std::to_string(prewarp_frequency) +
                          " rad/s, expected 0 <= w < pi/h = " + std::to_string(pi / h));
  }
  if (method == Discretization::ZeroOrderHold && prewarp_frequency != 0.0) {
    throw InvalidArgument("discretize: prewarp_frequency applies to Tustin only");
  }
  const Eigen::Index n = sys.order(), m = sys.inputs();
  if (method == Discretization::ZeroOrderHold) {
    // [Ad Bd; 0 I] = expm([A B; 0 0] h) (scaling and squaring Pade, Eigen MatrixFunctions).
    MatrixXd M = MatrixXd::Zero(n + m, n + m);
    M.topLeftCorner(n, n) = sys.A() * h;
    M.topRightCorner(n, m) = sys.B() * h;
    const MatrixXd E = M.exp();
    return StateSpace(E.topLeftCorner(n, n), E.topRightCorner(n, m), sys.C(), sys.D(), h);
  }
  // Tustin: s = k (z - 1)/(z + 1). With a = 1/k and M = (I - a A)^-1:
  //   Ad = M (I + a A), Bd = 2 a M B, Cd = C M, Dd = D + a C M B,
  // which gives Cd (zI - Ad)^-1 Bd + Dd = C (sI - A)^-1 B + D exactly.
  const double k =
      prewarp_frequency > 0.0 ? prewarp_frequency / std::tan(prewarp_frequency * h / 2) : 2.0 / h;
  const double a = 1.0 / k;
  const MatrixXd I = MatrixXd::Identity(n, n);
  Eigen::PartialPivLU<MatrixXd> lu(I - a * sys.A());
  if (n > 0 && !(lu.rcond() > 1e3 * std::numeric_limits<double>::epsilon())) {
    throw NumericalError("discretize: I - A/k is singular (a pole at s = k = " + std::to_string(k) +
                         "); Tustin is undefined");
  }
  const MatrixXd Minv = n > 0 ? lu.inverse() : MatrixXd(0, 0);
  const MatrixXd MB = Minv * sys.B();
  return StateSpace(Minv * (I + a * sys.A()), 2.0 * a * MB, sys.C() * Minv,
                    sys.D() + a * sys.C() * MB, h);
}

DeltaRealization to_delta_form(const StateSpace& discrete) {
  if (!discrete.is_discrete()) {
    throw InvalidArgument("to_delta_form: system is continuous; discretize it first");
  }
  const double h = discrete.sample_time();
  const Eigen::Index n = discrete.order();
  return {(discrete.A() - MatrixXd::Identity(n, n)) / h, discrete.B() / h, discrete.C(),
          discrete.D(), h};
}

StateSpace from_delta_form(const DeltaRealization& d) {
  if (!std::isfinite(d.sample_time) || d.sample_time <= 0.0) {
    throw InvalidArgument("from_delta_form: sample_time is " + std::to_string(d.sample_time) +
                          ", expected a positive number of seconds");
  }
  const Eigen::Index n = d.A.rows();
  if (d.A.cols() != n) {
    throw InvalidArgument("from_delta_form: A is " + std::to_string(d.A.rows()) + "x" +
                          std::to_string(d.A.cols()) + ", expected a square matrix");
  }
  return StateSpace(MatrixXd::Identity(n, n) + d.sample_time * d.A, d.sample_time * d.B, d.C, d.D,
                    d.sample_time);
}

}  // namespace keel
