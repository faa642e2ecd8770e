// Loops shared by the tests: random plant/controller pairs with stable closed loops (the
// fragility tests) and the UH-60 controller in companion form.
#pragma once

#include <random>
#include <stdexcept>

#include "models/uh60.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "test_util.hpp"

namespace keel::test {

/// The UH-60 pitch-hold controller (models::uh60_pitch_controller) as its controllable companion
/// realization: the transfer-function form the seed starts from.
inline StateSpace uh60_companion_controller() {
  return controllable_companion(models::uh60_pitch_controller());
}

/// Every closed-loop eigenvalue at least `margin` inside the stability region.
inline bool stable_with_margin(const ClosedLoop& cl, double margin = 1e-3) {
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(cl.A_cl()).eigenvalues();
  for (Eigen::Index k = 0; k < ev.size(); ++k) {
    const double d = cl.sample_time > 0 ? 1.0 - std::abs(ev[k]) : -ev[k].real();
    if (d < margin) return false;
  }
  return true;
}

struct PlantController {
  StateSpace plant, controller;
};

/// A random stable plant (np states, m inputs, p outputs) and a random stable controller
/// (nc states, gain scaled by 0.3) whose closed loop is stable with margin 1e-3; discrete when
/// h > 0 (plant by ZOH, controller by Tustin). Deterministic given rng.
inline PlantController random_stable_pair(std::mt19937& rng, Eigen::Index np, Eigen::Index m,
                                          Eigen::Index p, Eigen::Index nc, double h) {
  for (int attempt = 0; attempt < 200; ++attempt) {
    StateSpace plant = random_system(rng, np, m, p, true, false);
    const StateSpace c0 = random_system(rng, nc, p, m, true, true);
    StateSpace ctrl(c0.A(), 0.3 * c0.B(), 0.3 * c0.C(), 0.3 * c0.D());
    if (h > 0) {
      plant = discretize(plant, h);
      ctrl = discretize(ctrl, h, Discretization::Tustin);
    }
    if (stable_with_margin(form_closed_loop(plant, ctrl))) return {plant, ctrl};
  }
  throw std::runtime_error("random_stable_pair: no stable closed loop in 200 attempts");
}

}  // namespace keel::test
