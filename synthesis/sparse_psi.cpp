// partial_psi_total (synthesis/sparse_loop.hpp): Psi_total over the eigenvalues nearest the
// stability boundary of a sparse loop, eigenvectors by inverse iteration through KLU
// (synthesis/sparse_lu.hpp).
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "synthesis/error.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/sparse_lu.hpp"

namespace keel {

namespace {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using SparseMatrixC = Eigen::SparseMatrix<cd, Eigen::ColMajor, int>;

// A unit eigenvector of M for the eigenvalue near sigma: two steps of inverse iteration from a
// fixed start, (sigma I - M)^-1 (the sign drops out in the normalization). NumericalError if
// sigma I - M is singular to KLU.
VectorXcd inverse_iteration(ShiftedSparseLu& lu, cd sigma) {
  if (!lu.factor(sigma)) {
    throw NumericalError("partial_psi_total: A - sigma I is singular at sigma = " +
                         std::to_string(sigma.real()) + " + " + std::to_string(sigma.imag()) + "i");
  }
  VectorXcd x(lu.rows());
  for (Index i = 0; i < x.size(); ++i)
    x[i] = cd(1.0 + 0.1 * std::sin(1.0 + i), 0.3 * std::cos(2.0 * i));
  for (int step = 0; step < 2; ++step) {
    x = lu.solve(x).col(0);
    x /= x.norm();
  }
  return x;
}

}  // namespace

SparsePsi partial_psi_total(const SparseClosedLoop& loop, const FragilityOptions& o,
                            const SparseSpectrumOptions& so) {
  if (o.eigenvalue_weighting == EigenvalueWeighting::User) {
    throw InvalidArgument(
        "partial_psi_total: user eigenvalue weights are not supported (the set of eigenvalues "
        "is not known in advance)");
  }
  const SparseSpectrum sp = sparse_boundary_spectrum(loop.A_cl, loop.sample_time, so);
  SparsePsi out;
  out.method = sp.method;
  // The set closed under conjugation, one member of each pair (the other has the same term).
  std::vector<cd> reps;
  std::vector<int> mult;
  auto same = [](cd a, cd b) { return std::abs(a - b) <= 1e-8 * std::max(1.0, std::abs(a)); };
  for (Index k = 0; k < sp.eigenvalues.size(); ++k) {
    cd l = sp.eigenvalues[k];
    const bool real = std::abs(l.imag()) <= 1e-12 * std::max(1.0, std::abs(l));
    if (real) l = cd(l.real(), 0.0);
    if (l.imag() < 0.0) l = std::conj(l);
    bool seen = false;
    for (const cd& r : reps) seen = seen || same(r, l);
    if (seen) continue;
    reps.push_back(l);
    mult.push_back(real ? 1 : 2);
  }
  const Index np = loop.plant_order, nc = loop.controller_order;
  const SparseMatrixC A = loop.A_cl.cast<cd>();
  const SparseMatrixC At = SparseMatrixC(A.transpose());
  const SparseMatrixC Bt = SparseMatrixD(loop.plant.B().transpose()).cast<cd>();
  const SparseMatrixC Cp = loop.plant.C().cast<cd>();
  const double anorm = sp.modulus_bound;  // ||A_cl||_1
  // One symbolic analysis each for A_cl and A_cl^T; a numeric factorization per eigenvalue.
  ShiftedSparseLu lu_A(loop.A_cl), lu_At(SparseMatrixD(loop.A_cl.transpose()));
  // Every eigenvalue of the set, in order (pairs as lambda, conj(lambda)), for the weights.
  std::vector<cd> all;
  for (std::size_t i = 0; i < reps.size(); ++i) {
    all.push_back(reps[i]);
    if (mult[i] == 2) all.push_back(std::conj(reps[i]));
  }
  out.eigenvalues = Eigen::Map<const VectorXcd>(all.data(), static_cast<Index>(all.size()));
  out.terms = Eigen::VectorXd::Zero(out.eigenvalues.size());
  const Eigen::VectorXd w = eigenvalue_weights(out.eigenvalues, loop.sample_time, o);
  MatrixXd G = parameter_weights(loop.X, o.parameter_weighting);
  if (o.perturbation == Perturbation::Multiplicative) G = G.cwiseProduct(loop.X.cwiseAbs2());
  const bool distance = o.sensitivity_of == SensitivityOf::StabilityDistance;
  Index slot = 0;
  for (std::size_t i = 0; i < reps.size(); ++i) {
    const cd l = reps[i];
    const cd sigma = l + 1e-9 * std::max(1.0, std::abs(l));
    const VectorXcd x = inverse_iteration(lu_A, sigma);
    // Left: y^H A = l y^H <=> A^T conj(y) = l conj(y); z = conj(y) is a right eigenvector of A^T.
    const VectorXcd z = inverse_iteration(lu_At, sigma);
    out.max_residual = std::max({out.max_residual, (A * x - l * x).norm() / std::max(anorm, 1e-300),
                                 (At * z - l * z).norm() / std::max(anorm, 1e-300)});
    const cd yx = z.transpose() * x;  // y^H x with y = conj(z)
    if (!(std::abs(yx) > 1e-14)) out.well_defined = false;
    // d lambda / dX = a b^T / (y^H x), a = M1^T conj(y) = [B_p^T z_p; z_c], b = M2 x.
    VectorXcd a(loop.X.rows()), b(loop.X.cols());
    a.head(a.size() - nc) = Bt * z.head(np);
    a.tail(nc) = z.tail(nc);
    b.head(b.size() - nc) = Cp * x.head(np);
    b.tail(nc) = x.tail(nc);
    Eigen::MatrixXcd D = a * b.transpose() / yx;
    if (distance && loop.sample_time > 0.0) {
      if (std::abs(l) == 0.0) {
        throw InvalidArgument("psi: |lambda| is not differentiable at a closed-loop eigenvalue 0");
      }
      D *= std::conj(l) / std::abs(l);
    }
    const MatrixXd D2 = distance ? MatrixXd(D.real().cwiseAbs2()) : MatrixXd(D.cwiseAbs2());
    const double base = D2.cwiseProduct(G).sum();
    for (int c = 0; c < mult[i]; ++c, ++slot) out.terms[slot] = w[slot] * base;
  }
  if (out.max_residual > 1e-8) out.well_defined = false;
  out.psi = out.well_defined ? out.terms.sum() : std::numeric_limits<double>::infinity();
  return out;
}

}  // namespace keel
