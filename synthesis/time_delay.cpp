#include "synthesis/time_delay.hpp"
#include "base/numbers.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "base/error.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/nyquist.hpp"
#include "synthesis/riccati.hpp"

namespace keel {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;

namespace {

void require_strictly_proper(const StateSpace& plant, const char* who) {
  if (plant.D().size() != 0 && plant.D().cwiseAbs().maxCoeff() != 0.0) {
    throw InvalidArgument(std::string(who) + ": plant D must be 0");
  }
}

// The delay-augmented model x[k+1] = Phi x + G0 u[k - d] + G1 u[k - d - 1] with `slots` memory
// slots (slot j holds u[k - j]); G1 is used only when slots == d + 1.
StateSpace augmented(const MatrixXd& Phi, const MatrixXd& G0, const MatrixXd& G1, const MatrixXd& C,
                     int d, int slots, double h) {
  const Index n = Phi.rows(), m = G0.cols(), N = n + slots * m;
  MatrixXd A = MatrixXd::Zero(N, N), B = MatrixXd::Zero(N, m);
  A.topLeftCorner(n, n) = Phi;
  if (d == 0) {
    B.topRows(n) = G0;
  } else {
    A.block(0, n + (d - 1) * m, n, m) = G0;
  }
  if (slots == d + 1) A.block(0, n + d * m, n, m) = G1;
  if (slots > 0) B.block(n, 0, m, m).setIdentity();
  for (int j = 1; j < slots; ++j) {
    A.block(n + j * m, n + (j - 1) * m, m, m).setIdentity();
  }
  MatrixXd Cd = MatrixXd::Zero(C.rows(), N);
  Cd.leftCols(n) = C;
  return StateSpace(A, B, Cd, MatrixXd::Zero(C.rows(), m), h);
}

bool stable(double radius) {
  return radius < 1.0;
}

}  // namespace

StateSpace delay_input(const StateSpace& p, int d) {
  if (!p.is_discrete()) throw InvalidArgument("delay_input: plant must be discrete");
  require_strictly_proper(p, "delay_input");
  if (d < 0) throw InvalidArgument("delay_input: d = " + std::to_string(d) + ", expected >= 0");
  if (d == 0) return p;
  return augmented(p.A(), p.B(), MatrixXd::Zero(p.order(), p.inputs()), p.C(), d, d,
                   p.sample_time());
}

StateSpace discretize_with_input_delay(const StateSpace& p, double h, double tau) {
  if (p.is_discrete()) {
    throw InvalidArgument("discretize_with_input_delay: plant must be continuous");
  }
  require_strictly_proper(p, "discretize_with_input_delay");
  if (!(h > 0.0) || !std::isfinite(h)) {
    throw InvalidArgument("discretize_with_input_delay: h = " + std::to_string(h) +
                          ", expected a positive number of seconds");
  }
  if (!(tau >= 0.0) || !std::isfinite(tau)) {
    throw InvalidArgument("discretize_with_input_delay: tau = " + std::to_string(tau) +
                          ", expected a finite delay >= 0 s");
  }
  int d = static_cast<int>(std::floor(tau / h));
  double eps = tau - d * h;
  if (eps >= h * (1.0 - 1e-14)) {  // rounding: tau is a multiple of h
    ++d;
    eps = 0.0;
  }
  const Index n = p.order(), m = p.inputs();
  const StateSpace full = discretize(p, h);
  if (eps <= 1e-14 * h) {
    return augmented(full.A(), full.B(), MatrixXd::Zero(n, m), p.C(), d, d, h);
  }
  // Over [k h, k h + eps) the input is u[k - d - 1], over [k h + eps, (k + 1) h) it is u[k - d].
  const StateSpace first = discretize(p, eps), second = discretize(p, h - eps);
  const MatrixXd G0 = second.B();
  const MatrixXd G1 = second.A() * first.B();
  return augmented(full.A(), G0, G1, p.C(), d, d + 1, h);
}

double closed_loop_spectral_radius(const StateSpace& plant, const StateSpace& controller) {
  const ClosedLoop loop = form_closed_loop(plant, controller);
  const MatrixXd A = loop.A_cl();
  if (A.rows() == 0) return 0.0;
  return A.eigenvalues().cwiseAbs().maxCoeff();
}

namespace {

// sampled_delay_margin of a discrete plant: integer delays only (the loop is defined at its
// samples), scanned up to max_delay_samples; `delay` is the first unstable one.
SampledDelayMargin integer_delay_margin(const StateSpace& plant, const StateSpace& controller,
                                        const DelayMarginOptions& o) {
  const double h = controller.sample_time();
  if (plant.sample_time() != h) {
    throw InvalidArgument(
        "sampled_delay_margin: the discrete plant's sample time is not the controller's");
  }
  SampledDelayMargin r;
  const int d_cap = static_cast<int>(std::floor(o.max_delay_samples));
  for (int d = 0; d <= d_cap; ++d) {
    const Eigen::VectorXcd ev =
        form_closed_loop(delay_input(plant, o.base_delay_samples + d), controller)
            .A_cl()
            .eigenvalues();
    const double rad = ev.size() ? ev.cwiseAbs().maxCoeff() : 0.0;
    r.scan_delay.push_back(d * h);
    r.scan_radius.push_back(rad);
    if (stable(rad)) {
      r.stable_without_delay = true;
      r.integer_margin = d;
      continue;
    }
    if (d > 0) {
      r.within_scan = true;
      r.delay_samples = d;
      r.delay = d * h;
      Index k = 0;
      (ev.array().abs() - 1.0).abs().minCoeff(&k);
      r.critical_eigenvalue = ev[k];
      r.critical_frequency = std::abs(std::arg(ev[k])) / h;
    }
    return r;
  }
  return r;
}

}  // namespace

SampledDelayMargin sampled_delay_margin(const StateSpace& plant, const StateSpace& controller,
                                        const DelayMarginOptions& o) {
  if (!controller.is_discrete()) {
    throw InvalidArgument("sampled_delay_margin: controller must be discrete");
  }
  if (!(o.max_delay_samples > 0.0) || !std::isfinite(o.max_delay_samples)) {
    throw InvalidArgument("DelayMarginOptions.max_delay_samples must be finite and > 0");
  }
  if (o.grid_per_sample < 1)
    throw InvalidArgument("DelayMarginOptions.grid_per_sample must be >= 1");
  if (!(o.tolerance > 0.0)) throw InvalidArgument("DelayMarginOptions.tolerance must be > 0");
  const double h = controller.sample_time();
  if (o.base_delay_samples < 0) {
    throw InvalidArgument("DelayMarginOptions.base_delay_samples must be >= 0");
  }
  if (plant.is_discrete()) return integer_delay_margin(plant, controller, o);
  const double base = o.base_delay_samples * h;
  auto radius = [&](double tau) {
    return closed_loop_spectral_radius(discretize_with_input_delay(plant, h, base + tau),
                                       controller);
  };
  SampledDelayMargin r;
  const double r0 = radius(0.0);
  r.scan_delay.push_back(0.0);
  r.scan_radius.push_back(r0);
  if (!stable(r0)) return r;
  r.stable_without_delay = true;

  const Index points = static_cast<Index>(std::ceil(o.max_delay_samples * o.grid_per_sample));
  const double step = h / o.grid_per_sample;
  double lo = 0.0, hi = -1.0;
  for (Index i = 1; i <= points; ++i) {
    const double tau = std::min(i * step, o.max_delay_samples * h);
    const double rad = radius(tau);
    r.scan_delay.push_back(tau);
    r.scan_radius.push_back(rad);
    if (!stable(rad)) {
      hi = tau;
      break;
    }
    lo = tau;
  }
  const StateSpace plant_d = discretize(plant, h);
  const int d_cap = static_cast<int>(std::floor(o.max_delay_samples));
  r.integer_margin = 0;
  auto integer_stable = [&](int extra) {
    return stable(closed_loop_spectral_radius(delay_input(plant_d, o.base_delay_samples + extra),
                                              controller));
  };
  while (r.integer_margin < d_cap && integer_stable(r.integer_margin + 1)) ++r.integer_margin;
  if (hi < 0.0) return r;  // stable over the whole scan
  r.within_scan = true;
  while (hi - lo > o.tolerance * h) {
    const double mid = 0.5 * (lo + hi);
    (stable(radius(mid)) ? lo : hi) = mid;
  }
  r.delay = hi;
  r.delay_samples = hi / h;
  const ClosedLoop loop =
      form_closed_loop(discretize_with_input_delay(plant, h, base + hi), controller);
  const Eigen::VectorXcd ev = loop.A_cl().eigenvalues();
  Index k = 0;
  (ev.array().abs() - 1.0).abs().minCoeff(&k);
  r.critical_eigenvalue = ev[k];
  r.critical_frequency = std::abs(std::arg(ev[k])) / h;
  return r;
}

PhaseDelayMargin phase_delay_margin(const StateSpace& plant, const StateSpace& controller) {
  const LoopMargins m = siso_margins(plant, controller);
  PhaseDelayMargin r;
  r.closed_loop_stable = m.closed_loop_stable;
  if (!m.closed_loop_stable) {
    r.delay = 0.0;
    return r;
  }
  const double h = plant.sample_time();
  for (double w : m.gain_crossovers) {
    if (!(w > 0.0)) continue;  // |L(0)| = 1: a delay does not change L(0)
    const cd x = h > 0.0 ? std::polar(1.0, w * h) : cd(0.0, w);
    const cd l = loop_transfer(plant, controller, x)(0, 0);
    double phi = std::fmod(std::arg(l) + kPi, 2.0 * kPi);
    if (phi < 0.0) phi += 2.0 * kPi;
    r.crossover_frequencies.push_back(w);
    r.crossover_delays.push_back(phi / w);
    if (phi / w < r.delay) {
      r.delay = phi / w;
      r.frequency = w;
      r.phase = phi;
    }
  }
  return r;
}

MatrixXd kalman_predictor_gain(const StateSpace& p, const Eigen::Ref<const MatrixXd>& W,
                               const Eigen::Ref<const MatrixXd>& V) {
  if (!p.is_discrete()) throw InvalidArgument("kalman_predictor_gain: plant must be discrete");
  const RiccatiSolution s = solve_dare(p.A().transpose(), p.C().transpose(), W, V);
  const MatrixXd& P = s.P;
  return p.A() * P * p.C().transpose() * (p.C() * P * p.C().transpose() + V).inverse();
}

StateSpace DelayPredictor::feedback_part() const {
  const Index p = compensator.inputs() / 2;
  return StateSpace(compensator.A(), compensator.B().leftCols(p), compensator.C(),
                    compensator.D().leftCols(p), compensator.sample_time());
}

DelayPredictor delay_predictor(const StateSpace& plant, const StateSpace& K, int d,
                               const Eigen::Ref<const MatrixXd>& Lg) {
  if (!plant.is_discrete()) throw InvalidArgument("delay_predictor: plant must be discrete");
  require_strictly_proper(plant, "delay_predictor");
  if (d < 0) throw InvalidArgument("delay_predictor: d = " + std::to_string(d) + ", expected >= 0");
  const Index n = plant.order(), m = plant.inputs(), p = plant.outputs(), nc = K.order();
  if (K.inputs() != p || K.outputs() != m) {
    throw InvalidArgument("delay_predictor: controller is " + std::to_string(K.outputs()) + "x" +
                          std::to_string(K.inputs()) + ", expected " + std::to_string(m) + "x" +
                          std::to_string(p) + " (plant inputs x outputs)");
  }
  if (K.sample_time() != plant.sample_time()) {
    throw InvalidArgument("delay_predictor: controller and plant sample times differ");
  }
  if (Lg.rows() != n || Lg.cols() != p) {
    throw InvalidArgument("delay_predictor: observer gain is " + std::to_string(Lg.rows()) + "x" +
                          std::to_string(Lg.cols()) + ", expected " + std::to_string(n) + "x" +
                          std::to_string(p));
  }
  const MatrixXd &A = plant.A(), &B = plant.B(), &C = plant.C();
  const Index N = n + d * m + nc;
  const Index ow = n, oc = n + d * m;  // offsets of w_1 and x_c in q
  // yh = H q: C A^d on xh, C A^{d-1-i} B on w_{d-i}.
  MatrixXd H = MatrixXd::Zero(p, N);
  MatrixXd Ap = MatrixXd::Identity(n, n);  // A^j
  for (int j = 0; j < d; ++j) {
    // w_{j+1} = u[k - j - 1] enters with A^j B.
    H.block(0, ow + j * m, p, m) = C * Ap * B;
    Ap = A * Ap;
  }
  H.leftCols(n) = C * Ap;
  // u = Cu q - D_c r.
  MatrixXd Cu = K.D() * H;
  Cu.block(0, oc, m, nc) += K.C();
  MatrixXd Aq = MatrixXd::Zero(N, N), Bq = MatrixXd::Zero(N, 2 * p);
  Aq.topLeftCorner(n, n) = A - Lg * C;
  Bq.block(0, 0, n, p) = Lg;
  if (d == 0) {
    Aq.topRows(n) += B * Cu;
    Bq.block(0, p, n, p) = -B * K.D();
  } else {
    Aq.block(0, ow + (d - 1) * m, n, m) += B;
    Aq.block(ow, 0, m, N) = Cu;
    Bq.block(ow, p, m, p) = -K.D();
    for (int j = 1; j < d; ++j) Aq.block(ow + j * m, ow + (j - 1) * m, m, m).setIdentity();
  }
  Aq.block(oc, 0, nc, N) = K.B() * H;
  Aq.block(oc, oc, nc, nc) += K.A();
  Bq.block(oc, p, nc, p) = -K.B();
  MatrixXd Dq = MatrixXd::Zero(m, 2 * p);
  Dq.rightCols(p) = -K.D();
  return {StateSpace(Aq, Bq, Cu, Dq, plant.sample_time())};
}

}  // namespace keel
