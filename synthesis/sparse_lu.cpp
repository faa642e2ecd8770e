#include "synthesis/sparse_lu.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/KLUSupport>

#include "base/error.hpp"

namespace keel {

namespace {

using cd = std::complex<double>;
using SparseMatrixC = Eigen::SparseMatrix<cd, Eigen::ColMajor, int>;

// -M + 0 I as a complex compressed matrix with the whole diagonal in its pattern.
SparseMatrixC negated_with_diagonal(const SparseMatrixD& M) {
  std::vector<Eigen::Triplet<double, int>> t;
  t.reserve(static_cast<std::size_t>(M.nonZeros() + M.rows()));
  for (int j = 0; j < M.outerSize(); ++j) {
    for (SparseMatrixD::InnerIterator it(M, j); it; ++it) {
      t.emplace_back(static_cast<int>(it.row()), static_cast<int>(it.col()), -it.value());
    }
  }
  for (int i = 0; i < M.rows(); ++i) t.emplace_back(i, i, 0.0);
  SparseMatrixD R(M.rows(), M.cols());
  R.setFromTriplets(t.begin(), t.end());  // sums duplicates, keeps the explicit zeros
  R.makeCompressed();
  SparseMatrixC C = R.cast<cd>();
  C.makeCompressed();
  return C;
}

// Positions of the diagonal entries in a compressed column-major matrix whose pattern contains
// the whole diagonal.
std::vector<int> diagonal_positions(const SparseMatrixC& M) {
  std::vector<int> pos(static_cast<std::size_t>(M.cols()));
  for (int j = 0; j < M.cols(); ++j) {
    const int* begin = M.innerIndexPtr() + M.outerIndexPtr()[j];
    const int* end = M.innerIndexPtr() + M.outerIndexPtr()[j + 1];
    const int* it = std::lower_bound(begin, end, j);
    if (it == end || *it != j) throw NumericalError("sparse LU: diagonal missing in pattern");
    pos[static_cast<std::size_t>(j)] = static_cast<int>(it - M.innerIndexPtr());
  }
  return pos;
}

}  // namespace

struct ShiftedSparseLu::Impl {
  SparseMatrixC base, work;  // -M, and sI - M
  std::vector<int> diag;
  Eigen::KLU<SparseMatrixC> lu;
};

ShiftedSparseLu::ShiftedSparseLu(const SparseMatrixD& M) : impl_(std::make_unique<Impl>()) {
  if (M.rows() != M.cols()) throw InvalidArgument("ShiftedSparseLu: M is not square");
  impl_->base = negated_with_diagonal(M);
  impl_->work = impl_->base;
  impl_->diag = diagonal_positions(impl_->work);
  if (impl_->work.rows() > 0) impl_->lu.analyzePattern(impl_->work);
}

ShiftedSparseLu::~ShiftedSparseLu() = default;
ShiftedSparseLu::ShiftedSparseLu(ShiftedSparseLu&&) noexcept = default;
ShiftedSparseLu& ShiftedSparseLu::operator=(ShiftedSparseLu&&) noexcept = default;

Eigen::Index ShiftedSparseLu::rows() const {
  return impl_->work.rows();
}

bool ShiftedSparseLu::factor(cd s) {
  Impl& d = *impl_;
  std::copy(d.base.valuePtr(), d.base.valuePtr() + d.base.nonZeros(), d.work.valuePtr());
  for (int p : d.diag) d.work.valuePtr()[p] += s;
  if (d.work.rows() == 0) return true;
  d.lu.factorize(d.work);
  return d.lu.info() == Eigen::Success;
}

Eigen::MatrixXcd ShiftedSparseLu::solve(const Eigen::MatrixXcd& rhs) const {
  if (impl_->work.rows() == 0) return Eigen::MatrixXcd(0, rhs.cols());
  Eigen::MatrixXcd x = impl_->lu.solve(rhs);
  if (!x.allFinite()) throw NumericalError("sparse LU: KLU solve gave non-finite values");
  return x;
}

double one_norm(const SparseMatrixD& M) {
  double norm = 0.0;
  for (int j = 0; j < M.outerSize(); ++j) {
    double col = 0.0;
    for (SparseMatrixD::InnerIterator it(M, j); it; ++it) col += std::abs(it.value());
    norm = std::max(norm, col);
  }
  return norm;
}

Eigen::VectorXcd inverse_iteration(ShiftedSparseLu& lu, std::complex<double> sigma, int steps) {
  if (!lu.factor(sigma)) {
    throw NumericalError("inverse iteration: A - sigma I is singular at sigma = " +
                         std::to_string(sigma.real()) + " + " + std::to_string(sigma.imag()) + "i");
  }
  Eigen::VectorXcd x(lu.rows());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double t = static_cast<double>(i);
    x[i] = std::complex<double>(1.0 + 0.1 * std::sin(1.0 + t), 0.3 * std::cos(2.0 * t));
  }
  for (int step = 0; step < steps; ++step) {
    x = lu.solve(x).col(0);
    x /= x.norm();
  }
  return x;
}

}  // namespace keel
