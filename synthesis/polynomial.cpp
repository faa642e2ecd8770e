#include "synthesis/polynomial.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "base/error.hpp"
#include "synthesis/schur.hpp"

namespace keel {

Polynomial::Polynomial(std::vector<double> coefficients_descending)
    : c_(std::move(coefficients_descending)) {
  for (std::size_t i = 0; i < c_.size(); ++i) {
    if (!std::isfinite(c_[i])) {
      throw InvalidArgument("Polynomial: coefficient " + std::to_string(i) + " is not finite");
    }
  }
  auto first = std::find_if(c_.begin(), c_.end(), [](double v) { return v != 0.0; });
  c_.erase(c_.begin(), first);
  if (c_.empty()) c_.push_back(0.0);
}

Polynomial Polynomial::from_roots(const Eigen::Ref<const Eigen::VectorXcd>& roots, double leading) {
  std::vector<std::complex<double>> p{leading};
  double scale = std::abs(leading);
  for (Eigen::Index k = 0; k < roots.size(); ++k) {
    const std::complex<double> r = roots[k];
    if (!std::isfinite(r.real()) || !std::isfinite(r.imag())) {
      throw InvalidArgument("Polynomial::from_roots: root " + std::to_string(k) + " is not finite");
    }
    p.push_back(0.0);
    for (std::size_t i = p.size() - 1; i > 0; --i) p[i] -= r * p[i - 1];
    scale *= std::max(1.0, std::abs(r));
  }
  std::vector<double> c(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (std::abs(p[i].imag()) > 1e-8 * scale) {
      throw InvalidArgument(
          "Polynomial::from_roots: complex roots are not closed under conjugation");
    }
    c[i] = p[i].real();
  }
  return Polynomial(std::move(c));
}

std::complex<double> Polynomial::operator()(std::complex<double> s) const {
  std::complex<double> v = 0.0;
  for (double a : c_) v = v * s + a;
  return v;
}

double Polynomial::operator()(double s) const {
  double v = 0.0;
  for (double a : c_) v = v * s + a;
  return v;
}

Eigen::VectorXcd Polynomial::roots() const {
  // Exact zero roots from trailing zero coefficients; the rest from the balanced companion
  // matrix (LAPACK dgeev balances before the QR iteration).
  std::size_t last = c_.size();
  while (last > 1 && c_[last - 1] == 0.0) --last;
  const Eigen::Index zeros_at_origin = static_cast<Eigen::Index>(c_.size() - last);
  const Eigen::Index n = static_cast<Eigen::Index>(last) - 1;
  Eigen::VectorXcd r(n + zeros_at_origin);
  r.tail(zeros_at_origin).setZero();
  if (n <= 0) return r;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index j = 0; j < n; ++j) M(0, j) = -c_[j + 1] / c_[0];
  for (Eigen::Index i = 1; i < n; ++i) M(i, i - 1) = 1.0;
  r.head(n) = lapack_eigenvalues(std::move(M), "Polynomial::roots");
  return r;
}

Polynomial Polynomial::operator+(const Polynomial& other) const {
  const std::size_t n = std::max(c_.size(), other.c_.size());
  std::vector<double> c(n, 0.0);
  for (std::size_t i = 0; i < c_.size(); ++i) c[n - c_.size() + i] += c_[i];
  for (std::size_t i = 0; i < other.c_.size(); ++i) c[n - other.c_.size() + i] += other.c_[i];
  return Polynomial(std::move(c));
}

Polynomial Polynomial::operator-(const Polynomial& other) const {
  return *this + other * -1.0;
}

Polynomial Polynomial::operator*(const Polynomial& other) const {
  std::vector<double> c(c_.size() + other.c_.size() - 1, 0.0);
  for (std::size_t i = 0; i < c_.size(); ++i) {
    for (std::size_t j = 0; j < other.c_.size(); ++j) c[i + j] += c_[i] * other.c_[j];
  }
  return Polynomial(std::move(c));
}

Polynomial Polynomial::operator*(double k) const {
  std::vector<double> c = c_;
  for (double& v : c) v *= k;
  return Polynomial(std::move(c));
}

}  // namespace keel
