#include "synthesis/implicit_form.hpp"

#include <cmath>
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "base/error.hpp"

namespace keel {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

std::string sif_shape(const MatrixXd& m) {
  return std::to_string(m.rows()) + " x " + std::to_string(m.cols());
}

void sif_expect_shape(const Eigen::Ref<const MatrixXd>& m, Index rows, Index cols,
                      const char* name) {
  if (m.rows() != rows || m.cols() != cols) {
    throw InvalidArgument(std::string("implicit form: ") + name + " is " + sif_shape(m) +
                          ", expected " + std::to_string(rows) + " x " + std::to_string(cols));
  }
  if (!m.allFinite()) {
    throw InvalidArgument(std::string("implicit form: ") + name + " has a non-finite entry");
  }
}

bool sif_power_of_two(double v) {
  int e = 0;
  return v != 0.0 && std::isfinite(v) && std::abs(std::frexp(v, &e)) == 0.5;
}

// J^-1 B for the unit lower triangular J (empty J: B has no rows).
MatrixXd sif_solve_j(const MatrixXd& J, const MatrixXd& B) {
  if (J.rows() == 0) return B;
  return J.triangularView<Eigen::UnitLower>().solve(B);
}

// Ascending coefficients of prod (1 - g_i q) times c q^k, length n + 1.
VectorXd sif_rho_basis(const VectorXd& gamma, const VectorXd& delta, Index k) {
  const Index n = gamma.size();
  VectorXd c = VectorXd::Zero(n + 1);
  double scale = 1.0;
  for (Index i = 0; i < k; ++i) scale *= delta[i];
  c[k] = scale;
  for (Index i = k; i < n; ++i) {  // multiply by (1 - gamma_i q)
    for (Index j = n; j > 0; --j) c[j] -= gamma[i] * c[j - 1];
  }
  return c;
}

}  // namespace

MatrixXd ImplicitForm::Z() const {
  const Index l = intermediates(), n = states(), m = outputs(), p = inputs();
  MatrixXd z(l + n + m, l + n + p);
  z << -J, M, N, K, P, Q, L, R, S;
  return z;
}

ImplicitForm ImplicitForm::with_z(const Eigen::Ref<const MatrixXd>& z) const {
  const Index l = intermediates(), n = states(), m = outputs(), p = inputs();
  sif_expect_shape(z, l + n + m, l + n + p, "Z");
  ImplicitForm f = *this;
  f.J = -z.block(0, 0, l, l);
  f.M = z.block(0, l, l, n);
  f.N = z.block(0, l + n, l, p);
  f.K = z.block(l, 0, n, l);
  f.P = z.block(l, l, n, n);
  f.Q = z.block(l, l + n, n, p);
  f.L = z.block(l + n, 0, m, l);
  f.R = z.block(l + n, l, m, n);
  f.S = z.block(l + n, l + n, m, p);
  validate_implicit_form(f);
  return f;
}

StateSpace ImplicitForm::state_space() const {
  validate_implicit_form(*this);
  const MatrixXd JM = sif_solve_j(J, M), JN = sif_solve_j(J, N);
  return StateSpace(K * JM + P, K * JN + Q, L * JM + R, L * JN + S, sample_time);
}

void ImplicitForm::parameter_map(MatrixXd& Y1, MatrixXd& Y2) const {
  const Index l = intermediates(), n = states(), m = outputs(), p = inputs();
  // Y1 = [[L; K] J^-1, E], E taking Z's rows (x, u) to X's rows (u, x).
  Y1 = MatrixXd::Zero(m + n, l + n + m);
  if (l > 0) {  // [L; K] J^-1 = (J^-T [L; K]^T)^T (no comma initializer into an empty LK)
    MatrixXd LK(m + n, l);
    LK.topRows(m) = L;
    LK.bottomRows(n) = K;
    Y1.leftCols(l) =
        J.transpose().triangularView<Eigen::UnitUpper>().solve(LK.transpose()).transpose();
  }
  Y1.block(0, l + n, m, m).setIdentity();
  Y1.block(m, l, n, n).setIdentity();
  // Y2 = [J^-1 [N M]; F], F taking Z's columns (x, e) to X's columns (e, x).
  Y2 = MatrixXd::Zero(l + n + p, p + n);
  if (l > 0) {
    MatrixXd NM(l, p + n);
    NM.leftCols(p) = N;
    NM.rightCols(n) = M;
    Y2.topRows(l) = sif_solve_j(J, NM);
  }
  Y2.block(l, p, n, n).setIdentity();
  Y2.block(l + n, 0, p, p).setIdentity();
}

void validate_implicit_form(const ImplicitForm& f) {
  const Index l = f.J.rows(), n = f.P.rows(), m = f.S.rows(), p = f.S.cols();
  sif_expect_shape(f.J, l, l, "J");
  sif_expect_shape(f.M, l, n, "M");
  sif_expect_shape(f.N, l, p, "N");
  sif_expect_shape(f.K, n, l, "K");
  sif_expect_shape(f.P, n, n, "P");
  sif_expect_shape(f.Q, n, p, "Q");
  sif_expect_shape(f.L, m, l, "L");
  sif_expect_shape(f.R, m, n, "R");
  sif_expect_shape(f.S, m, p, "S");
  for (Index i = 0; i < l; ++i) {
    if (f.J(i, i) != 1.0) {
      throw InvalidArgument("implicit form: J(" + std::to_string(i) + "," + std::to_string(i) +
                            ") = " + std::to_string(f.J(i, i)) + ", expected 1 (unit diagonal)");
    }
    for (Index j = i + 1; j < l; ++j) {
      if (f.J(i, j) != 0.0) {
        throw InvalidArgument("implicit form: J is not lower triangular (J(" + std::to_string(i) +
                              "," + std::to_string(j) + ") != 0)");
      }
    }
  }
  if (!(f.sample_time > 0.0) || !std::isfinite(f.sample_time)) {
    throw InvalidArgument("implicit form: sample time " + std::to_string(f.sample_time) +
                          ", expected a discrete controller (h > 0)");
  }
  if (f.exact.size() != 0) sif_expect_shape(f.exact, l + n + m, l + n + p, "exact");
}

ImplicitForm state_space_form(const StateSpace& c) {
  if (!c.is_discrete()) {
    throw InvalidArgument("state_space_form: the controller is continuous; expected h > 0");
  }
  const Index n = c.order(), m = c.outputs(), p = c.inputs();
  ImplicitForm f;
  f.structure = "state space";
  f.J = MatrixXd(0, 0);
  f.M = MatrixXd(0, n);
  f.N = MatrixXd(0, p);
  f.K = MatrixXd(n, 0);
  f.L = MatrixXd(m, 0);
  f.P = c.A();
  f.Q = c.B();
  f.R = c.C();
  f.S = c.D();
  f.sample_time = c.sample_time();
  f.exact = MatrixXd::Zero(n + m, n + p);
  return f;
}

ImplicitForm delta_form(const StateSpace& c, double delta) {
  if (!c.is_discrete()) {
    throw InvalidArgument("delta_form: the controller is continuous; expected h > 0");
  }
  if (!(delta > 0.0) || !std::isfinite(delta)) {
    throw InvalidArgument("delta_form: Delta = " + std::to_string(delta) + ", expected > 0");
  }
  const Index n = c.order(), m = c.outputs(), p = c.inputs();
  ImplicitForm f;
  f.structure = "delta";
  f.J = MatrixXd::Identity(n, n);
  f.M = (c.A() - MatrixXd::Identity(n, n)) / delta;
  f.N = c.B() / delta;
  f.K = delta * MatrixXd::Identity(n, n);
  f.P = MatrixXd::Identity(n, n);
  f.Q = MatrixXd::Zero(n, p);
  f.L = MatrixXd::Zero(m, n);
  f.R = c.C();
  f.S = c.D();
  f.sample_time = c.sample_time();
  f.exact = MatrixXd::Zero(2 * n + m, 2 * n + p);
  if (sif_power_of_two(delta)) {
    for (Index i = 0; i < n; ++i) f.exact(n + i, i) = 1.0;  // K = Delta I: shifts
  }
  return f;
}

ImplicitForm dfiit_form(const TransferFunction& tf) {
  const Index n = tf.den().degree();
  ImplicitForm f = rho_dfiit_form(tf, VectorXd::Zero(n), VectorXd::Ones(n));
  f.structure = "DFIIt";
  return f;
}

ImplicitForm rho_dfiit_form(const TransferFunction& tf, const VectorXd& gamma,
                            const VectorXd& delta) {
  if (!tf.is_discrete()) {
    throw InvalidArgument("rho_dfiit_form: the transfer function is continuous; expected h > 0");
  }
  if (!tf.is_proper()) {
    throw InvalidArgument("rho_dfiit_form: the transfer function is improper (deg num " +
                          std::to_string(tf.num().degree()) + " > deg den " +
                          std::to_string(tf.den().degree()) + ")");
  }
  const TransferFunction h = tf.normalized();
  const Index n = h.den().degree();
  if (gamma.size() != n || delta.size() != n) {
    throw InvalidArgument("rho_dfiit_form: gamma has " + std::to_string(gamma.size()) +
                          " and Delta " + std::to_string(delta.size()) + " entries, expected " +
                          std::to_string(n) + " (the denominator's degree)");
  }
  for (Index i = 0; i < n; ++i) {
    if (!std::isfinite(gamma[i]) || !std::isfinite(delta[i]) || delta[i] == 0.0) {
      throw InvalidArgument("rho_dfiit_form: gamma_" + std::to_string(i + 1) + " = " +
                            std::to_string(gamma[i]) + ", Delta_" + std::to_string(i + 1) + " = " +
                            std::to_string(delta[i]) + " (expected finite values, Delta != 0)");
    }
  }
  // In q = z^-1: den = 1 + a_1 q + ... + a_n q^n and num = b_0 + ... + b_n q^n (ascending).
  const std::vector<double>& dc = h.den().coefficients();
  const std::vector<double>& nc = h.num().coefficients();
  VectorXd D(n + 1), Nq = VectorXd::Zero(n + 1);
  for (Index j = 0; j <= n; ++j) D[j] = dc[static_cast<std::size_t>(j)];
  const Index offset = n + 1 - static_cast<Index>(nc.size());
  for (std::size_t j = 0; j < nc.size(); ++j) Nq[offset + static_cast<Index>(j)] = nc[j];
  // Multiplying by prod (1 - gamma_i q): num = sum_k beta_k c_k, den = c_0 + sum_k alpha_k c_k
  // with c_k = (Delta_1 ... Delta_k) q^k prod_{i > k} (1 - gamma_i q), lower triangular in q.
  MatrixXd C(n + 1, n + 1);
  for (Index k = 0; k <= n; ++k) C.col(k) = sif_rho_basis(gamma, delta, k);
  const VectorXd beta = C.triangularView<Eigen::Lower>().solve(Nq);
  VectorXd alpha(n);
  if (n > 0) {
    const VectorXd rhs = (D - C.col(0)).tail(n);
    alpha = C.bottomRightCorner(n, n).triangularView<Eigen::Lower>().solve(rhs);
  }
  if (!beta.allFinite() || !alpha.allFinite()) {
    throw NumericalError("rho_dfiit_form: the coefficients alpha, beta are not finite");
  }
  // t = [u; v_1 .. v_n]: u = x_1 + beta_0 e, v_i = beta_i e - alpha_i u + x_{i+1};
  // x_i(k+1) = gamma_i x_i + Delta_i v_i.
  const Index l = n + 1;
  ImplicitForm f;
  f.structure = "rho-DFIIt";
  f.J = MatrixXd::Identity(l, l);
  f.J.bottomLeftCorner(n, 1) = alpha;
  f.M = MatrixXd::Zero(l, n);
  for (Index i = 0; i < n; ++i) f.M(i, i) = 1.0;  // row 0: x_1; row i: x_{i+1}
  f.N = beta;
  f.K = MatrixXd::Zero(n, l);
  for (Index i = 0; i < n; ++i) f.K(i, i + 1) = delta[i];
  f.P = gamma.asDiagonal();
  f.Q = MatrixXd::Zero(n, 1);
  f.L = MatrixXd::Zero(1, l);
  f.L(0, 0) = 1.0;
  f.R = MatrixXd::Zero(1, n);
  f.S = MatrixXd::Zero(1, 1);
  f.sample_time = h.sample_time();
  f.exact = MatrixXd::Zero(l + n + 1, l + n + 1);
  for (Index i = 0; i < n; ++i) {
    if (sif_power_of_two(delta[i])) f.exact(l + i, i + 1) = 1.0;
  }
  return f;
}

ClosedLoop form_closed_loop(const StateSpace& plant, const ImplicitForm& form) {
  return form_closed_loop(plant, form.state_space());
}

EigenSensitivities form_eigen_sensitivity(const ClosedLoop& loop, const ImplicitForm& form,
                                          const FragilityOptions& options) {
  validate_implicit_form(form);
  if (loop.controller_order != form.states() || loop.X.rows() != form.outputs() + form.states() ||
      loop.X.cols() != form.inputs() + form.states()) {
    throw InvalidArgument("form_eigen_sensitivity: the loop's controller (" + sif_shape(loop.X) +
                          " parameters) is not the form's (" + std::to_string(form.states()) +
                          " states, " + std::to_string(form.inputs()) + " inputs, " +
                          std::to_string(form.outputs()) + " outputs)");
  }
  EigenSensitivities s = closed_loop_eigen_sensitivity(loop, options);
  MatrixXd Y1, Y2;
  form.parameter_map(Y1, Y2);
  s.a = Y1.transpose().cast<std::complex<double>>() * s.a;
  s.b = Y2.cast<std::complex<double>>() * s.b;
  return s;
}

namespace {

FragilityOptions sif_options(const ImplicitForm& form, const FragilityOptions& options) {
  FragilityOptions o = options;
  const MatrixXd Z = form.Z();
  MatrixXd exact = form.exact.size() != 0 ? form.exact : MatrixXd::Zero(Z.rows(), Z.cols());
  if (options.exact_parameters.size() != 0) {
    sif_expect_shape(options.exact_parameters, Z.rows(), Z.cols(), "exact_parameters");
    exact = exact.cwiseMax(options.exact_parameters.cwiseAbs());
  }
  o.exact_parameters = exact;
  return o;
}

}  // namespace

double form_psi_total(const ClosedLoop& loop, const ImplicitForm& form,
                      const FragilityOptions& options) {
  const EigenSensitivities s = form_eigen_sensitivity(loop, form, options);
  if (!s.well_defined) return std::numeric_limits<double>::infinity();
  return psi_terms(s, form.Z(), loop.sample_time, sif_options(form, options)).sum();
}

double form_l2_sensitivity(const ClosedLoop& loop, const ImplicitForm& form,
                           const L2SensitivityOptions& options) {
  if (!(loop.sample_time > 0.0)) {
    throw InvalidArgument(
        "form_l2_sensitivity: continuous loop (the L2 sensitivity is defined for discrete loops)");
  }
  // An unstable loop has infinite norms; any other failure (a nearly singular Stein equation)
  // propagates, as from l2_sensitivity.
  if (loop.A_cl().rows() > 0 && !(loop.A_cl().eigenvalues().cwiseAbs().maxCoeff() < 1.0)) {
    return std::numeric_limits<double>::infinity();
  }
  const L2SensitivityOfTransform s(loop, options);
  MatrixXd Y1, Y2;
  form.parameter_map(Y1, Y2);
  FragilityOptions fo;
  fo.parameter_weighting = options.parameter_weighting;
  const MatrixXd Z = form.Z();
  fo.exact_parameters = form.exact.size() != 0 ? form.exact : MatrixXd::Zero(Z.rows(), Z.cols());
  return s.mapped_value(Y1, Y2, parameter_weights(Z, fo));
}

FwlStability form_fwl_stability_measure(const ClosedLoop& loop, const ImplicitForm& form,
                                        const FragilityOptions& options) {
  return fwl_stability_measure(form_eigen_sensitivity(loop, form, options), form.Z(),
                               loop.sample_time, sif_options(form, options));
}

}  // namespace keel
