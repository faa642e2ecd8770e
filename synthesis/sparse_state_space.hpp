// Sparse state-space plants for large models (docs/large-plants.md):
// x' = A x + B u, y = C x + D u with A, B, C stored as Eigen sparse matrices (column-major, int
// indices), continuous (sample_time 0) or discrete (sample time h > 0 in seconds). Used for
// plants of thousands of states with a small dense controller (synthesis/sparse_loop.hpp).
#pragma once

#include <Eigen/SparseCore>
#include "synthesis/eigen.hpp"

#include "synthesis/state_space.hpp"

namespace keel {

using SparseMatrixD = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// A validated sparse state-space model. Invariants (InvalidArgument otherwise, naming the field):
/// A is n x n, B is n x m, C is p x n, D (dense) is p x m, every stored entry finite, sample_time
/// finite and >= 0. The matrices are kept compressed; explicit zeros are dropped.
class SparseStateSpace {
 public:
  SparseStateSpace(SparseMatrixD A, SparseMatrixD B, SparseMatrixD C, Eigen::MatrixXd D,
                   double sample_time = 0.0);
  /// The same model with sparse copies of A, B, C (exact zeros dropped).
  static SparseStateSpace from_dense(const StateSpace& sys);

  const SparseMatrixD& A() const { return A_; }
  const SparseMatrixD& B() const { return B_; }
  const SparseMatrixD& C() const { return C_; }
  const Eigen::MatrixXd& D() const { return D_; }
  double sample_time() const { return sample_time_; }  ///< s; 0 for continuous time
  bool is_discrete() const { return sample_time_ > 0.0; }
  Eigen::Index order() const { return A_.rows(); }    ///< n
  Eigen::Index inputs() const { return B_.cols(); }   ///< m
  Eigen::Index outputs() const { return C_.rows(); }  ///< p
  /// Stored entries of A, B and C.
  Eigen::Index nonzeros() const { return A_.nonZeros() + B_.nonZeros() + C_.nonZeros(); }
  /// The dense model (n^2 doubles for A: only for moderate n).
  StateSpace to_dense() const;

 private:
  SparseMatrixD A_, B_, C_;
  Eigen::MatrixXd D_;
  double sample_time_;
};

}  // namespace keel
