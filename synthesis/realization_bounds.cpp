#include "synthesis/realization_bounds.hpp"

#include <cmath>
#include <complex>
#include <limits>
#include <vector>

#include "base/error.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/stability_verdict.hpp"

namespace keel {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// Why the options admit no realization-independent bound ("" when they do).
std::string psi_bound_unavailable(const FragilityOptions& options) {
  if (options.perturbation != Perturbation::Additive) {
    return "multiplicative perturbation: the weights are the entries of X_T, which depend on T; "
           "no realization-independent bound";
  }
  if (options.parameter_weighting != ParameterWeighting::All) {
    return "entries 0 or +-1 skipped: the mask is the given realization's, not invariant under "
           "T; no bound";
  }
  if (options.sensitivity_of != SensitivityOf::Eigenvalue) {
    return "sensitivity of the stability distance: Re(u_k a_k b_k^T) is not rank one; the bound "
           "holds for d lambda_k / dX only";
  }
  return "";
}

}  // namespace

PsiLowerBound psi_lower_bound(const ClosedLoop& loop, const FragilityOptions& options) {
  if (const std::string why = psi_bound_unavailable(options); !why.empty()) {
    PsiLowerBound out;
    out.reason = why;
    return out;
  }
  return psi_lower_bound(closed_loop_eigen_sensitivity(loop, options), loop.controller_order,
                         loop.sample_time, options);
}

PsiLowerBound psi_lower_bound(const EigenSensitivities& s, Index nc, double sample_time,
                              const FragilityOptions& options) {
  PsiLowerBound out;
  if (const std::string why = psi_bound_unavailable(options); !why.empty()) {
    out.reason = why;
    return out;
  }
  if (!s.well_defined) {
    out.reason = "Psi_total is undefined (repeated or defective closed-loop eigenvalue)";
    return out;
  }
  const Index m = s.a.rows() - nc, p = s.b.rows() - nc;
  const Index N = s.eigenvalues.size();
  out.weights = eigenvalue_weights(s.eigenvalues, sample_time, options);
  out.per_eigenvalue.resize(N);
  for (Index k = 0; k < N; ++k) {
    const double alpha = s.a.col(k).head(m).norm(), beta = s.b.col(k).head(p).norm();
    // y_kc^H x_kc = conj(y_kc)^T x_kc = a_kc^T b_kc (plain transpose).
    const double t = std::abs(s.a.col(k).tail(nc).dot(s.b.col(k).tail(nc).conjugate()));
    out.per_eigenvalue[k] = (alpha * beta + t) * (alpha * beta + t);
  }
  out.value = out.weights.dot(out.per_eigenvalue);
  out.valid = std::isfinite(out.value);
  if (!out.valid) out.reason = "the bound is not finite";
  return out;
}

RadiusUpperBound real_radius_upper_bound(const ClosedLoop& loop) {
  const Index nc = loop.controller_order, N = loop.M0.rows();
  const Index m = loop.X.rows() - nc, p = loop.X.cols() - nc;
  if (nc == 0) return real_radius_upper_bound_from({}, m, p, nc, true);
  const MatrixXd A = loop.A_cl();
  if (stability_verdict(A, loop.sample_time).verdict != StabilityVerdict::Stable) {
    return real_radius_upper_bound_from({}, m, p, nc, false);
  }
  std::vector<ControllerBlockAt> blocks;
  for (const double s0 :
       loop.sample_time > 0.0 ? std::vector<double>{1.0, -1.0} : std::vector<double>{0.0}) {
    MatrixXd E = -A;
    E.diagonal().array() += s0;
    const Eigen::PartialPivLU<MatrixXd> lu(E);
    // Reciprocal condition estimate: refuse a (numerically) singular s0 I - A_cl.
    if (!(lu.rcond() > 1e-14)) {
      blocks.push_back({s0, std::nullopt});
      continue;
    }
    MatrixXd rhs = MatrixXd::Zero(N, nc);
    rhs.bottomRows(nc).setIdentity();
    blocks.push_back({s0, MatrixXd(lu.solve(rhs).bottomRows(nc))});
  }
  return real_radius_upper_bound_from(blocks, m, p, nc, true);
}

RadiusUpperBound real_radius_upper_bound_from(const std::vector<ControllerBlockAt>& blocks, Index m,
                                              Index p, Index nc, bool clear) {
  RadiusUpperBound out;
  if (nc == 0) {
    out.reason = "static controller (n_c = 0): no realization to vary";
    return out;
  }
  if (!clear) {
    out.valid = true;
    out.value = 0.0;
    out.destabilizing_perturbation = MatrixXd::Zero(m + nc, p + nc);
    return out;
  }
  double best_lambda = 0.0;
  bool found = false, singular = false;
  for (const ControllerBlockAt& b : blocks) {
    if (!b.Gcc) {
      singular = true;
      continue;
    }
    const MatrixXd& Gcc = *b.Gcc;
    if (Gcc.rows() != nc || Gcc.cols() != nc) {
      throw InvalidArgument("real_radius_upper_bound_from: G_cc is " + std::to_string(Gcc.rows()) +
                            " x " + std::to_string(Gcc.cols()) +
                            ", expected n_c x n_c with n_c = " + std::to_string(nc));
    }
    const Eigen::EigenSolver<MatrixXd> es(Gcc, true);
    if (es.info() != Eigen::Success) throw NumericalError("r_R bound: eigensolver failed");
    const Eigen::VectorXcd ev = es.eigenvalues();
    const double scale = Gcc.norm();
    for (Index k = 0; k < ev.size(); ++k) {
      // A real matrix gives exactly real eigenvalues for real ones (Eigen's real Schur form
      // returns a 1x1 block); a complex pair has a nonzero imaginary part.
      if (ev[k].imag() != 0.0 || !(std::abs(ev[k].real()) > 1e-14 * scale)) continue;
      if (std::abs(ev[k].real()) > std::abs(best_lambda)) {
        best_lambda = ev[k].real();
        found = true;
        out.boundary_point = b.point;
        Eigen::VectorXd v = es.eigenvectors().col(k).real();
        v.normalize();
        out.destabilizing_perturbation = MatrixXd::Zero(m + nc, p + nc);
        out.destabilizing_perturbation.bottomRightCorner(nc, nc) = v * v.transpose() / ev[k].real();
      }
    }
  }
  if (!found) {
    out.reason = singular ? "s0 I - A_cl is singular to working precision"
                          : "no real eigenvalue of G_cc at the real boundary point(s)";
    return out;
  }
  out.valid = true;
  out.eigenvalue = best_lambda;
  out.value = 1.0 / std::abs(best_lambda);
  return out;
}

double psi_gap(double psi_found, const PsiLowerBound& bound) {
  if (!bound.valid || !std::isfinite(psi_found) || !(bound.value > 0.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return psi_found / bound.value - 1.0;
}

double radius_ratio(double radius_found, const RadiusUpperBound& bound) {
  if (!bound.valid || !std::isfinite(radius_found) || !(bound.value > 0.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return radius_found / bound.value;
}

}  // namespace keel
