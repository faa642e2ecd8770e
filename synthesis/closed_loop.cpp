#include "synthesis/closed_loop.hpp"

#include <string>

#include "base/error.hpp"

namespace keel {

using Eigen::MatrixXd;

MatrixXd ClosedLoop::A_cl() const {
  return M0 + M1 * X * M2;
}

MatrixXd ClosedLoop::A_cl(const Eigen::Ref<const MatrixXd>& X_other) const {
  if (X_other.rows() != X.rows() || X_other.cols() != X.cols()) {
    throw InvalidArgument("ClosedLoop::A_cl: X is " + std::to_string(X_other.rows()) + "x" +
                          std::to_string(X_other.cols()) + ", expected " +
                          std::to_string(X.rows()) + "x" + std::to_string(X.cols()));
  }
  return M0 + M1 * X_other * M2;
}

MatrixXd controller_matrix(const StateSpace& c) {
  const Eigen::Index nc = c.order(), p = c.inputs(), m = c.outputs();
  MatrixXd X(m + nc, p + nc);
  X << c.D(), c.C(), c.B(), c.A();
  return X;
}

ClosedLoop form_closed_loop(const StateSpace& plant, const StateSpace& controller) {
  if (!plant.D().isZero(0.0)) {
    throw InvalidArgument(
        "the closed loop needs a strictly proper plant, but the plant's D is not zero");
  }
  if (controller.inputs() != plant.outputs()) {
    throw InvalidArgument("the controller has " + std::to_string(controller.inputs()) +
                          " inputs, expected " + std::to_string(plant.outputs()) +
                          " (one per plant output)");
  }
  if (controller.outputs() != plant.inputs()) {
    throw InvalidArgument("the controller has " + std::to_string(controller.outputs()) +
                          " outputs, expected " + std::to_string(plant.inputs()) +
                          " (one per plant input)");
  }
  if (controller.sample_time() != plant.sample_time()) {
    throw InvalidArgument(
        "the controller's sample time " + std::to_string(controller.sample_time()) +
        " s differs from the plant's " + std::to_string(plant.sample_time()) + " s");
  }
  const Eigen::Index np = plant.order(), nc = controller.order();
  const Eigen::Index m = plant.inputs(), p = plant.outputs();
  ClosedLoop cl;
  cl.plant_order = np;
  cl.controller_order = nc;
  cl.sample_time = plant.sample_time();
  cl.M0 = MatrixXd::Zero(np + nc, np + nc);
  cl.M0.topLeftCorner(np, np) = plant.A();
  cl.M1 = MatrixXd::Zero(np + nc, m + nc);
  cl.M1.topLeftCorner(np, m) = plant.B();
  cl.M1.bottomRightCorner(nc, nc).setIdentity();
  cl.M2 = MatrixXd::Zero(p + nc, np + nc);
  cl.M2.topLeftCorner(p, np) = plant.C();
  cl.M2.bottomRightCorner(nc, nc).setIdentity();
  cl.X = controller_matrix(controller);
  return cl;
}

}  // namespace keel
