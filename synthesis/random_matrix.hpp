// Seeded random matrices for the generated problems (random benchmark loops, multi-start
// transforms, the SLICOT comparison's equations).
#pragma once

#include <random>

#include <Eigen/Core>

namespace keel {

/// A rows x cols matrix of independent standard normal entries drawn from rng, column by column
/// (the same rng gives the same matrix).
inline Eigen::MatrixXd standard_normal_matrix(std::mt19937& rng, Eigen::Index rows,
                                              Eigen::Index cols) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd M(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) M(i, j) = normal(rng);
  return M;
}

}  // namespace keel
