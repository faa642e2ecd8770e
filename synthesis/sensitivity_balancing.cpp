#include "synthesis/sensitivity_balancing.hpp"

#include <cmath>
#include <string>

#include "base/error.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// Upper-triangular R with R^T R = sum_k s_k Re(f_k f_k^H) (columns f_k of F), by QR of the
// realified factor [Re F diag(sqrt s), Im F diag(sqrt s)]^T; regularized when rank deficient.
MatrixXd gramian_factor(const MatrixXcd& F, const VectorXd& s, bool& regularized) {
  const Index n = F.rows(), N = F.cols();
  MatrixXd Fr(2 * N + n, n);
  for (Index k = 0; k < N; ++k) {
    const double r = std::sqrt(std::max(0.0, s[k]));
    Fr.row(k) = r * F.col(k).real().transpose();
    Fr.row(N + k) = r * F.col(k).imag().transpose();
  }
  Fr.bottomRows(n).setZero();
  Eigen::HouseholderQR<MatrixXd> qr(Fr.topRows(2 * N));
  MatrixXd R = qr.matrixQR().topRows(std::min<Index>(n, 2 * N)).triangularView<Eigen::Upper>();
  const double trace = Fr.topRows(2 * N).squaredNorm();
  double dmin = std::numeric_limits<double>::infinity(), dmax = 0.0;
  if (R.rows() == n) {
    for (Index i = 0; i < n; ++i) {
      dmin = std::min(dmin, std::abs(R(i, i)));
      dmax = std::max(dmax, std::abs(R(i, i)));
    }
  }
  if (R.rows() < n || !(dmin > 1e-7 * dmax)) {
    regularized = true;
    Fr.bottomRows(n) = std::sqrt(1e-12 * std::max(trace, 1e-300)) * MatrixXd::Identity(n, n);
    qr.compute(Fr);
    R = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  }
  return R;
}

}  // namespace

SensitivityBalancing sensitivity_balancing_transform(const ClosedLoop& loop,
                                                     const SensitivityBalancingOptions& options) {
  if (loop.controller_order == 0) {
    throw InvalidArgument("sensitivity_balancing_transform: static controller (n_c = 0)");
  }
  return sensitivity_balancing_transform(closed_loop_eigen_sensitivity(loop, options.fragility),
                                         loop.controller_order, loop.sample_time, options);
}

SensitivityBalancing sensitivity_balancing_transform(const EigenSensitivities& s, Index nc,
                                                     double sample_time,
                                                     const SensitivityBalancingOptions& options) {
  if (nc == 0) {
    throw InvalidArgument("sensitivity_balancing_transform: static controller (n_c = 0)");
  }
  if (options.passes < 1) {
    throw InvalidArgument("SensitivityBalancingOptions.passes must be >= 1, got " +
                          std::to_string(options.passes));
  }
  if (!s.well_defined) {
    throw NumericalError(
        "sensitivity_balancing_transform: eigen-sensitivities undefined (eigenvector condition " +
        std::to_string(s.eigenvector_condition) + ")");
  }
  const VectorXd w = eigenvalue_weights(s.eigenvalues, sample_time, options.fragility);
  const Index N = s.eigenvalues.size();
  const Index m = s.a.rows() - nc, p = s.b.rows() - nc;
  const MatrixXcd ac = s.a.bottomRows(nc), bc = s.b.bottomRows(nc);
  // Plant parts alpha_k = |a_p,k|^2, beta_k = |b_p,k|^2 (independent of T), and the controller
  // parts |T^T a_c,k|^2, |T^-1 b_c,k|^2 at a given T.
  VectorXd alpha(N), beta(N);
  for (Index k = 0; k < N; ++k) {
    alpha[k] = s.a.col(k).head(m).squaredNorm();
    beta[k] = s.b.col(k).head(p).squaredNorm();
  }
  auto controller_parts = [&](const MatrixXd& T, VectorXd& Ac, VectorXd& Bc) {
    const MatrixXcd ta = T.transpose() * ac, tb = T.inverse() * bc;
    Ac = ta.colwise().squaredNorm().transpose();
    Bc = tb.colwise().squaredNorm().transpose();
  };
  SensitivityBalancing out;
  out.T = MatrixXd::Identity(nc, nc);
  VectorXd A = VectorXd::Ones(N), B = VectorXd::Ones(N), Ac, Bc;
  for (int pass = 0; pass < options.passes; ++pass) {
    if (pass > 0) {  // re-linearize the product at the current T
      controller_parts(out.T, Ac, Bc);
      A = alpha + Ac;
      B = beta + Bc;
    }
    // K_a = Ra^T Ra (transforms as T^T K_a T), K_b = Rb^T Rb (as T^-1 K_b T^-T), both in the
    // coordinates of the loop's own controller.
    const MatrixXd Ra = gramian_factor(ac, w.cwiseProduct(B), out.regularized);
    const MatrixXd Rb = gramian_factor(bc, w.cwiseProduct(A), out.regularized);
    const Eigen::JacobiSVD<MatrixXd> svd(Ra * Rb.transpose(),
                                         Eigen::ComputeFullU | Eigen::ComputeFullV);
    const VectorXd sig = svd.singularValues();
    out.T = Rb.transpose() * svd.matrixV() * sig.cwiseSqrt().cwiseInverse().asDiagonal();
    out.gramian_singular_values = sig;
  }
  // The best scalar multiple of T, in closed form: with T -> cT,
  // Psi(c) = sum w (alpha + c^2 Ac)(beta + Bc / c^2) is minimal at
  // c^4 = sum w alpha Bc / sum w beta Ac (Ac, Bc the controller parts at T).
  controller_parts(out.T, Ac, Bc);
  const double num = w.dot(alpha.cwiseProduct(Bc)), den = w.dot(beta.cwiseProduct(Ac));
  if (num > 0.0 && den > 0.0 && std::isfinite(num / den)) {
    out.scale = std::sqrt(std::sqrt(num / den));
    out.T *= out.scale;
  }
  return out;
}

}  // namespace keel
