#include "models/large_plants.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "base/error.hpp"

namespace keel::models {

namespace {

using Eigen::Index;
using Triplets = std::vector<Eigen::Triplet<double, int>>;

SparseMatrixD unit_column(Index n, Index i) {
  SparseMatrixD b(n, 1);
  b.insert(i, 0) = 1.0;
  b.makeCompressed();
  return b;
}

}  // namespace

SparseStateSpace mass_spring_chain(Index n, const ChainParameters& p) {
  if (n < 4 || n % 2 != 0) {
    throw InvalidArgument("mass_spring_chain: states = " + std::to_string(n) +
                          ", expected an even number >= 4 (positions and velocities)");
  }
  if (!(p.mass > 0.0) || !(p.stiffness > 0.0) || !(p.alpha >= 0.0) || !(p.beta >= 0.0) ||
      !(p.alpha + p.beta > 0.0)) {
    throw InvalidArgument(
        "mass_spring_chain: mass and stiffness must be > 0, alpha and beta >= 0, not both 0");
  }
  const int k = static_cast<int>(n / 2);
  Triplets t;
  t.reserve(static_cast<std::size_t>(7 * k));
  const double km = p.stiffness / p.mass;
  // -M^-1 K and -M^-1 C = -alpha I - beta M^-1 K share the tridiagonal pattern.
  for (int i = 0; i < k; ++i) {
    t.emplace_back(i, k + i, 1.0);  // q' = v
    const double diag = (i == k - 1 ? 1.0 : 2.0) * km;
    t.emplace_back(k + i, i, -diag);
    t.emplace_back(k + i, k + i, -p.alpha - p.beta * diag);
    if (i > 0) {
      t.emplace_back(k + i, i - 1, km);
      t.emplace_back(k + i, k + i - 1, p.beta * km);
    }
    if (i + 1 < k) {
      t.emplace_back(k + i, i + 1, km);
      t.emplace_back(k + i, k + i + 1, p.beta * km);
    }
  }
  SparseMatrixD A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  SparseMatrixD B = unit_column(n, n - 1);
  B.coeffRef(n - 1, 0) = 1.0 / p.mass;
  SparseMatrixD C = SparseMatrixD(unit_column(n, n - 1).transpose());
  return SparseStateSpace(std::move(A), std::move(B), std::move(C), Eigen::MatrixXd::Zero(1, 1));
}

SparseStateSpace heat_rod(Index n, double kappa) {
  if (n < 3) {
    throw InvalidArgument("heat_rod: states = " + std::to_string(n) + ", expected >= 3");
  }
  if (!(kappa > 0.0)) throw InvalidArgument("heat_rod: kappa must be > 0");
  const double dx = 1.0 / static_cast<double>(n + 1), c = kappa / (dx * dx);
  Triplets t;
  t.reserve(static_cast<std::size_t>(3 * n));
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, -2.0 * c);
    if (i > 0) t.emplace_back(i, i - 1, c);
    if (i + 1 < n) t.emplace_back(i, i + 1, c);
  }
  SparseMatrixD A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  // The node nearest x = 0.3: x_i = (i + 1) dx.
  const Index j = std::min<Index>(n - 1, std::max<Index>(0, std::lround(0.3 / dx) - 1));
  SparseMatrixD B = unit_column(n, j);
  SparseMatrixD C = SparseMatrixD(B.transpose());
  return SparseStateSpace(std::move(A), std::move(B), std::move(C), Eigen::MatrixXd::Zero(1, 1));
}

StateSpace passive_lowpass_controller(int order, double gain, double tau_min, double tau_max) {
  if (order < 1) {
    throw InvalidArgument("passive_lowpass_controller: order = " + std::to_string(order) +
                          ", expected >= 1");
  }
  if (!(gain > 0.0) || !(tau_min > 0.0) || !(tau_max >= tau_min) || !std::isfinite(tau_max)) {
    throw InvalidArgument(
        "passive_lowpass_controller: expected gain > 0 and 0 < tau_min <= tau_max < inf");
  }
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(order, order), B = Eigen::MatrixXd::Ones(order, 1),
                  C(1, order);
  for (int i = 0; i < order; ++i) {
    const double f = order == 1 ? 0.0 : static_cast<double>(i) / (order - 1);
    const double tau = tau_min * std::pow(tau_max / tau_min, f);
    A(i, i) = -1.0 / tau;
    C(0, i) = -gain / (order * tau);
  }
  return StateSpace(A, B, C, Eigen::MatrixXd::Zero(1, 1));
}

std::vector<LargeLoop> large_suite_loops(const std::vector<Index>& sizes, int controller_order) {
  std::vector<LargeLoop> out;
  for (Index n : sizes) {
    const Index even = n % 2 == 0 ? n : n + 1;
    out.push_back({"chain-" + std::to_string(even), "chain", mass_spring_chain(even),
                   passive_lowpass_controller(controller_order, 0.5, 0.5, 5.0)});
  }
  for (Index n : sizes) {
    out.push_back({"heat-" + std::to_string(n), "heat", heat_rod(n),
                   passive_lowpass_controller(controller_order, 1.0, 0.01, 1.0)});
  }
  return out;
}

}  // namespace keel::models
