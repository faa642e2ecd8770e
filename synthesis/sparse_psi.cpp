// partial_psi_total (synthesis/sparse_loop.hpp): Psi_total over the eigenvalues nearest the
// stability boundary of a sparse loop, eigenvectors by inverse iteration through KLU
// (synthesis/sparse_lu.hpp).
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/sparse_lu.hpp"

namespace keel {

namespace {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using SparseMatrixC = Eigen::SparseMatrix<cd, Eigen::ColMajor, int>;

}  // namespace

PartialEigenSensitivities partial_eigen_sensitivities(const SparseClosedLoop& loop,
                                                      const SparseSpectrum& sp,
                                                      const FragilityOptions& o) {
  PartialEigenSensitivities out;
  out.method = sp.method;
  EigenSensitivities& s = out.sensitivities;
  // The set closed under conjugation, one member of each pair (the other is its conjugate).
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
  const Index rows_a = loop.X.rows(), rows_b = loop.X.cols();
  const SparseMatrixC A = loop.A_cl.cast<cd>();
  const SparseMatrixC At = SparseMatrixC(A.transpose());
  const SparseMatrixC Bt = SparseMatrixD(loop.plant.B().transpose()).cast<cd>();
  const SparseMatrixC Cp = loop.plant.C().cast<cd>();
  const double anorm = sp.modulus_bound;  // ||A_cl||_1
  // One symbolic analysis each for A_cl and A_cl^T; a numeric factorization per eigenvalue.
  ShiftedSparseLu lu_A(loop.A_cl), lu_At(SparseMatrixD(loop.A_cl.transpose()));
  Index total = 0;
  for (int k : mult) total += k;
  s.eigenvalues.resize(total);
  s.a.resize(rows_a, total);
  s.b.resize(rows_b, total);
  Eigen::VectorXd kappa(total);
  bool pairs_ok = true;
  Index slot = 0;
  for (std::size_t i = 0; i < reps.size(); ++i) {
    const cd l = reps[i];
    const cd sigma = l + 1e-9 * std::max(1.0, std::abs(l));
    const VectorXcd x = inverse_iteration(lu_A, sigma);
    // Left: y^H A = l y^H <=> A^T conj(y) = l conj(y); z = conj(y) is a right eigenvector of A^T.
    const VectorXcd z = inverse_iteration(lu_At, sigma);
    out.max_residual = std::max({out.max_residual, (A * x - l * x).norm() / std::max(anorm, 1e-300),
                                 (At * z - l * z).norm() / std::max(anorm, 1e-300)});
    const cd yx = z.transpose() * x;  // y^H x with y = conj(z); x and z have unit norm
    if (!(std::abs(yx) > 1e-14)) pairs_ok = false;
    // With y scaled to y^H x = 1: a = M1^T conj(y) = [B_p^T z_p; z_c] / (y^H x), b = M2 x.
    VectorXcd a(rows_a), b(rows_b);
    a.head(rows_a - nc) = Bt * z.head(np);
    a.tail(nc) = z.tail(nc);
    a /= yx;
    b.head(rows_b - nc) = Cp * x.head(np);
    b.tail(nc) = x.tail(nc);
    for (int c = 0; c < mult[i]; ++c, ++slot) {
      s.eigenvalues[slot] = c == 0 ? l : std::conj(l);
      s.a.col(slot) = c == 0 ? a : VectorXcd(a.conjugate());
      s.b.col(slot) = c == 0 ? b : VectorXcd(b.conjugate());
      kappa[slot] = 1.0 / std::abs(yx);
    }
  }
  // Conditioning over the eigenvalues found: kappa_k = ||y_k|| ||x_k|| / |y_k^H x_k| and the
  // first-order eigenvector error bound of closed_loop_eigen_sensitivity with the sum over the
  // found eigenvalues only (the others are not known).
  s.eigenvector_condition = total > 0 ? kappa.maxCoeff() : 1.0;
  const double error = eigenvector_error_bound(
      s.eigenvalues, kappa, std::numeric_limits<double>::epsilon() * loop.A_cl.norm());
  s.eigenvector_error = error;
  s.well_defined = pairs_ok && out.max_residual <= 1e-8 &&
                   s.eigenvector_condition <= o.max_eigenvector_condition &&
                   !(error > o.max_eigenvector_error);
  return out;
}

double max_eigenvalue_residual(const SparseMatrixD& A_real, const VectorXcd& eigenvalues) {
  if (eigenvalues.size() == 0) return 0.0;
  const SparseMatrixC A = A_real.cast<cd>();
  const double anorm = one_norm(A_real);
  ShiftedSparseLu lu(A_real);
  double worst = 0.0;
  for (Index k = 0; k < eigenvalues.size(); ++k) {
    const cd l = eigenvalues[k];
    const cd sigma = l + 1e-9 * std::max(1.0, std::abs(l));
    const VectorXcd x = inverse_iteration(lu, sigma);
    worst = std::max(worst, (A * x - l * x).norm() / std::max(anorm, 1e-300));
  }
  return worst;
}

PartialEigenSensitivities partial_eigen_sensitivities(const SparseClosedLoop& loop,
                                                      const FragilityOptions& options,
                                                      const SparseSpectrumOptions& spectrum) {
  return partial_eigen_sensitivities(
      loop, sparse_boundary_spectrum(loop.A_cl, loop.sample_time, spectrum), options);
}

SparsePsi partial_psi_total(const SparseClosedLoop& loop, const FragilityOptions& o,
                            const SparseSpectrumOptions& so) {
  if (o.eigenvalue_weighting == EigenvalueWeighting::User) {
    throw InvalidArgument(
        "partial_psi_total: user eigenvalue weights are not supported (the set of eigenvalues "
        "is not known in advance)");
  }
  const PartialEigenSensitivities p = partial_eigen_sensitivities(loop, o, so);
  SparsePsi out;
  out.method = p.method;
  out.eigenvalues = p.sensitivities.eigenvalues;
  out.max_residual = p.max_residual;
  out.well_defined = p.sensitivities.well_defined;
  if (!out.well_defined) {
    out.terms =
        Eigen::VectorXd::Constant(out.eigenvalues.size(), std::numeric_limits<double>::quiet_NaN());
    out.psi = std::numeric_limits<double>::infinity();
    return out;
  }
  out.terms = psi_terms(p.sensitivities, loop.X, loop.sample_time, o);
  out.psi = out.terms.sum();
  return out;
}

}  // namespace keel
