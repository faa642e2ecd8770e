#include "synthesis/conversions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "synthesis/schur.hpp"

namespace keel {

StateSpace controllable_companion(const TransferFunction& tf) {
  if (!tf.is_proper()) {
    throw InvalidArgument("controllable_companion: transfer function is improper (num degree " +
                          std::to_string(tf.num().degree()) + " > den degree " +
                          std::to_string(tf.den().degree()) + ")");
  }
  const TransferFunction h = tf.normalized();
  const int n = h.den().degree();
  const std::vector<double>& a = h.den().coefficients();  // a[0] = 1
  std::vector<double> b(n + 1, 0.0);
  const std::vector<double>& nc = h.num().coefficients();
  if (!h.num().is_zero()) {
    std::copy(nc.begin(), nc.end(), b.begin() + (n + 1 - static_cast<int>(nc.size())));
  }
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n, 1);
  Eigen::MatrixXd C(1, n);
  Eigen::MatrixXd D(1, 1);
  D(0, 0) = b[0];
  for (int j = 0; j < n; ++j) {
    A(0, j) = 0.0 - a[j + 1];  // 0.0 - x avoids printing -0 for zero coefficients
    C(0, j) = b[j + 1] - b[0] * a[j + 1];
  }
  for (int i = 1; i < n; ++i) A(i, i - 1) = 1.0;
  if (n > 0) B(0, 0) = 1.0;
  return StateSpace(A, B, C, D, h.sample_time());
}

StateSpace observable_companion(const TransferFunction& tf) {
  const StateSpace c = controllable_companion(tf);
  return StateSpace(c.A().transpose(), c.C().transpose(), c.B().transpose(), c.D(),
                    c.sample_time());
}

namespace {

struct ZerosAndGain {
  Eigen::VectorXcd zeros;
  double gain = 0.0;  // leading coefficient of the numerator for a monic denominator
  bool zero_transfer = false;
};

ZerosAndGain zeros_and_gain(const StateSpace& sys, const char* who) {
  if (!sys.is_siso()) {
    throw InvalidArgument(std::string(who) + ": system has " + std::to_string(sys.outputs()) +
                          " outputs and " + std::to_string(sys.inputs()) +
                          " inputs, expected a SISO system");
  }
  const Eigen::Index n = sys.order();
  ZerosAndGain out;
  // Relative degree r from the Markov parameters h0 = D, h_i = C A^(i-1) B; the numerator of
  // C adj(sI - A) B + D det(sI - A) has degree n - r and leading coefficient h_r.
  const double eps = std::numeric_limits<double>::epsilon();
  const double nA = sys.A().norm(), nB = sys.B().norm(), nC = sys.C().norm();
  Eigen::Index r = -1;
  if (sys.D()(0, 0) != 0.0) {
    r = 0;
    out.gain = sys.D()(0, 0);
  } else {
    Eigen::VectorXd v = sys.B().col(0);  // A^(i-1) B
    double scale = nB;                   // ||A||^(i-1) ||B||
    for (Eigen::Index i = 1; i <= n; ++i) {
      const double h = sys.C().row(0).dot(v);
      if (std::abs(h) > 1e2 * static_cast<double>(n + 1) * eps * nC * scale) {
        r = i;
        out.gain = h;
        break;
      }
      v = sys.A() * v;
      scale *= nA;
    }
  }
  if (r < 0) {
    out.zero_transfer = true;
    return out;
  }
  const Eigen::Index nz = n - r;
  if (nz == 0) return out;
  // Finite eigenvalues of the Rosenbrock pencil; the n - r smallest in modulus are the zeros
  // (the r + 1 (or 0 when D != 0 ... ) infinite ones have beta ~ 0).
  Eigen::MatrixXd P(n + 1, n + 1), E = Eigen::MatrixXd::Zero(n + 1, n + 1);
  P << sys.A(), sys.B(), sys.C(), sys.D();
  E.topLeftCorner(n, n).setIdentity();
  const GeneralizedSchur qz = generalized_schur(P, E);
  std::vector<std::pair<double, std::complex<double>>> cand;
  for (Eigen::Index k = 0; k < n + 1; ++k) {
    const double beta = qz.beta[k];
    if (beta == 0.0) continue;
    const std::complex<double> z = qz.alpha[k] / beta;
    if (!std::isfinite(z.real()) || !std::isfinite(z.imag())) continue;
    cand.emplace_back(std::abs(z), z);
  }
  if (static_cast<Eigen::Index>(cand.size()) < nz) {
    throw NumericalError(std::string(who) + ": found " + std::to_string(cand.size()) +
                         " finite zeros, expected " + std::to_string(nz));
  }
  std::stable_sort(cand.begin(), cand.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  out.zeros.resize(nz);
  for (Eigen::Index k = 0; k < nz; ++k) out.zeros[k] = cand[k].second;
  // Complex zeros must pair up; enforce exact conjugate symmetry of the selected set.
  for (Eigen::Index k = 0; k < nz; ++k) {
    if (std::abs(out.zeros[k].imag()) <= 1e-12 * std::max(1.0, std::abs(out.zeros[k]))) {
      out.zeros[k] = out.zeros[k].real();
    }
  }
  return out;
}

}  // namespace

Eigen::VectorXcd transmission_zeros(const StateSpace& siso) {
  const ZerosAndGain zg = zeros_and_gain(siso, "transmission_zeros");
  return zg.zero_transfer ? Eigen::VectorXcd(0) : zg.zeros;
}

TransferFunction to_transfer_function(const StateSpace& siso) {
  const ZerosAndGain zg = zeros_and_gain(siso, "to_transfer_function");
  const Polynomial den = Polynomial::from_roots(siso.poles());
  if (zg.zero_transfer) return TransferFunction(Polynomial(), den, siso.sample_time());
  return TransferFunction(Polynomial::from_roots(zg.zeros, zg.gain), den, siso.sample_time());
}

}  // namespace keel
