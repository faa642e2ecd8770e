#include "synthesis/fwl_measures.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "base/error.hpp"
#include "synthesis/lyapunov.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/wcpg.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kFwlInf = std::numeric_limits<double>::infinity();

// The pieces of H_L (eta-injection -> z) and H_R (r -> zeta) of a closed loop, eta = [u; x_c+],
// zeta = [y; x_c], for the chosen channels:
//   x+ = A x + M1 eps + BR r,  z = CL x + NL eps,  zeta = M2 x + ER r.
struct FwlParts {
  Index m = 0, p = 0, nc = 0, np = 0;
  MatrixXd A, M1, M2, BR, ER;
  MatrixXd Cy, Cu, Nu;  // y = Cy x; u = Cu x + Nu eps
};

void fwl_check_channels(const FwlChannels& ch, bool need_input, const char* who) {
  if (!ch.output_y && !ch.output_u) {
    throw InvalidArgument(std::string(who) +
                          ": channels.output_y and channels.output_u are both false (no output)");
  }
  if (need_input && !ch.input_disturbance && !ch.measurement_noise) {
    throw InvalidArgument(std::string(who) +
                          ": channels.input_disturbance and channels.measurement_noise are both "
                          "false (no exogenous input)");
  }
}

void fwl_check_discrete(const ClosedLoop& loop, const char* who) {
  if (!(loop.sample_time > 0.0)) {
    throw InvalidArgument(std::string(who) +
                          ": continuous loop: sample_time must be > 0 (continuous-time FWL "
                          "measures are not supported: the H2 norms of the sensitivities are "
                          "infinite with a direct controller path, and roundoff noise is a "
                          "discrete-time model)");
  }
}

FwlParts fwl_parts(const ClosedLoop& loop, const FwlChannels& ch) {
  FwlParts f;
  f.nc = loop.controller_order;
  f.np = loop.plant_order;
  f.m = loop.M1.cols() - f.nc;
  f.p = loop.M2.rows() - f.nc;
  const Index N = f.np + f.nc, m = f.m, p = f.p, np = f.np;
  if (f.m < 0 || f.p < 0 || loop.M0.rows() != N || loop.M0.cols() != N || loop.M1.rows() != N ||
      loop.M2.cols() != N || loop.X.rows() != m + f.nc || loop.X.cols() != p + f.nc) {
    throw InvalidArgument("ClosedLoop: M0, M1, M2, X have inconsistent sizes");
  }
  f.A = loop.A_cl();
  f.M1 = loop.M1;
  f.M2 = loop.M2;
  const Index r = (ch.input_disturbance ? m : 0) + (ch.measurement_noise ? p : 0);
  f.BR = MatrixXd::Zero(N, r);
  f.ER = MatrixXd::Zero(p + f.nc, r);
  Index col = 0;
  if (ch.input_disturbance) {  // w enters like u: x_p+ += B_p w
    f.BR.block(0, 0, np, m) = loop.M1.topLeftCorner(np, m);
    col += m;
  }
  if (ch.measurement_noise) {  // v enters zeta = [y + v; x_c], hence x+ += M1 X [v; 0]
    f.BR.middleCols(col, p) = loop.M1 * loop.X.leftCols(p);
    f.ER.block(0, col, p, p).setIdentity();
  }
  f.Cy = MatrixXd::Zero(p, N);
  f.Cy.leftCols(np) = loop.M2.topLeftCorner(p, np);
  f.Cu = loop.X.topRows(m) * loop.M2;
  f.Nu = MatrixXd::Zero(m, m + f.nc);
  f.Nu.leftCols(m).setIdentity();
  return f;
}

// Stacked output matrices of the chosen outputs.
void fwl_outputs(const FwlParts& f, const FwlChannels& ch, MatrixXd& CL, MatrixXd& NL) {
  const Index q = (ch.output_y ? f.p : 0) + (ch.output_u ? f.m : 0);
  CL.setZero(q, f.A.rows());
  NL.setZero(q, f.m + f.nc);
  Index row = 0;
  if (ch.output_y) {
    CL.topRows(f.p) = f.Cy;
    row = f.p;
  }
  if (ch.output_u) {
    CL.middleRows(row, f.m) = f.Cu;
    NL.middleRows(row, f.m) = f.Nu;
  }
}

bool fwl_is_stable(const MatrixXd& A) {
  if (A.rows() == 0) return true;
  const Eigen::EigenSolver<MatrixXd> es(A, false);
  if (es.info() != Eigen::Success) {
    throw NumericalError("fwl: the closed-loop eigenvalue iteration did not converge");
  }
  return es.eigenvalues().cwiseAbs().maxCoeff() < 1.0;
}

// 1 for a row of X with a nonzero weight, 0 for a row of trivial entries only (SkipTrivial).
VectorXd fwl_noisy_rows(const MatrixXd& X, ParameterWeighting weighting) {
  const MatrixXd Wp = parameter_weights(X, weighting);
  VectorXd r(X.rows());
  for (Index i = 0; i < X.rows(); ++i) r[i] = Wp.row(i).sum() > 0.0 ? 1.0 : 0.0;
  return r;
}

// Observability Gramian Q (A^T Q A - Q + C^T C = 0).
MatrixXd fwl_obs_gramian(const MatrixXd& A, const MatrixXd& C) {
  if (A.rows() == 0) return MatrixXd(0, 0);
  return solve_discrete_lyapunov(A.transpose(), C.transpose() * C);
}

MatrixXd fwl_ctrb_gramian(const MatrixXd& A, const MatrixXd& B) {
  if (A.rows() == 0) return MatrixXd(0, 0);
  return solve_discrete_lyapunov(A, B * B.transpose());
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// L2 sensitivity

double l2_sensitivity(const ClosedLoop& loop, const L2SensitivityOptions& options) {
  fwl_check_discrete(loop, "l2_sensitivity");
  fwl_check_channels(options.channels, true, "L2SensitivityOptions");
  if (!fwl_is_stable(loop.A_cl())) return kFwlInf;
  const L2SensitivityOfTransform s(loop, options);
  return s.value(MatrixXd::Identity(loop.controller_order, loop.controller_order));
}

L2SensitivityOfTransform::L2SensitivityOfTransform(const ClosedLoop& loop,
                                                   const L2SensitivityOptions& options) {
  fwl_check_discrete(loop, "L2SensitivityOfTransform");
  fwl_check_channels(options.channels, true, "L2SensitivityOptions");
  const FwlParts f = fwl_parts(loop, options.channels);
  if (!fwl_is_stable(f.A)) {
    throw NumericalError(
        "L2SensitivityOfTransform: the closed loop is unstable (spectral radius >= 1): the H2 "
        "norms of the sensitivities are infinite");
  }
  m_ = f.m;
  p_ = f.p;
  nc_ = f.nc;
  W_ = parameter_weights(loop.X, options.parameter_weighting);
  MatrixXd CL, NL;
  fwl_outputs(f, options.channels, CL, NL);
  const Index N = f.A.rows(), mr = m_ + nc_, pc = p_ + nc_;
  // Impulse responses L_k (H_L: L_0 = NL, L_k = CL A^(k-1) M1) and R_k (H_R: R_0 = ER,
  // R_k = M2 A^(k-1) BR). Autocorrelations, tau >= 1:
  //   Gamma_L(tau) = sum_k L_k^T L_(k+tau) = UL^T A^(tau-1) M1,  UL = CL^T NL + A^T QL M1,
  //   Gamma_R(tau) = sum_k R_(k+tau) R_k^T = M2 A^(tau-1) UR,    UR = BR ER^T + A PR M2^T,
  //   Gamma_L(0) = NL^T NL + M1^T QL M1,  Gamma_R(0) = ER ER^T + M2 PR M2^T,
  // QL, PR the observability / controllability Gramians. G_L = sum_tau Gamma_L(tau) e^(-jw tau),
  // G_R likewise, so by Parseval (1/2pi) int G_L[a,b] G_R[c,d] = sum_tau Gamma_L(tau)[a,b]
  // Gamma_R(-tau)[c,d] = GL0[a,b] GR0[c,d] + F[a,b,c,d] + F[b,a,d,c] with
  //   F[a,b,c,d] = sum_(tau>=1) Gamma_L(tau)[a,b] Gamma_R(tau)[d,c] = UL_a^T S_bd UR_c,
  //   S_bd = sum_(t>=0) A^t M1_b (M2^T)_d^T A^t, the solution of A S A - S = -M1_b M2_d^T.
  const MatrixXd QL = fwl_obs_gramian(f.A, CL);
  const MatrixXd PR = fwl_ctrb_gramian(f.A, f.BR);
  MatrixXd GL0 = NL.transpose() * NL, GR0 = f.ER * f.ER.transpose();
  MatrixXd UL = CL.transpose() * NL, UR = f.BR * f.ER.transpose();
  if (N > 0) {
    GL0 += f.M1.transpose() * QL * f.M1;
    GR0 += f.M2 * PR * f.M2.transpose();
    UL += f.A.transpose() * QL * f.M1;
    UR += f.A * PR * f.M2.transpose();
  }
  // F stored as F[a + mr (b + mr (c + pc d))].
  VectorXd F = VectorXd::Zero(mr * mr * pc * pc);
  if (N > 0) {
    for (Index d = 0; d < pc; ++d) {
      for (Index b = 0; b < mr; ++b) {
        const MatrixXd rhs = -f.M1.col(b) * f.M2.row(d);
        if (rhs.squaredNorm() == 0.0) continue;
        const MatrixXd S = solve_discrete_sylvester(f.A, f.A, rhs);
        const MatrixXd block = UL.transpose() * S * UR;  // mr x pc: [a, c]
        for (Index c = 0; c < pc; ++c)
          for (Index a = 0; a < mr; ++a) F[a + mr * (b + mr * (c + pc * d))] = block(a, c);
      }
    }
  }
  const auto Fat = [&](Index a, Index b, Index c, Index d) {
    return F[a + mr * (b + mr * (c + pc * d))];
  };
  // Theta symmetrized in (a, b) and (c, d); Theta[b,a,d,c] = Theta[a,b,c,d] already.
  theta_.resize(mr * mr, pc * pc);
  for (Index d = 0; d < pc; ++d)
    for (Index c = 0; c < pc; ++c)
      for (Index b = 0; b < mr; ++b)
        for (Index a = 0; a < mr; ++a) {
          const double t1 = GL0(a, b) * GR0(c, d) + Fat(a, b, c, d) + Fat(b, a, d, c);
          const double t2 = GL0(b, a) * GR0(c, d) + Fat(b, a, c, d) + Fat(a, b, d, c);
          theta_(a + mr * b, c + pc * d) = 0.5 * (t1 + t2);
        }
}

double L2SensitivityOfTransform::value(const Eigen::Ref<const MatrixXd>& T) const {
  return evaluate(T, nullptr);
}

double L2SensitivityOfTransform::value_and_gradient(const Eigen::Ref<const MatrixXd>& T,
                                                    MatrixXd& gradient) const {
  return evaluate(T, &gradient);
}

double L2SensitivityOfTransform::evaluate(const Eigen::Ref<const MatrixXd>& T,
                                          MatrixXd* grad) const {
  const MatrixXd Tinv = similarity_inverse(T, nc_, "L2SensitivityOfTransform");
  const Index m = m_, p = p_, nc = nc_, mr = m + nc, pc = p + nc;
  // alpha_i = D_T e_i (columns of diag(I_m, T)), beta_j = E_T^T e_j (columns of
  // diag(I_p, T^-T)); A2, B2 hold vec(alpha_i alpha_i^T), vec(beta_j beta_j^T).
  MatrixXd Da = MatrixXd::Zero(mr, mr), Db = MatrixXd::Zero(pc, pc);
  Da.topLeftCorner(m, m).setIdentity();
  Da.bottomRightCorner(nc, nc) = T;
  Db.topLeftCorner(p, p).setIdentity();
  Db.bottomRightCorner(nc, nc) = Tinv.transpose();
  MatrixXd A2(mr * mr, mr), B2(pc * pc, pc);
  for (Index i = 0; i < mr; ++i) {
    const MatrixXd o = Da.col(i) * Da.col(i).transpose();
    A2.col(i) = Eigen::Map<const VectorXd>(o.data(), mr * mr);
  }
  for (Index j = 0; j < pc; ++j) {
    const MatrixXd o = Db.col(j) * Db.col(j).transpose();
    B2.col(j) = Eigen::Map<const VectorXd>(o.data(), pc * pc);
  }
  const MatrixXd TB = theta_ * B2;           // mr^2 x pc
  const MatrixXd Phi = A2.transpose() * TB;  // mr x pc: Phi_ij = ||dH/dX_ij||^2 at T
  const double total = W_.cwiseProduct(Phi).sum();
  if (!grad) return total;
  grad->setZero(nc, nc);
  if (nc == 0) return total;
  // d/dalpha_i: 2 Gamma_i alpha_i with Gamma_i = reshape(TB W^T e_i); alpha_i = [0; T e_k].
  const MatrixXd Y = TB * W_.transpose();  // mr^2 x mr
  for (Index k = 0; k < nc; ++k) {
    const Index i = m + k;
    const Eigen::Map<const MatrixXd> Gi(Y.col(i).data(), mr, mr);
    grad->col(k) += 2.0 * (Gi * Da.col(i)).tail(nc);
  }
  // d/dbeta_j: 2 Lambda_j beta_j, beta_j = [0; s_l], s_l = T^-T e_l, ds_l = -T^-T dT^T s_l:
  // gradient -2 s_l v_l^T T^-T with v_l = (Lambda_j beta_j)_c.
  const MatrixXd Z = theta_.transpose() * A2 * W_;  // pc^2 x pc
  MatrixXd V(nc, nc);
  for (Index l = 0; l < nc; ++l) {
    const Index j = p + l;
    const Eigen::Map<const MatrixXd> Lj(Z.col(j).data(), pc, pc);
    V.col(l) = (Lj * Db.col(j)).tail(nc);
  }
  *grad -= 2.0 * Tinv.transpose() * V.transpose() * Tinv.transpose();
  return total;
}

double L2SensitivityOfTransform::mapped_value(const Eigen::Ref<const MatrixXd>& Y1,
                                              const Eigen::Ref<const MatrixXd>& Y2,
                                              const Eigen::Ref<const MatrixXd>& Wz) const {
  const Index mr = m_ + nc_, pc = p_ + nc_;
  if (Y1.rows() != mr || Y2.cols() != pc || Wz.rows() != Y1.cols() || Wz.cols() != Y2.rows()) {
    throw InvalidArgument(
        "L2SensitivityOfTransform::mapped_value: Y1 must have m + n_c rows, Y2 p + n_c columns "
        "and Wz the shape (Y1 columns) x (Y2 rows)");
  }
  // As evaluate with alpha_k = Y1 e_k and beta_l = Y2^T e_l.
  MatrixXd A2(mr * mr, Y1.cols()), B2(pc * pc, Y2.rows());
  for (Index k = 0; k < Y1.cols(); ++k) {
    const MatrixXd o = Y1.col(k) * Y1.col(k).transpose();
    A2.col(k) = Eigen::Map<const VectorXd>(o.data(), mr * mr);
  }
  for (Index l = 0; l < Y2.rows(); ++l) {
    const MatrixXd o = Y2.row(l).transpose() * Y2.row(l);
    B2.col(l) = Eigen::Map<const VectorXd>(o.data(), pc * pc);
  }
  return Wz.cwiseProduct(A2.transpose() * (theta_ * B2)).sum();
}

// ---------------------------------------------------------------------------------------------
// Roundoff noise

namespace {

void fwl_check_noise_options(const RoundoffNoiseOptions& o, const char* who,
                             bool worst_case_allowed) {
  if (!(o.quantization_step > 0.0) || !std::isfinite(o.quantization_step)) {
    throw InvalidArgument(std::string(who) +
                          ": RoundoffNoiseOptions.quantization_step must be finite and > 0");
  }
  if (o.scaling == DynamicRangeScaling::WorstCase && !worst_case_allowed) {
    throw InvalidArgument(std::string(who) +
                          ": RoundoffNoiseOptions.scaling = WorstCase does not apply (the worst-"
                          "case peak gain is not differentiable in T; roundoff_noise takes it)");
  }
}

// Worst-case scale factors: the guaranteed upper bound on max_k |x_c,i(k)| for |r_j| <= 1, the
// row sums of the WCPG enclosure from r to the controller states (synthesis/wcpg.hpp).
VectorXd fwl_worst_case_scaling(const FwlParts& f, double h, const char* who) {
  const Index n = f.A.rows(), nc = f.nc;
  MatrixXd C = MatrixXd::Zero(nc, n);
  C.rightCols(nc).setIdentity();
  WcpgOptions wo;
  wo.epsilon = 1e-6;
  const WcpgResult w = wcpg(StateSpace(f.A, f.BR, C, MatrixXd::Zero(nc, f.BR.cols()), h), wo);
  VectorXd s = w.upper.rowwise().sum();
  for (Index i = 0; i < nc; ++i) {
    if (w.status == WcpgStatus::Undefined || !std::isfinite(s[i])) {
      throw NumericalError(std::string(who) + ": worst-case scaling: no finite peak gain bound (" +
                           w.reason + ")");
    }
    if (!(s[i] > 0.0)) {
      throw NumericalError(std::string(who) + ": controller state " + std::to_string(i) +
                           " is not reached by the exogenous input: worst-case scaling is "
                           "undefined");
    }
  }
  return s;
}

// l2 scale factors sqrt(K_ii); NumericalError for a state not excited by r.
VectorXd fwl_l2_scaling(const MatrixXd& K, const char* who) {
  VectorXd s(K.rows());
  for (Index i = 0; i < K.rows(); ++i) {
    if (!(K(i, i) > 0.0)) {
      throw NumericalError(std::string(who) + ": controller state " + std::to_string(i) +
                           " is not excited by the exogenous input (Gramian entry " +
                           std::to_string(K(i, i)) + "): l2 scaling is undefined");
    }
    s[i] = std::sqrt(K(i, i));
  }
  return s;
}

}  // namespace

RoundoffNoise roundoff_noise(const ClosedLoop& loop, const RoundoffNoiseOptions& options) {
  fwl_check_discrete(loop, "roundoff_noise");
  fwl_check_noise_options(options, "roundoff_noise", true);
  const bool scaled = options.scaling != DynamicRangeScaling::None;
  fwl_check_channels(options.channels, scaled, "RoundoffNoiseOptions");
  const FwlParts f = fwl_parts(loop, options.channels);
  const Index m = f.m, nc = f.nc;
  RoundoffNoise out;
  out.noisy_rows = fwl_noisy_rows(loop.X, options.parameter_weighting);
  out.state_scaling = VectorXd::Ones(nc);
  if (!fwl_is_stable(f.A)) {
    out.gain_y = out.gain_u = out.gain = kFwlInf;
    out.power_y = out.power_u = out.power = kFwlInf;
    return out;
  }
  // Row gains at T = I: diag(M1^T Q M1) (+ diag(Nu^T Nu) for u).
  VectorXd gy = VectorXd::Zero(m + nc), gu = f.Nu.colwise().squaredNorm().transpose();
  if (f.A.rows() > 0) {
    gy += (f.M1.transpose() * fwl_obs_gramian(f.A, f.Cy) * f.M1).diagonal();
    gu += (f.M1.transpose() * fwl_obs_gramian(f.A, f.Cu) * f.M1).diagonal();
  }
  if (scaled && nc > 0) {
    if (options.scaling == DynamicRangeScaling::L2) {
      const MatrixXd P = fwl_ctrb_gramian(f.A, f.BR);
      out.state_scaling = fwl_l2_scaling(P.bottomRightCorner(nc, nc), "roundoff_noise");
    } else {
      out.state_scaling = fwl_worst_case_scaling(f, loop.sample_time, "roundoff_noise");
    }
    // T = diag(s): (T^T W T)_kk = s_k^2 W_kk.
    const VectorXd s2 = out.state_scaling.cwiseAbs2();
    gy.tail(nc) = gy.tail(nc).cwiseProduct(s2);
    gu.tail(nc) = gu.tail(nc).cwiseProduct(s2);
  }
  out.gain_y = out.noisy_rows.dot(gy);
  out.gain_u = out.noisy_rows.dot(gu);
  out.gain = (options.channels.output_y ? out.gain_y : 0.0) +
             (options.channels.output_u ? out.gain_u : 0.0);
  const double var = options.quantization_step * options.quantization_step / 12.0;
  out.power_y = var * out.gain_y;
  out.power_u = var * out.gain_u;
  out.power = var * out.gain;
  return out;
}

RoundoffNoiseOfTransform::RoundoffNoiseOfTransform(const ClosedLoop& loop,
                                                   const RoundoffNoiseOptions& options) {
  fwl_check_discrete(loop, "RoundoffNoiseOfTransform");
  fwl_check_noise_options(options, "RoundoffNoiseOfTransform", false);
  scaled_ = options.scaling == DynamicRangeScaling::L2;
  fwl_check_channels(options.channels, scaled_, "RoundoffNoiseOptions");
  const FwlParts f = fwl_parts(loop, options.channels);
  const Index m = f.m, nc = f.nc;
  if (!fwl_is_stable(f.A)) {
    throw NumericalError(
        "RoundoffNoiseOfTransform: the closed loop is unstable (spectral radius >= 1): the "
        "noise gain is infinite");
  }
  MatrixXd CL, NL;
  fwl_outputs(f, options.channels, CL, NL);
  MatrixXd G = NL.transpose() * NL;
  if (f.A.rows() > 0) G += f.M1.transpose() * fwl_obs_gramian(f.A, CL) * f.M1;
  const VectorXd rows = fwl_noisy_rows(loop.X, options.parameter_weighting);
  c_ = rows.head(m).dot(G.diagonal().head(m));
  r_ = rows.tail(nc);
  W_ = G.bottomRightCorner(nc, nc);
  K_ = MatrixXd::Identity(nc, nc);
  if (scaled_ && nc > 0) {
    K_ = fwl_ctrb_gramian(f.A, f.BR).bottomRightCorner(nc, nc);
    fwl_l2_scaling(K_, "RoundoffNoiseOfTransform");
  }
}

RoundoffNoiseOfTransform::RoundoffNoiseOfTransform(const StateSpace& controller,
                                                   const RoundoffNoiseOptions& options) {
  if (!controller.is_discrete()) {
    throw InvalidArgument(
        "RoundoffNoiseOfTransform: controller.sample_time must be > 0 (continuous controller: "
        "roundoff noise is a discrete-time model)");
  }
  fwl_check_noise_options(options, "RoundoffNoiseOfTransform", false);
  const FwlChannels def;
  const FwlChannels& ch = options.channels;
  if (ch.input_disturbance != def.input_disturbance ||
      ch.measurement_noise != def.measurement_noise || ch.output_y != def.output_y ||
      ch.output_u != def.output_u) {
    throw InvalidArgument(
        "RoundoffNoiseOfTransform: RoundoffNoiseOptions.channels do not apply to the controller "
        "alone (its input is y, its output u); leave them at their defaults");
  }
  scaled_ = options.scaling == DynamicRangeScaling::L2;
  const Index nc = controller.order();
  if (!fwl_is_stable(controller.A())) {
    throw NumericalError(
        "RoundoffNoiseOfTransform: the controller is unstable (spectral radius >= 1): its "
        "Gramians do not exist");
  }
  c_ = 0.0;
  r_ = fwl_noisy_rows(controller_matrix(controller), options.parameter_weighting).tail(nc);
  W_ = fwl_obs_gramian(controller.A(), controller.C());
  K_ = MatrixXd::Identity(nc, nc);
  if (scaled_ && nc > 0) {
    K_ = fwl_ctrb_gramian(controller.A(), controller.B());
    fwl_l2_scaling(K_, "RoundoffNoiseOfTransform");
  }
}

double RoundoffNoiseOfTransform::value(const Eigen::Ref<const MatrixXd>& T) const {
  return evaluate(T, nullptr);
}

double RoundoffNoiseOfTransform::value_and_gradient(const Eigen::Ref<const MatrixXd>& T,
                                                    MatrixXd& gradient) const {
  return evaluate(T, &gradient);
}

double RoundoffNoiseOfTransform::evaluate(const Eigen::Ref<const MatrixXd>& T,
                                          MatrixXd* grad) const {
  const Index nc = K_.rows();
  const MatrixXd Tinv = similarity_inverse(T, nc, "RoundoffNoiseOfTransform");
  if (nc == 0) {
    if (grad) grad->resize(0, 0);
    return c_;
  }
  const MatrixXd WTm = W_ * T;
  const VectorXd w = T.cwiseProduct(WTm).colwise().sum().transpose();  // (T^T W T)_ii
  if (!scaled_) {
    if (grad) *grad = 2.0 * WTm * r_.asDiagonal();
    return c_ + r_.dot(w);
  }
  const MatrixXd KTi = K_ * Tinv.transpose();  // K T^-T
  const VectorXd k =
      Tinv.transpose().cwiseProduct(KTi).colwise().sum().transpose();  // (T^-1 K T^-T)_ii
  const double total = c_ + r_.cwiseProduct(k).dot(w);
  if (grad) {
    // d/dT: 2 W T diag(r k) - 2 T^-T diag(r w) T^-1 K T^-T.
    *grad = 2.0 * WTm * r_.cwiseProduct(k).asDiagonal() -
            2.0 * Tinv.transpose() * r_.cwiseProduct(w).asDiagonal() * Tinv * KTi;
  }
  return total;
}

double mullis_roberts_gain(const StateSpace& controller) {
  const RoundoffNoiseOfTransform g(controller);
  return g.value(MatrixXd::Identity(controller.order(), controller.order()));
}

double mullis_roberts_minimum(const StateSpace& controller) {
  if (!controller.is_discrete()) {
    throw InvalidArgument(
        "mullis_roberts_minimum: controller.sample_time must be > 0 (continuous controller)");
  }
  const Index n = controller.order();
  if (n == 0) return 0.0;
  if (!fwl_is_stable(controller.A())) {
    throw NumericalError(
        "mullis_roberts_minimum: the controller is unstable (spectral radius >= 1): its "
        "Hankel singular values do not exist");
  }
  const VectorXd sigma = hankel_singular_values(controller);
  const double s = sigma.sum();
  return s * s / static_cast<double>(n);
}

}  // namespace keel
