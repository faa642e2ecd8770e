#include "problems/lqr_tuning.hpp"
#include "base/numbers.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>

#include "base/error.hpp"
#include "synthesis/lyapunov.hpp"
#include "synthesis/riccati.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void require_positive_finite(const VectorXd& v, const char* field) {
  for (Index i = 0; i < v.size(); ++i) {
    if (!(v[i] > 0.0) || !std::isfinite(v[i])) {
      throw InvalidArgument(std::string("LqrWeightTuning: ") + field + "[" + std::to_string(i) +
                            "] must be finite and > 0");
    }
  }
}

double frobenius_inner(const MatrixXd& a, const MatrixXd& b) {
  return a.cwiseProduct(b).sum();
}

}  // namespace

LqrTuningObjective parse_lqr_tuning_objective(const std::string& name) {
  if (name == "psi") return LqrTuningObjective::Psi;
  if (name == "rs" || name == "rr") return LqrTuningObjective::RealRadius;
  throw InvalidArgument("objective: unknown '" + name + "', expected psi or rs");
}

std::string to_string(LqrTuningObjective objective) {
  return objective == LqrTuningObjective::Psi ? "psi" : "rs";
}

// Everything at one x. Derivative rows are d/dx_i for the n + m variables.
struct LqrWeightTuning::Evaluation {
  VectorXd x;
  double f = kNaN;
  VectorXd c = VectorXd::Constant(2, kNaN);
  VectorXd grad;
  MatrixXd jac;
};

LqrWeightTuning::LqrWeightTuning(const StateSpace& plant, const VectorXd& q0, const VectorXd& r0,
                                 const VectorXd& x0, const LqrTuningOptions& options)
    : A_(plant.A()),
      B_(plant.B()),
      q0_(q0),
      r0_(r0),
      x0_(x0),
      options_(options),
      n_(plant.order()),
      m_(plant.inputs()) {
  if (plant.is_discrete()) {
    throw InvalidArgument("LqrWeightTuning: plant must be continuous (sample_time 0)");
  }
  if (n_ == 0 || m_ == 0) throw InvalidArgument("LqrWeightTuning: plant has no states or inputs");
  if (q0.size() != n_ || r0.size() != m_ || x0.size() != n_) {
    throw InvalidArgument("LqrWeightTuning: q0 needs " + std::to_string(n_) + " entries, r0 " +
                          std::to_string(m_) + ", x0 " + std::to_string(n_));
  }
  require_positive_finite(q0, "q0");
  require_positive_finite(r0, "r0");
  if (!x0.allFinite() || x0.norm() == 0.0) {
    throw InvalidArgument("LqrWeightTuning: x0 must be finite and nonzero");
  }
  if (!(options.log_range > 0.0) || !std::isfinite(options.log_range)) {
    throw InvalidArgument("log_range: " + std::to_string(options.log_range) +
                          ", expected a finite number > 0");
  }
  if (!(options.decay_fraction > 0.0 && options.decay_fraction <= 1.0)) {
    throw InvalidArgument("decay_fraction: " + std::to_string(options.decay_fraction) +
                          ", expected a number in (0, 1]");
  }
  if (!(options.cost_margin >= 0.0) || !std::isfinite(options.cost_margin)) {
    throw InvalidArgument("cost_margin: " + std::to_string(options.cost_margin) +
                          ", expected a finite number >= 0 (the allowed cost increase, a "
                          "fraction)");
  }
  if (!std::isnan(options.sigma_min) &&
      (!(options.sigma_min > 0.0) || !std::isfinite(options.sigma_min))) {
    throw InvalidArgument("sigma_min: " + std::to_string(options.sigma_min) +
                          ", expected a finite number > 0 (or none: derived)");
  }
  if (options.fragility.eigenvalue_weighting == EigenvalueWeighting::User) {
    throw InvalidArgument(
        "fragility.eigenvalue_weighting: user weights are not supported by LQR tuning");
  }
  if (options.random_starts < 0 || options.random_starts > kMaxTuningStarts) {
    throw InvalidArgument("starts (--starts): " + std::to_string(options.random_starts) +
                          ", expected 0 to " + std::to_string(kMaxTuningStarts) + " random starts");
  }
  cost0_ = 1.0;  // so that design() reports J itself as cost_ratio until J_0 is known
  nominal_ = design(nominal_point());
  cost0_ = nominal_.cost;
  nominal_.cost_ratio = 1.0;
  sigma_min_ = std::isnan(options.sigma_min) ? -options.decay_fraction * nominal_.spectral_abscissa
                                             : options.sigma_min;
}

std::string LqrWeightTuning::name() const {
  return "lqr-tuning-" + to_string(options_.objective);
}

VectorXd LqrWeightTuning::nominal_point() const {
  VectorXd x(n_ + m_);
  x << q0_.array().log().matrix(), r0_.array().log().matrix();
  return x;
}

VectorXd LqrWeightTuning::lower_bounds() const {
  return nominal_point().array() - options_.log_range;
}

VectorXd LqrWeightTuning::upper_bounds() const {
  return nominal_point().array() + options_.log_range;
}

std::vector<StartingPoint> LqrWeightTuning::starting_points() const {
  std::vector<StartingPoint> s{{"nominal", nominal_point()}};
  std::mt19937 rng(options_.random_seed);
  std::uniform_real_distribution<double> u(-options_.log_range, options_.log_range);
  for (int k = 0; k < options_.random_starts; ++k) {
    VectorXd x = nominal_point();
    for (Index i = 0; i < x.size(); ++i) x[i] += u(rng);
    s.push_back({"random-" + std::to_string(k), x});
  }
  return s;
}

Eigen::VectorXd LqrWeightTuning::constraint_lower_bounds() const {
  return VectorXd::Constant(2, -kInf);
}

Eigen::VectorXd LqrWeightTuning::constraint_upper_bounds() const {
  return Eigen::Vector2d(-sigma_min_, 1.0 + options_.cost_margin);
}

ProblemCapabilities LqrWeightTuning::capabilities() const {
  ProblemCapabilities c;
  c.gradient = true;
  c.constraint_jacobian = true;
  c.smooth = false;  // the spectral abscissa (and r_R) are max functions
  return c;
}

ClosedLoop LqrWeightTuning::closed_loop(const MatrixXd& K) const {
  const StateSpace plant(A_, B_, MatrixXd::Identity(n_, n_), MatrixXd::Zero(n_, m_));
  return form_closed_loop(plant, StateSpace::gain(-K));
}

LqrTunedDesign LqrWeightTuning::design(const Eigen::Ref<const VectorXd>& x) const {
  if (x.size() != n_ + m_) throw InvalidArgument("LqrWeightTuning::design: wrong size of x");
  LqrTunedDesign d;
  d.q = x.head(n_).array().exp();
  d.r = x.tail(m_).array().exp();
  const RiccatiSolution s =
      solve_care(A_, B_, MatrixXd(d.q.asDiagonal()), MatrixXd(d.r.asDiagonal()));
  d.K = s.K;
  d.P = s.P;
  const ClosedLoop loop = closed_loop(d.K);
  const MatrixXd Acl = loop.A_cl();
  d.eigenvalues = Acl.eigenvalues();
  d.spectral_abscissa = d.eigenvalues.real().maxCoeff();
  d.psi_total = psi_total(loop, options_.fragility);
  d.real_radius = real_stability_radius(loop, options_.radius).radius;
  const MatrixXd PK = solve_lyapunov(
      Acl.transpose(), MatrixXd(q0_.asDiagonal()) + d.K.transpose() * r0_.asDiagonal() * d.K);
  d.cost = x0_.dot(PK * x0_);
  d.cost_ratio = d.cost / cost0_;
  return d;
}

const LqrWeightTuning::Evaluation& LqrWeightTuning::evaluate(
    const Eigen::Ref<const VectorXd>& x) const {
  if (x.size() != n_ + m_) {
    throw InvalidArgument("LqrWeightTuning: x has " + std::to_string(x.size()) +
                          " entries, expected " + std::to_string(n_ + m_));
  }
  if (cache_ && cache_->x == x) return *cache_;
  auto e = std::make_shared<Evaluation>();
  e->x = x;
  const Index N = n_, nv = n_ + m_;
  const VectorXd q = x.head(n_).array().exp(), r = x.tail(m_).array().exp();
  const RiccatiSolution s = solve_care(A_, B_, MatrixXd(q.asDiagonal()), MatrixXd(r.asDiagonal()));
  const MatrixXd& K = s.K;
  const MatrixXd Acl = A_ - B_ * K;
  const MatrixXd X = -K;  // the controller parameters of the static loop

  // Eigen-decomposition A_cl = V diag(lambda) W, W = V^-1 (rows: left eigenvectors y_k^H).
  Eigen::EigenSolver<MatrixXd> es(Acl);
  if (es.info() != Eigen::Success) throw NumericalError("LqrWeightTuning: eigensolver failed");
  const VectorXcd lambda = es.eigenvalues();
  const MatrixXcd V = es.eigenvectors();
  const MatrixXcd W = V.partialPivLu().inverse();
  Index rightmost = 0;
  lambda.real().maxCoeff(&rightmost);
  e->c[0] = lambda[rightmost].real();

  // Cost of u = -K x under the nominal weights, J = x0^T P_K x0.
  const MatrixXd Q0 = q0_.asDiagonal(), R0 = r0_.asDiagonal();
  const MatrixXd PK = solve_lyapunov(Acl.transpose(), Q0 + K.transpose() * R0 * K);
  e->c[1] = x0_.dot(PK * x0_) / cost0_;

  // Psi pieces: S_k = a_k b_k^T, a_k = B^T conj(y_k), b_k = x_k (M1 = B, M2 = I).
  const FragilityOptions& fo = options_.fragility;
  const bool psi = options_.objective == LqrTuningObjective::Psi;
  const bool distance = fo.sensitivity_of == SensitivityOf::StabilityDistance;
  const bool multiplicative = fo.perturbation == Perturbation::Multiplicative;
  const MatrixXd mask = parameter_weights(X, fo.parameter_weighting);
  const MatrixXd Gw = multiplicative ? MatrixXd(mask.cwiseProduct(X.cwiseAbs2())) : mask;
  const MatrixXcd a = B_.transpose() * W.transpose();  // column k: a_k
  const MatrixXcd& b = V;                              // column k: b_k
  auto sens = [&](const Eigen::VectorXcd& ak, const Eigen::VectorXcd& bk) -> MatrixXcd {
    MatrixXcd S = ak * bk.transpose();
    if (distance) S = S.real().cast<std::complex<double>>();
    return S;
  };
  VectorXd w = VectorXd::Ones(N);
  double psi_value = kNaN;
  bool psi_defined = true;
  if (psi) {
    const MatrixXcd Vunit = V.colwise().normalized();
    const VectorXd sv = Eigen::JacobiSVD<MatrixXcd>(Vunit).singularValues();
    psi_defined = sv[N - 1] > 0.0 && sv[0] / sv[N - 1] <= fo.max_eigenvector_condition;
    w = eigenvalue_weights(lambda, 0.0, fo);
    psi_value = 0.0;
    for (Index k = 0; k < N; ++k) {
      psi_value += w[k] * frobenius_inner(Gw, sens(a.col(k), b.col(k)).cwiseAbs2());
    }
    e->f = psi_defined ? std::log(psi_value) : kInf;
  }

  // r_R: f = -log r_R = log mu_R(G(j w*)), dmu = <Gamma, dX> with Gamma = Re (G Z^H G)^T.
  MatrixXd Gamma;
  double mu = kNaN;
  if (!psi) {
    const ClosedLoop loop = closed_loop(K);
    // The optimizer sees the frequency scan; design() reports the certified r_R.
    StabilityRadiusOptions scan = options_.radius;
    scan.certify = false;
    const RealStabilityRadius rr = real_stability_radius(loop, scan);
    if (!(rr.radius > 0.0)) {
      e->f = kInf;  // unstable loop (cannot happen for a CARE gain)
    } else if (std::isinf(rr.radius)) {
      e->f = -kInf;
    } else {
      e->f = -std::log(rr.radius);
      const MatrixXcd G = loop_frequency_response(loop, rr.frequency);
      const RealMuGradient g = real_mu_gradient(G);
      mu = g.mu;
      Gamma = (G * g.Z.adjoint() * G).transpose().real();
    }
  }

  // Derivatives, forward mode: one Lyapunov solve per variable.
  {
    e->grad = VectorXd::Constant(nv, kNaN);
    e->jac = MatrixXd::Constant(2, nv, kNaN);
    // Adjoint of the cost: dJ = <2 (R0 K - B^T P_K) Y, dK>, A_cl Y + Y A_cl^T + x0 x0^T = 0.
    const MatrixXd Y = solve_lyapunov(Acl, x0_ * x0_.transpose());
    const MatrixXd cost_gradient = 2.0 * (R0 * K - B_.transpose() * PK) * Y / cost0_;
    // 1 / (lambda_k - lambda_j) off the diagonal, 0 on it.
    MatrixXcd Pi = MatrixXcd::Zero(N, N);
    for (Index k = 0; k < N; ++k)
      for (Index j = 0; j < N; ++j)
        if (j != k) Pi(j, k) = 1.0 / (lambda[k] - lambda[j]);
    const VectorXd rinv = r.cwiseInverse();
    for (Index i = 0; i < nv; ++i) {
      // dQ, dR for x_i = log q_i (or log r_{i-n}): d(e^x) = e^x dx.
      MatrixXd rhs = MatrixXd::Zero(N, N);
      VectorXd dr = VectorXd::Zero(m_);
      if (i < n_) {
        rhs(i, i) = q[i];
      } else {
        dr[i - n_] = r[i - n_];
        rhs = K.transpose() * dr.asDiagonal() * K;
      }
      const MatrixXd dP = solve_lyapunov(Acl.transpose(), rhs);
      const MatrixXd dK = rinv.asDiagonal() * (B_.transpose() * dP - dr.asDiagonal() * K);
      const MatrixXd dX = -dK;
      const MatrixXd E = B_ * dX;  // d A_cl
      const MatrixXcd F = W * E * V;
      e->jac(0, i) = F(rightmost, rightmost).real();
      e->jac(1, i) = frobenius_inner(cost_gradient, dK);
      if (psi && psi_defined) {
        const MatrixXcd FP = F.cwiseProduct(Pi);
        const MatrixXcd dV = V * FP;
        const MatrixXcd dW = -FP * W;
        const MatrixXcd da = B_.transpose() * dW.transpose();
        const MatrixXd dGw = multiplicative ? MatrixXd(2.0 * mask.cwiseProduct(X).cwiseProduct(dX))
                                            : MatrixXd::Zero(m_, N);
        double dpsi = 0.0;
        for (Index k = 0; k < N; ++k) {
          const MatrixXcd S = sens(a.col(k), b.col(k));
          const MatrixXcd dS = sens(da.col(k), b.col(k)) + sens(a.col(k), dV.col(k));
          const MatrixXd S2 = S.cwiseAbs2();
          double dw = 0.0;
          if (fo.eigenvalue_weighting == EigenvalueWeighting::StabilityMargin) {
            const double re = lambda[k].real();
            dw = -2.0 * F(k, k).real() / (re * re * re);
          }
          dpsi += dw * frobenius_inner(Gw, S2) + w[k] * frobenius_inner(dGw, S2) +
                  2.0 * w[k] * frobenius_inner(Gw, (S.conjugate().cwiseProduct(dS)).real());
        }
        e->grad[i] = dpsi / psi_value;
      } else if (!psi && Gamma.size() > 0) {
        e->grad[i] = frobenius_inner(Gamma, dX) / mu;
      }
    }
  }
  cache_ = e;
  return *cache_;
}

double LqrWeightTuning::objective(const Eigen::Ref<const VectorXd>& x) const {
  return evaluate(x).f;
}

VectorXd LqrWeightTuning::gradient(const Eigen::Ref<const VectorXd>& x) const {
  return evaluate(x).grad;
}

VectorXd LqrWeightTuning::constraints(const Eigen::Ref<const VectorXd>& x) const {
  return evaluate(x).c;
}

MatrixXd LqrWeightTuning::constraint_jacobian(const Eigen::Ref<const VectorXd>& x) const {
  return evaluate(x).jac;
}

}  // namespace keel
