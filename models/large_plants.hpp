// Scalable sparse test plants with a low-order passive controller (docs/large-plants.md):
// the `large` suite. Every loop is stable for every size by the passivity theorem: the plant is
// collocated (sensor = actuator transpose), so its transfer function from force to velocity
// (chain) or from heat input to temperature (rod) is positive real, and the controller fed back
// with a minus sign is strictly positive real.
#pragma once

#include <string>
#include <vector>

#include "synthesis/sparse_state_space.hpp"
#include "synthesis/state_space.hpp"

namespace keel::models {

/// A chain of n/2 equal masses joined by springs and dampers, the first tied to a wall, the last
/// free. States [q; v] (positions, m, then velocities, m/s), n = 2 x masses, continuous time.
/// M = mass I, K = stiffness tridiag(-1, 2, -1) with K(last, last) = stiffness (free end),
/// Rayleigh damping C = alpha M + beta K. Input: a force (N) on the free mass; output: its
/// velocity (m/s). A has 3 n + O(1) stored entries. InvalidArgument for odd or too small n
/// (< 4) or non-positive parameters (alpha, beta >= 0, not both 0).
struct ChainParameters {
  double mass = 1.0;       ///< kg
  double stiffness = 1.0;  ///< N/m
  double alpha = 0.02;     ///< 1/s, mass-proportional damping
  double beta = 0.02;      ///< s, stiffness-proportional damping
};
SparseStateSpace mass_spring_chain(Eigen::Index states, const ChainParameters& p = {});

/// The 1-D heat equation T_t = kappa T_xx on (0, 1) m with T = 0 at both ends, central
/// differences on n interior nodes (dx = 1/(n + 1)): A = kappa/dx^2 tridiag(1, -2, 1). Input: a
/// heat source (K/s) at the node nearest x = 0.3; output: the temperature there (K).
/// InvalidArgument for n < 3 or kappa <= 0.
SparseStateSpace heat_rod(Eigen::Index states, double kappa = 1.0);

/// The controller u = -K(s) y with K(s) = sum_i g / (order (tau_i s + 1)), tau_i log-spaced in
/// [tau_min, tau_max] (s): strictly positive real for g > 0. Modal (diagonal) realization:
/// A_c = diag(-1/tau_i), B_c = 1, C_c = -g / (order tau_i), D_c = 0. order >= 1 (InvalidArgument
/// otherwise).
StateSpace passive_lowpass_controller(int order, double gain, double tau_min, double tau_max);

/// One loop of the suite.
struct LargeLoop {
  std::string name;    ///< e.g. "chain-1000", "heat-10000"
  std::string family;  ///< "chain" or "heat"
  SparseStateSpace plant;
  StateSpace controller;
};

/// The chain and the heat rod at each size in `sizes` (plant states), each with a
/// passive_lowpass_controller of order controller_order (chain: g = 0.5, tau in [0.5, 5] s; heat:
/// g = 1, tau in [0.01, 1] s). Default sizes 10^2, 10^3, 10^4.
std::vector<LargeLoop> large_suite_loops(const std::vector<Eigen::Index>& sizes = {100, 1000,
                                                                                   10000},
                                         int controller_order = 3);

}  // namespace keel::models
