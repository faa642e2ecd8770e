#include "models/random_loops.hpp"
#include "synthesis/random_matrix.hpp"

#include <random>
#include <string>

#include "base/error.hpp"
#include "synthesis/closed_loop.hpp"

namespace keel::models {

namespace {

using Eigen::MatrixXd;

// A stable random system: A scaled to spectral radius < 1 and shifted by -1.1 I.
StateSpace random_stable(std::mt19937& rng, Eigen::Index n, double gain) {
  MatrixXd A = standard_normal_matrix(rng, n, n);
  const double rho = A.eigenvalues().cwiseAbs().maxCoeff();
  A = A / (rho + 1e-3) - 1.1 * MatrixXd::Identity(n, n);
  // Draws in sequence (C before B, the order GCC happened to use): the order of evaluation of
  // function arguments is unspecified, and clang drew another loop from the same seed.
  const MatrixXd C = gain * standard_normal_matrix(rng, 1, n);
  const MatrixXd B = standard_normal_matrix(rng, n, 1);
  return StateSpace(A, B, C, MatrixXd::Zero(1, 1));
}

}  // namespace

std::vector<RandomLoop> random_suite_loops(unsigned seed) {
  std::vector<RandomLoop> out;
  for (const int nc : {2, 3, 4, 6, 8, 10, 14, 20}) {
    std::mt19937 rng(seed + static_cast<unsigned>(nc));
    for (int attempt = 0;; ++attempt) {
      if (attempt == 500) {
        throw NumericalError("random suite: no stable loop of order " + std::to_string(nc));
      }
      StateSpace plant = random_stable(rng, nc + 2, 1.0);
      StateSpace controller = random_stable(rng, nc, 0.3);
      const Eigen::VectorXcd ev = form_closed_loop(plant, controller).A_cl().eigenvalues();
      if (ev.real().maxCoeff() > -1e-3) continue;
      out.push_back({"random-" + std::to_string(nc), std::move(plant), std::move(controller)});
      break;
    }
  }
  return out;
}

}  // namespace keel::models
