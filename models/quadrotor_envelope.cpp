#include "models/quadrotor_envelope.hpp"
#include "base/numbers.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <string>

#include "base/error.hpp"

namespace keel::models {

namespace {

std::string axis_message(const char* what, int axis) {
  std::string msg("GainSchedule: axis ");
  msg += kRotationalNames[static_cast<std::size_t>(axis)];
  msg += ": ";
  msg += what;
  return msg;
}

double spectral_abscissa_of(const Eigen::VectorXcd& ev) {
  double a = -kInf;
  for (Eigen::Index k = 0; k < ev.size(); ++k) a = std::max(a, ev[k].real());
  return a;
}

// Single-loop margins of channel i: loop l_i(s) = K_i (sI - A_i)^-1 B_i with the other
// channels closed, A_i = A - B_-i K_-i.
ChannelMargins channel_margins(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                               const Eigen::MatrixXd& K, Eigen::Index i,
                               const std::vector<double>& w) {
  const Eigen::Index n = A.rows(), m = B.cols();
  Eigen::MatrixXd Ai = A;
  for (Eigen::Index j = 0; j < m; ++j) {
    if (j != i) Ai -= B.col(j) * K.row(j);
  }
  auto loop = [&](double wk) {
    const Eigen::MatrixXcd M = std::complex<double>(0.0, wk) * Eigen::MatrixXcd::Identity(n, n) -
                               Ai.cast<std::complex<double>>();
    const Eigen::VectorXcd x = M.partialPivLu().solve(B.col(i).cast<std::complex<double>>());
    return (K.row(i).cast<std::complex<double>>() * x)(0, 0);
  };
  ChannelMargins c;
  c.alpha = 1.0;  // the limit w -> inf
  c.alpha_frequency = kInf;
  double prev_log_mag = 0.0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    const std::complex<double> l = loop(w[k]);
    const double d = std::abs(1.0 + l);
    if (d < c.alpha) {
      c.alpha = d;
      c.alpha_frequency = w[k];
    }
    const double log_mag = std::log(std::abs(l));
    if (k > 0 && (prev_log_mag >= 0.0) != (log_mag >= 0.0)) {
      // Gain crossover between w[k-1] and w[k]: interpolate log|l| linearly in log w.
      const double t = prev_log_mag / (prev_log_mag - log_mag);
      const double wc = std::exp(std::log(w[k - 1]) + t * (std::log(w[k]) - std::log(w[k - 1])));
      // The smallest phase change (either sign) that moves l(j w_c) onto -1.
      const double pm = 180.0 - std::abs(std::arg(loop(wc))) * 180.0 / std::numbers::pi;
      if (pm < c.phase_margin_deg) {
        c.phase_margin_deg = pm;
        c.crossover_frequency = wc;
      }
    }
    prev_log_mag = log_mag;
  }
  return c;
}

}  // namespace

std::array<double, 6> coupling_terms(const Eigen::MatrixXd& A_rot) {
  if (A_rot.rows() != 6 || A_rot.cols() != 6) {
    throw InvalidArgument("coupling_terms: need the 6 x 6 rotational A");
  }
  std::array<double, 6> c{};
  for (std::size_t k = 0; k < 6; ++k) c[k] = A_rot(kCouplingEntries[k][0], kCouplingEntries[k][1]);
  return c;
}

std::vector<double> envelope_grid(double limit, int points) {
  if (!(limit > 0.0) || !std::isfinite(limit) || points < 3 || points % 2 == 0) {
    throw InvalidArgument(
        "envelope_grid: need a finite limit > 0 and an odd number of points >= 3");
  }
  std::vector<double> v(static_cast<std::size_t>(points));
  const int half = points / 2;
  for (int k = 0; k < points; ++k) {
    v[static_cast<std::size_t>(k)] = limit * static_cast<double>(k - half) / half;
  }
  return v;
}

std::vector<double> log_frequency_grid(double w_min, double w_max, int n) {
  if (!(w_min > 0.0) || !(w_max > w_min) || !std::isfinite(w_max) || n < 2) {
    throw InvalidArgument("log_frequency_grid: need 0 < w_min < w_max < inf and n >= 2");
  }
  std::vector<double> w(static_cast<std::size_t>(n));
  const double a = std::log10(w_min), b = std::log10(w_max);
  for (int k = 0; k < n; ++k) {
    w[static_cast<std::size_t>(k)] = std::pow(10.0, a + (b - a) * k / (n - 1));
  }
  w.front() = w_min;
  w.back() = w_max;
  return w;
}

LoopMargins state_feedback_margins(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                   const Eigen::MatrixXd& K, const Eigen::MatrixXd& R,
                                   const std::vector<double>& w) {
  const Eigen::Index n = A.rows(), m = B.cols();
  if (A.cols() != n || B.rows() != n || K.rows() != m || K.cols() != n || R.rows() != m ||
      R.cols() != m || w.empty()) {
    throw InvalidArgument("state_feedback_margins: inconsistent sizes or empty frequency grid");
  }
  const Eigen::VectorXd r = R.diagonal();
  if ((R - Eigen::MatrixXd(r.asDiagonal())).norm() != 0.0 || !(r.minCoeff() > 0.0)) {
    throw InvalidArgument("state_feedback_margins: R must be diagonal positive definite");
  }
  const Eigen::VectorXd rs = r.cwiseSqrt();
  const Eigen::MatrixXcd Bc = B.cast<std::complex<double>>(), Kc = K.cast<std::complex<double>>();
  LoopMargins out;
  out.alpha = out.alpha_weighted = 1.0;  // the limit w -> inf
  out.alpha_frequency = kInf;
  for (double wk : w) {
    if (!(wk > 0.0)) throw InvalidArgument("state_feedback_margins: frequencies must be > 0");
    const Eigen::MatrixXcd M = std::complex<double>(0.0, wk) * Eigen::MatrixXcd::Identity(n, n) -
                               A.cast<std::complex<double>>();
    const Eigen::MatrixXcd F = Eigen::MatrixXcd::Identity(m, m) + Kc * M.partialPivLu().solve(Bc);
    const double s = Eigen::JacobiSVD<Eigen::MatrixXcd>(F).singularValues()(m - 1);
    if (s < out.alpha) {
      out.alpha = s;
      out.alpha_frequency = wk;
    }
    const Eigen::MatrixXcd Fw = rs.cast<std::complex<double>>().asDiagonal() * F *
                                rs.cwiseInverse().cast<std::complex<double>>().asDiagonal();
    out.alpha_weighted = std::min(out.alpha_weighted,
                                  Eigen::JacobiSVD<Eigen::MatrixXcd>(Fw).singularValues()(m - 1));
  }
  out.gain_margin_low = 1.0 / (1.0 + out.alpha);
  out.gain_margin_high = out.alpha < 1.0 ? 1.0 / (1.0 - out.alpha) : kInf;
  out.phase_margin_deg = 2.0 * std::asin(std::min(out.alpha, 2.0) / 2.0) * 180.0 / std::numbers::pi;
  for (Eigen::Index i = 0; i < m; ++i) out.channels.push_back(channel_margins(A, B, K, i, w));
  return out;
}

EnvelopeSweep sweep_quadrotor_envelope(const QuadrotorParameters& p, const EnvelopeOptions& o) {
  if (o.Q.rows() != 6 || o.Q.cols() != 6 || o.R.rows() != 3 || o.R.cols() != 3) {
    throw InvalidArgument("EnvelopeOptions: Q must be 6 x 6 and R 3 x 3");
  }
  EnvelopeSweep sweep;
  sweep.options = o;
  sweep.frequencies = log_frequency_grid(o.w_min, o.w_max, o.frequencies);
  const std::vector<double> angles = envelope_grid(o.angle_limit, o.points);
  const std::vector<double> rates = envelope_grid(o.rate_limit, o.points);
  const QuadrotorInput u_e = hover_input(p);
  sweep.hover =
      lqr(rotational_subsystem(linearize_quadrotor(QuadrotorState::Zero(), u_e, p)), o.Q, o.R);
  for (int axis = 0; axis < 6; ++axis) {
    for (double value : is_rate_axis(axis) ? rates : angles) {
      EnvelopePoint pt;
      pt.axis = axis;
      pt.value = value;
      pt.X_e = QuadrotorState::Zero();
      pt.X_e[kRotationalStates[static_cast<std::size_t>(axis)]] = value;
      const StateSpace rot = rotational_subsystem(linearize_quadrotor(pt.X_e, u_e, p));
      pt.A = rot.A();
      pt.B = rot.B();
      pt.coupling = coupling_terms(pt.A);
      pt.open_loop_abscissa = spectral_abscissa_of(pt.A.eigenvalues());
      pt.lqr = lqr(rot, o.Q, o.R);
      pt.spectral_abscissa = spectral_abscissa_of(pt.lqr.closed_loop_eigenvalues);
      pt.min_damping = kInf;
      for (Eigen::Index k = 0; k < pt.lqr.closed_loop_eigenvalues.size(); ++k) {
        const std::complex<double> l = pt.lqr.closed_loop_eigenvalues[k];
        pt.min_damping = std::min(pt.min_damping, -l.real() / std::abs(l));
      }
      pt.margins = state_feedback_margins(pt.A, pt.B, pt.lqr.K, o.R, sweep.frequencies);
      pt.hover_gain_abscissa =
          spectral_abscissa_of((pt.A - pt.B * sweep.hover.K).eval().eigenvalues());
      pt.hover_gain_margins =
          state_feedback_margins(pt.A, pt.B, sweep.hover.K, o.R, sweep.frequencies);
      sweep.axes[static_cast<std::size_t>(axis)].push_back(std::move(pt));
    }
  }
  return sweep;
}

Eigen::MatrixXd GainSchedule::axis_gain(int axis, double x) const {
  if (axis < 0 || axis >= 6) throw InvalidArgument("GainSchedule: axis must be 0..5");
  const Axis& a = axes[static_cast<std::size_t>(axis)];
  if (a.values.empty() || a.values.size() != a.K.size()) {
    throw InvalidArgument(axis_message("needs as many gains as values, at least one", axis));
  }
  for (std::size_t k = 0; k < a.K.size(); ++k) {
    if (a.K[k].rows() != 3 || a.K[k].cols() != 6)
      throw InvalidArgument(axis_message("K not 3 x 6", axis));
    if (k > 0 && !(a.values[k] > a.values[k - 1])) {
      throw InvalidArgument(axis_message("values not strictly increasing", axis));
    }
  }
  if (!std::isfinite(x)) throw InvalidArgument(axis_message("non-finite state", axis));
  if (x <= a.values.front()) return a.K.front();
  if (x >= a.values.back()) return a.K.back();
  // a.values[k] <= x < a.values[k + 1]
  const std::size_t k =
      static_cast<std::size_t>(std::upper_bound(a.values.begin(), a.values.end(), x) -
                               a.values.begin()) -
      1;
  const double t = (x - a.values[k]) / (a.values[k + 1] - a.values[k]);
  return (1.0 - t) * a.K[k] + t * a.K[k + 1];
}

Eigen::MatrixXd GainSchedule::gain(const QuadrotorState& X) const {
  if (K_hover.rows() != 3 || K_hover.cols() != 6) {
    throw InvalidArgument("GainSchedule: K_hover must be 3 x 6");
  }
  Eigen::MatrixXd K = K_hover;
  for (int axis = 0; axis < 6; ++axis) {
    if (axes[static_cast<std::size_t>(axis)].values.empty()) continue;
    K += axis_gain(axis, X[kRotationalStates[static_cast<std::size_t>(axis)]]) - K_hover;
  }
  return K;
}

GainSchedule make_gain_schedule(const EnvelopeSweep& sweep) {
  GainSchedule s;
  s.K_hover = sweep.hover.K;
  for (std::size_t axis = 0; axis < 6; ++axis) {
    for (const EnvelopePoint& pt : sweep.axes[axis]) {
      s.axes[axis].values.push_back(pt.value);
      s.axes[axis].K.push_back(pt.lqr.K);
    }
  }
  return s;
}

TrajectoryMetrics trajectory_metrics(const QuadrotorTrajectory& tr, const Eigen::MatrixXd& Q,
                                     const Eigen::MatrixXd& R, const QuadrotorParameters& p) {
  if (tr.t.empty() || tr.X.size() != tr.t.size() || tr.u.size() != tr.t.size() ||
      tr.omega.size() != tr.t.size() || Q.rows() != 6 || Q.cols() != 6 || R.rows() != 3 ||
      R.cols() != 3) {
    throw InvalidArgument("trajectory_metrics: inconsistent trajectory or weights");
  }
  TrajectoryMetrics m;
  m.settling_time_1mrad = tr.settling_time_1mrad;
  m.min_omega_squared = kInf;
  const Eigen::PartialPivLU<Eigen::Matrix4d> mixing(rotor_mixing_matrix(p));
  std::vector<double> cost(tr.t.size()), effort(tr.t.size());
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    const QuadrotorState& X = tr.X[k];
    Eigen::Matrix<double, 6, 1> xr;
    for (std::size_t i = 0; i < 6; ++i) xr[static_cast<Eigen::Index>(i)] = X[kRotationalStates[i]];
    const Eigen::Vector3d v = tr.u[k].tail(3);
    cost[k] = xr.dot(Q * xr) + v.dot(R * v);
    effort[k] = v.squaredNorm();
    m.peak_attitude =
        std::max({m.peak_attitude, std::abs(X[kPhi]), std::abs(X[kTheta]), std::abs(X[kPsi])});
    m.peak_rate =
        std::max({m.peak_rate, std::abs(X[kPhid]), std::abs(X[kThetad]), std::abs(X[kPsid])});
    m.peak_rotor_speed = std::max(m.peak_rotor_speed, tr.omega[k].maxCoeff());
    m.min_omega_squared = std::min(m.min_omega_squared, mixing.solve(tr.u[k]).minCoeff());
  }
  for (std::size_t k = 1; k < tr.t.size(); ++k) {
    const double h = tr.t[k] - tr.t[k - 1];
    m.lqr_cost += 0.5 * h * (cost[k] + cost[k - 1]);
    m.control_effort += 0.5 * h * (effort[k] + effort[k - 1]);
  }
  return m;
}

QuadrotorState attitude_initial_condition(double attitude, double rate) {
  QuadrotorState X = QuadrotorState::Zero();
  for (int i : {kPhi, kTheta, kPsi}) X[i] = attitude;
  for (int i : {kPhid, kThetad, kPsid}) X[i] = rate;
  return X;
}

}  // namespace keel::models
