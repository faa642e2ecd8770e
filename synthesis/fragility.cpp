#include "synthesis/fragility.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "base/error.hpp"
#include "synthesis/realization.hpp"

namespace keel {

namespace {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

// u_k with d q_k = Re(u_k d lambda_k): 1 for Re lambda (continuous), conj(lambda)/|lambda| for
// |lambda| (discrete).
Eigen::VectorXcd distance_factors(const VectorXcd& ev, double sample_time) {
  VectorXcd u = VectorXcd::Ones(ev.size());
  if (sample_time > 0.0) {
    for (Index k = 0; k < ev.size(); ++k) {
      const double r = std::abs(ev[k]);
      if (r == 0.0) {
        throw InvalidArgument("psi: |lambda| is not differentiable at a closed-loop eigenvalue 0");
      }
      u[k] = std::conj(ev[k]) / r;
    }
  }
  return u;
}

}  // namespace

Eigen::MatrixXd parameter_weights(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                  ParameterWeighting weighting) {
  MatrixXd W = MatrixXd::Ones(X.rows(), X.cols());
  if (weighting == ParameterWeighting::SkipTrivial) {
    for (Index j = 0; j < X.cols(); ++j)
      for (Index i = 0; i < X.rows(); ++i)
        if (X(i, j) == 0.0 || std::abs(X(i, j)) == 1.0) W(i, j) = 0.0;
  }
  return W;
}

Eigen::MatrixXd parameter_weights(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                  const FragilityOptions& options) {
  MatrixXd W = parameter_weights(X, options.parameter_weighting);
  const MatrixXd& exact = options.exact_parameters;
  if (exact.size() == 0) return W;
  if (exact.rows() != X.rows() || exact.cols() != X.cols()) {
    throw InvalidArgument("exact_parameters: " + std::to_string(exact.rows()) + " x " +
                          std::to_string(exact.cols()) + ", expected the parameter matrix's " +
                          std::to_string(X.rows()) + " x " + std::to_string(X.cols()));
  }
  if (options.parameter_weighting == ParameterWeighting::SkipTrivial) {
    W = (exact.array() != 0.0).select(0.0, W);
  }
  return W;
}

double eigenvector_error_bound(const VectorXcd& eigenvalues, const VectorXd& kappa,
                               double backward) {
  double error = 0.0;
  for (Index k = 0; k < eigenvalues.size(); ++k) {
    double e = 0.0;
    for (Index j = 0; j < eigenvalues.size(); ++j) {
      if (j == k) continue;
      const double gap = std::abs(eigenvalues[k] - eigenvalues[j]);
      e += gap > 0.0 ? kappa[j] / gap : std::numeric_limits<double>::infinity();
    }
    error = std::isinf(e) ? e : std::max(error, backward * e);
  }
  return error;
}

EigenSensitivities closed_loop_eigen_sensitivity(const ClosedLoop& loop,
                                                 const FragilityOptions& options) {
  const MatrixXd A = loop.A_cl();
  const Index N = A.rows();
  EigenSensitivities s;
  if (N == 0) {
    s.well_defined = true;
    s.eigenvector_condition = 1.0;
    return s;
  }
  const Eigen::EigenSolver<MatrixXd> es(A, true);
  if (es.info() != Eigen::Success) {
    throw NumericalError(
        "closed_loop_eigen_sensitivity: the eigenvalue iteration did not converge");
  }
  s.eigenvalues = es.eigenvalues();
  MatrixXcd V = es.eigenvectors();
  for (Index k = 0; k < N; ++k) V.col(k).normalize();
  const Eigen::JacobiSVD<MatrixXcd> svd(V);
  const double smin = svd.singularValues()(N - 1);
  s.eigenvector_condition =
      smin > 0.0 ? svd.singularValues()(0) / smin : std::numeric_limits<double>::infinity();
  s.eigenvector_error = std::numeric_limits<double>::infinity();
  s.well_defined = s.eigenvector_condition <= options.max_eigenvector_condition;
  if (!s.well_defined) return s;
  // Rows of V^-1 are the left eigenvectors y_k^H with y_k^H x_k = 1, so conj(y_k) = (row k)^T.
  const MatrixXcd Vinv = V.partialPivLu().inverse();
  // A well-conditioned V does not make the sensitivities well defined: at a repeated
  // semisimple eigenvalue every basis of the eigenspace is a valid V (and Psi differs between
  // them), and rounding splits a Jordan block into two eigenvalues ~sqrt(eps) apart whose
  // eigenvectors are not determined by the data. First order: a backward error E moves x_k by
  // sum_{j != k} (y_j^H E x_k) / (lambda_k - lambda_j) x_j, so with ||E|| = eps ||A||_F the
  // change is at most eps ||A||_F sum_{j != k} ||y_j|| / |lambda_k - lambda_j| (||x_j|| = 1).
  const double backward = std::numeric_limits<double>::epsilon() * A.norm();
  const Eigen::VectorXd kappa = Vinv.rowwise().norm();
  const double error = eigenvector_error_bound(s.eigenvalues, kappa, backward);
  s.eigenvector_error = error;
  s.well_defined = !(error > options.max_eigenvector_error);
  if (!s.well_defined) return s;
  s.a = loop.M1.transpose().cast<cd>() * Vinv.transpose();
  s.b = loop.M2.cast<cd>() * V;
  return s;
}

VectorXd eigenvalue_weights(const VectorXcd& ev, double sample_time,
                            const FragilityOptions& options) {
  const Index N = ev.size();
  switch (options.eigenvalue_weighting) {
    case EigenvalueWeighting::Unit:
      return VectorXd::Ones(N);
    case EigenvalueWeighting::StabilityMargin: {
      VectorXd w(N);
      for (Index k = 0; k < N; ++k) {
        const double margin = sample_time > 0.0 ? 1.0 - std::abs(ev[k]) : -ev[k].real();
        if (!(margin > 0.0)) {
          throw InvalidArgument(
              "eigenvalue_weights: stability-margin weights need a stable closed loop "
              "(eigenvalue " +
              std::to_string(ev[k].real()) + (ev[k].imag() < 0 ? "" : "+") +
              std::to_string(ev[k].imag()) + "j is not)");
        }
        w[k] = 1.0 / (margin * margin);
      }
      return w;
    }
    case EigenvalueWeighting::User: {
      if (options.user_weights.size() != N) {
        throw InvalidArgument("FragilityOptions.user_weights has " +
                              std::to_string(options.user_weights.size()) + " entries, expected " +
                              std::to_string(N) + " (closed-loop eigenvalues)");
      }
      for (Index k = 0; k < N; ++k) {
        if (!(options.user_weights[k] >= 0.0) || !std::isfinite(options.user_weights[k])) {
          throw InvalidArgument("FragilityOptions.user_weights[" + std::to_string(k) +
                                "] must be finite and >= 0");
        }
      }
      return options.user_weights;
    }
  }
  return VectorXd::Ones(N);
}

VectorXd psi_terms(const EigenSensitivities& s, const MatrixXd& X, double sample_time,
                   const FragilityOptions& options) {
  if (!s.well_defined) {
    throw NumericalError("psi_terms: the eigenvalue sensitivities are not well defined");
  }
  if (s.a.rows() != X.rows() || s.b.rows() != X.cols()) {
    throw InvalidArgument("psi_terms: sensitivities of " + std::to_string(s.a.rows()) + " + " +
                          std::to_string(s.b.rows()) + " rows do not match X (" +
                          std::to_string(X.rows()) + " x " + std::to_string(X.cols()) + ")");
  }
  const VectorXd w = eigenvalue_weights(s.eigenvalues, sample_time, options);
  MatrixXd G = parameter_weights(X, options);
  if (options.perturbation == Perturbation::Multiplicative) G = G.cwiseProduct(X.cwiseAbs2());
  const bool distance = options.sensitivity_of == SensitivityOf::StabilityDistance;
  const VectorXcd u = distance ? distance_factors(s.eigenvalues, sample_time)
                               : VectorXcd::Ones(s.eigenvalues.size());
  VectorXd terms(s.eigenvalues.size());
  for (Index k = 0; k < s.eigenvalues.size(); ++k) {
    const MatrixXd D2 = distance ? MatrixXd((u[k] * s.derivative(k)).real().cwiseAbs2())
                                 : MatrixXd(s.derivative(k).cwiseAbs2());
    terms[k] = w[k] * D2.cwiseProduct(G).sum();
  }
  return terms;
}

double psi_total(const ClosedLoop& loop, const FragilityOptions& options) {
  const EigenSensitivities s = closed_loop_eigen_sensitivity(loop, options);
  if (!s.well_defined) return std::numeric_limits<double>::infinity();
  return psi_terms(s, loop.X, loop.sample_time, options).sum();
}

FwlStability fwl_stability_measure(const ClosedLoop& loop, const FragilityOptions& options) {
  return fwl_stability_measure(closed_loop_eigen_sensitivity(loop, options), loop.X,
                               loop.sample_time, options);
}

FwlStability fwl_stability_measure(const EigenSensitivities& s, const MatrixXd& X,
                                   double sample_time, const FragilityOptions& options) {
  FwlStability out;
  out.bits = -1;
  if (!s.well_defined) return out;
  MatrixXd G = parameter_weights(X, options);
  if (options.perturbation == Perturbation::Multiplicative) G = G.cwiseProduct(X.cwiseAbs());
  double mu = std::numeric_limits<double>::infinity();
  for (Index k = 0; k < s.eigenvalues.size(); ++k) {
    const double dist =
        sample_time > 0.0 ? 1.0 - std::abs(s.eigenvalues[k]) : -s.eigenvalues[k].real();
    if (!(dist > 0.0)) return out;  // unstable or on the boundary: no margin at all
    const double sens = s.derivative(k).cwiseAbs().cwiseProduct(G).sum();
    const double ratio = sens > 0.0 ? dist / sens : std::numeric_limits<double>::infinity();
    if (ratio < mu) mu = ratio, out.critical_index = k;
  }
  out.mu = mu;
  if (std::isinf(mu)) {
    out.bits = 0;
  } else {
    const double b = options.perturbation == Perturbation::Multiplicative ? -std::log2(mu)
                                                                          : -std::log2(mu) - 1.0;
    out.bits = std::max(0, static_cast<int>(std::floor(b)) + 1);  // smallest integer > b
  }
  return out;
}

PsiOfTransform::PsiOfTransform(const ClosedLoop& loop, const FragilityOptions& options)
    : PsiOfTransform(closed_loop_eigen_sensitivity(loop, options), loop.X, loop.controller_order,
                     loop.sample_time, options) {}

PsiOfTransform::PsiOfTransform(const EigenSensitivities& s, const MatrixXd& X, Index nc,
                               double sample_time, const FragilityOptions& options)
    : m_(X.rows() - nc),
      p_(X.cols() - nc),
      nc_(nc),
      perturbation_(options.perturbation),
      W_(parameter_weights(X, options)),
      X0_(X),
      s_(s) {
  if (!s_.well_defined) {
    throw NumericalError(
        "PsiOfTransform: eigenvalue sensitivities are undefined at T = I "
        "(eigenvector condition " +
        std::to_string(s_.eigenvector_condition) + ", eigenvector error bound " +
        std::to_string(s_.eigenvector_error) + "; repeated or defective closed-loop eigenvalues)");
  }
  if (nc < 0 || m_ < 0 || p_ < 0 || s_.a.rows() != X.rows() || s_.b.rows() != X.cols() ||
      s_.a.cols() != s_.eigenvalues.size() || s_.b.cols() != s_.eigenvalues.size()) {
    throw InvalidArgument("PsiOfTransform: sensitivities of " + std::to_string(s_.a.rows()) +
                          " + " + std::to_string(s_.b.rows()) + " rows do not match X (" +
                          std::to_string(X.rows()) + " x " + std::to_string(X.cols()) +
                          ") and n_c = " + std::to_string(nc));
  }
  w_ = eigenvalue_weights(s_.eigenvalues, sample_time, options);
  pa_head_ = s_.a.topRows(m_).cwiseAbs2();
  qb_head_ = s_.b.topRows(p_).cwiseAbs2();
  stability_distance_ = options.sensitivity_of == SensitivityOf::StabilityDistance;
  if (stability_distance_) {
    ua_ = s_.a * distance_factors(s_.eigenvalues, sample_time).asDiagonal();
    uac_re_ = ua_.bottomRows(nc_).real();
    uac_im_ = ua_.bottomRows(nc_).imag();
  }
  ac_re_ = s_.a.bottomRows(nc_).real();
  ac_im_ = s_.a.bottomRows(nc_).imag();
  bc_re_ = s_.b.bottomRows(nc_).real();
  bc_im_ = s_.b.bottomRows(nc_).imag();
}

double PsiOfTransform::value(const Eigen::Ref<const MatrixXd>& T) const {
  return evaluate(T, nullptr);
}

double PsiOfTransform::value_and_gradient(const Eigen::Ref<const MatrixXd>& T,
                                          MatrixXd& gradient) const {
  return evaluate(T, &gradient);
}

double PsiOfTransform::evaluate(const Eigen::Ref<const MatrixXd>& T, MatrixXd* grad) const {
  const Index m = m_, p = p_, nc = nc_, N = s_.eigenvalues.size();
  const MatrixXd Tinv = similarity_inverse(T, nc, "PsiOfTransform");
  // Entry weights at T: W (no copy on the additive hot path), or W .* X(T).^2.
  MatrixXd XT, Gm;
  if (perturbation_ == Perturbation::Multiplicative) {
    XT = X0_;
    XT.topRightCorner(m, nc) = X0_.topRightCorner(m, nc) * T;
    XT.bottomLeftCorner(nc, p) = Tinv * X0_.bottomLeftCorner(nc, p);
    XT.bottomRightCorner(nc, nc) = Tinv * X0_.bottomRightCorner(nc, nc) * T;
    Gm = W_.cwiseProduct(XT.cwiseAbs2());
  }
  const MatrixXd& G = perturbation_ == Perturbation::Multiplicative ? Gm : W_;
  if (stability_distance_) return evaluate_distance(T, Tinv, G, XT, grad);
  // All eigenvalues at once (columns k): a_k(T) = [a_p; T^T a_c], b_k(T) = [b_p; T^-1 b_c]
  // (docs/references.md section 3), in real and imaginary parts; PA, QB hold |a_k(T)|^2,
  // |b_k(T)|^2.
  const MatrixXd ar = T.transpose() * ac_re_, ai = T.transpose() * ac_im_;
  const MatrixXd br = Tinv * bc_re_, bi = Tinv * bc_im_;
  MatrixXd PA(m + nc, N), QB(p + nc, N);
  PA.topRows(m) = pa_head_;
  PA.bottomRows(nc) = ar.cwiseAbs2() + ai.cwiseAbs2();
  QB.topRows(p) = qb_head_;
  QB.bottomRows(nc) = br.cwiseAbs2() + bi.cwiseAbs2();
  const MatrixXd GQ = G * QB;
  const double total = (PA.cwiseProduct(GQ).colwise().sum().transpose().array() * w_.array()).sum();
  if (!grad) return total;
  // d/dT of sum_k w_k p_k^T G q_k through alpha_c = T^T gamma and beta_c = T^-1 delta:
  //   2 Re(gamma h^T) with h = (G q)_c .* conj(alpha_c), and
  //  -2 T^-T Re(e beta_c^T) with e = (G^T p)_c .* conj(beta_c), weighted by w_k.
  const MatrixXd gq = GQ.bottomRows(nc) * w_.asDiagonal();
  const MatrixXd gp = (G.transpose() * PA).bottomRows(nc) * w_.asDiagonal();
  *grad =
      2.0 * (ac_re_ * ar.cwiseProduct(gq).transpose() + ac_im_ * ai.cwiseProduct(gq).transpose() -
             Tinv.transpose() *
                 (gp.cwiseProduct(br) * br.transpose() + gp.cwiseProduct(bi) * bi.transpose()));
  if (perturbation_ == Perturbation::Multiplicative) {
    add_multiplicative_gradient(Tinv, XT, PA * w_.asDiagonal() * QB.transpose(), *grad);
  }
  return total;
}

double PsiOfTransform::evaluate_distance(const Eigen::Ref<const MatrixXd>& T, const MatrixXd& Tinv,
                                         const MatrixXd& G, const MatrixXd& XT,
                                         MatrixXd* grad) const {
  // d q_k / dX = Re(u_k a_k(T) b_k(T)^T) = ur br^T - ui bi^T with u_k a_k(T) = [u a_p; T^T u a_c].
  const Index m = m_, p = p_, nc = nc_, N = s_.eigenvalues.size();
  const MatrixXd urc = T.transpose() * uac_re_, uic = T.transpose() * uac_im_;
  const MatrixXd brc = Tinv * bc_re_, bic = Tinv * bc_im_;
  if (grad) grad->setZero(nc, nc);
  MatrixXd Ptot;
  if (grad && perturbation_ == Perturbation::Multiplicative) Ptot.setZero(m + nc, p + nc);
  Eigen::VectorXd ur(m + nc), ui(m + nc), br(p + nc), bi(p + nc);
  double total = 0.0;
  for (Index k = 0; k < N; ++k) {
    ur.head(m) = ua_.col(k).head(m).real();
    ui.head(m) = ua_.col(k).head(m).imag();
    ur.tail(nc) = urc.col(k);
    ui.tail(nc) = uic.col(k);
    br.head(p) = s_.b.col(k).head(p).real();
    bi.head(p) = s_.b.col(k).head(p).imag();
    br.tail(nc) = brc.col(k);
    bi.tail(nc) = bic.col(k);
    const MatrixXd M = ur * br.transpose() - ui * bi.transpose();
    total += w_[k] * M.cwiseAbs2().cwiseProduct(G).sum();
    if (!grad) continue;
    // <Y, dM> with Y = 2 w_k G .* M; d(u a)_c = dT^T (u gamma), d b_c = -T^-1 dT b_c.
    const MatrixXd Y = 2.0 * w_[k] * G.cwiseProduct(M);
    const Eigen::VectorXd Ybr = (Y * br).tail(nc), Ybi = (Y * bi).tail(nc);
    const Eigen::VectorXd Ytur = (Y.transpose() * ur).tail(nc),
                          Ytui = (Y.transpose() * ui).tail(nc);
    *grad += uac_re_.col(k) * Ybr.transpose() - uac_im_.col(k) * Ybi.transpose() -
             Tinv.transpose() * (Ytur * br.tail(nc).transpose() - Ytui * bi.tail(nc).transpose());
    if (Ptot.size() > 0) Ptot += w_[k] * M.cwiseAbs2();
  }
  if (Ptot.size() > 0) add_multiplicative_gradient(Tinv, XT, Ptot, *grad);
  return total;
}

void PsiOfTransform::add_multiplicative_gradient(const MatrixXd& Tinv, const MatrixXd& XT,
                                                 const MatrixXd& Ptot, MatrixXd& grad) const {
  // d/dT of sum_ij W_ij X_ij(T)^2 Ptot_ij with X12 = C_c T, X21 = T^-1 B_c, X22 = T^-1 A_c T
  // (Ptot = sum_k w_k |d q_k / dX|^2 entrywise, held fixed).
  const Index m = m_, p = p_, nc = nc_;
  if (nc == 0) return;
  const MatrixXd Z = 2.0 * W_.cwiseProduct(XT).cwiseProduct(Ptot);
  const MatrixXd TinvT = Tinv.transpose();
  grad += X0_.topRightCorner(m, nc).transpose() * Z.topRightCorner(m, nc) -
          TinvT * (Z.bottomLeftCorner(nc, p) * XT.bottomLeftCorner(nc, p).transpose() +
                   Z.bottomRightCorner(nc, nc) * XT.bottomRightCorner(nc, nc).transpose()) +
          X0_.bottomRightCorner(nc, nc).transpose() * TinvT * Z.bottomRightCorner(nc, nc);
}

}  // namespace keel
