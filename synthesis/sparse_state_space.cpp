#include "synthesis/sparse_state_space.hpp"

#include <cmath>
#include <string>
#include <utility>

#include "base/error.hpp"

namespace keel {

namespace {

std::string shape(Eigen::Index r, Eigen::Index c) {
  return std::to_string(r) + "x" + std::to_string(c);
}

void require_finite(const SparseMatrixD& M, const char* name) {
  for (int j = 0; j < M.outerSize(); ++j) {
    for (SparseMatrixD::InnerIterator it(M, j); it; ++it) {
      if (!std::isfinite(it.value())) {
        throw InvalidArgument(std::string("SparseStateSpace: ") + name + "(" +
                              std::to_string(it.row()) + "," + std::to_string(it.col()) +
                              ") is not finite");
      }
    }
  }
}

SparseMatrixD compressed(SparseMatrixD M) {
  M.prune(0.0, 0.0);  // drops exact zeros only (|x| <= 0)
  M.makeCompressed();
  return M;
}

}  // namespace

SparseStateSpace::SparseStateSpace(SparseMatrixD A, SparseMatrixD B, SparseMatrixD C,
                                   Eigen::MatrixXd D, double sample_time)
    : A_(std::move(A)),
      B_(std::move(B)),
      C_(std::move(C)),
      D_(std::move(D)),
      sample_time_(sample_time) {
  const Eigen::Index n = A_.rows();
  if (A_.cols() != n) {
    throw InvalidArgument("SparseStateSpace: A is " + shape(A_.rows(), A_.cols()) +
                          ", expected a square matrix");
  }
  if (B_.rows() != n) {
    throw InvalidArgument("SparseStateSpace: B is " + shape(B_.rows(), B_.cols()) + ", expected " +
                          std::to_string(n) + " rows (the order of A)");
  }
  if (C_.cols() != n) {
    throw InvalidArgument("SparseStateSpace: C is " + shape(C_.rows(), C_.cols()) + ", expected " +
                          std::to_string(n) + " columns (the order of A)");
  }
  if (D_.rows() != C_.rows() || D_.cols() != B_.cols()) {
    throw InvalidArgument("SparseStateSpace: D is " + shape(D_.rows(), D_.cols()) + ", expected " +
                          shape(C_.rows(), B_.cols()) + " (rows of C x columns of B)");
  }
  require_finite(A_, "A");
  require_finite(B_, "B");
  require_finite(C_, "C");
  if (!D_.allFinite()) throw InvalidArgument("SparseStateSpace: D has a non-finite entry");
  if (!std::isfinite(sample_time_) || sample_time_ < 0.0) {
    throw InvalidArgument("SparseStateSpace: sample_time is " + std::to_string(sample_time_) +
                          ", expected 0 (continuous) or a positive period in seconds");
  }
  A_ = compressed(std::move(A_));
  B_ = compressed(std::move(B_));
  C_ = compressed(std::move(C_));
}

SparseStateSpace SparseStateSpace::from_dense(const StateSpace& sys) {
  return SparseStateSpace(sys.A().sparseView(), sys.B().sparseView(), sys.C().sparseView(), sys.D(),
                          sys.sample_time());
}

StateSpace SparseStateSpace::to_dense() const {
  return StateSpace(Eigen::MatrixXd(A_), Eigen::MatrixXd(B_), Eigen::MatrixXd(C_), D_,
                    sample_time_);
}

}  // namespace keel
