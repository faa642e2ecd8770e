#include "synthesis/state_space.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "base/error.hpp"

namespace keel {

namespace {

std::string shape(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

void require_finite(const Eigen::MatrixXd& M, const char* name) {
  for (Eigen::Index j = 0; j < M.cols(); ++j) {
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      if (!std::isfinite(M(i, j))) {
        throw InvalidArgument(std::string("StateSpace: ") + name + "(" + std::to_string(i) + "," +
                              std::to_string(j) + ") is not finite");
      }
    }
  }
}

void require_same_sample_time(double a, double b, const char* who) {
  if (a != b) {
    throw InvalidArgument(std::string(who) + ": sample times differ (" + std::to_string(a) +
                          " vs " + std::to_string(b) + ")");
  }
}

}  // namespace

StateSpace::StateSpace(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C, Eigen::MatrixXd D,
                       double sample_time)
    : A_(std::move(A)),
      B_(std::move(B)),
      C_(std::move(C)),
      D_(std::move(D)),
      sample_time_(sample_time) {
  const Eigen::Index n = A_.rows();
  if (A_.cols() != n) {
    throw InvalidArgument("StateSpace: A is " + shape(A_) + ", expected a square matrix");
  }
  if (B_.rows() != n) {
    throw InvalidArgument("StateSpace: B is " + shape(B_) + ", expected " + std::to_string(n) +
                          " rows (the order of A)");
  }
  if (C_.cols() != n) {
    throw InvalidArgument("StateSpace: C is " + shape(C_) + ", expected " + std::to_string(n) +
                          " columns (the order of A)");
  }
  if (D_.rows() != C_.rows() || D_.cols() != B_.cols()) {
    throw InvalidArgument("StateSpace: D is " + shape(D_) + ", expected " +
                          std::to_string(C_.rows()) + "x" + std::to_string(B_.cols()) +
                          " (rows of C x columns of B)");
  }
  require_finite(A_, "A");
  require_finite(B_, "B");
  require_finite(C_, "C");
  require_finite(D_, "D");
  if (!std::isfinite(sample_time_) || sample_time_ < 0.0) {
    throw InvalidArgument("StateSpace: sample_time is " + std::to_string(sample_time_) +
                          ", expected 0 (continuous) or a positive period in seconds");
  }
}

StateSpace StateSpace::gain(const Eigen::Ref<const Eigen::MatrixXd>& D, double sample_time) {
  return StateSpace(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, D.cols()),
                    Eigen::MatrixXd(D.rows(), 0), D, sample_time);
}

Eigen::VectorXcd StateSpace::poles() const {
  if (order() == 0) return Eigen::VectorXcd(0);
  return Eigen::EigenSolver<Eigen::MatrixXd>(A_, false).eigenvalues();
}

bool is_stable_eigenvalue(std::complex<double> lambda, double sample_time) {
  return sample_time > 0.0 ? std::abs(lambda) < 1.0 : lambda.real() < 0.0;
}

bool StateSpace::is_stable() const {
  const Eigen::VectorXcd p = poles();
  for (Eigen::Index k = 0; k < p.size(); ++k) {
    if (!is_stable_eigenvalue(p[k], sample_time_)) return false;
  }
  return true;
}

Eigen::MatrixXcd StateSpace::evaluate(std::complex<double> s) const {
  const Eigen::Index n = order();
  Eigen::MatrixXcd G = D_.cast<std::complex<double>>();
  if (n == 0) return G;
  Eigen::MatrixXcd M = -A_.cast<std::complex<double>>();
  M.diagonal().array() += s;
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(M);
  const double rcond = lu.rcond();
  if (!(rcond >
        10.0 * std::numeric_limits<double>::epsilon())) {  // singular, not just ill-conditioned
    throw NumericalError("StateSpace::evaluate: s = (" + std::to_string(s.real()) + ", " +
                         std::to_string(s.imag()) + ") is numerically a pole (rcond " +
                         std::to_string(rcond) + ")");
  }
  G += C_.cast<std::complex<double>>() * lu.solve(B_.cast<std::complex<double>>());
  return G;
}

Eigen::MatrixXcd StateSpace::frequency_response(double w) const {
  const std::complex<double> jw(0.0, w);
  return evaluate(is_discrete() ? std::exp(jw * sample_time_) : jw);
}

StateSpace series(const StateSpace& first, const StateSpace& second) {
  require_same_sample_time(first.sample_time(), second.sample_time(), "series");
  if (second.inputs() != first.outputs()) {
    throw InvalidArgument("series: second has " + std::to_string(second.inputs()) +
                          " inputs, expected " + std::to_string(first.outputs()) +
                          " (outputs of first)");
  }
  const Eigen::Index n1 = first.order(), n2 = second.order();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  A.topLeftCorner(n1, n1) = first.A();
  A.bottomLeftCorner(n2, n1) = second.B() * first.C();
  A.bottomRightCorner(n2, n2) = second.A();
  Eigen::MatrixXd B(n1 + n2, first.inputs());
  B << first.B(), second.B() * first.D();
  Eigen::MatrixXd C(second.outputs(), n1 + n2);
  C << second.D() * first.C(), second.C();
  return StateSpace(A, B, C, second.D() * first.D(), first.sample_time());
}

StateSpace parallel(const StateSpace& a, const StateSpace& b) {
  require_same_sample_time(a.sample_time(), b.sample_time(), "parallel");
  if (a.inputs() != b.inputs() || a.outputs() != b.outputs()) {
    throw InvalidArgument("parallel: b is " + std::to_string(b.outputs()) + "x" +
                          std::to_string(b.inputs()) + " (outputs x inputs), expected " +
                          std::to_string(a.outputs()) + "x" + std::to_string(a.inputs()));
  }
  const Eigen::Index n1 = a.order(), n2 = b.order();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  A.topLeftCorner(n1, n1) = a.A();
  A.bottomRightCorner(n2, n2) = b.A();
  Eigen::MatrixXd B(n1 + n2, a.inputs());
  B << a.B(), b.B();
  Eigen::MatrixXd C(a.outputs(), n1 + n2);
  C << a.C(), b.C();
  return StateSpace(A, B, C, a.D() + b.D(), a.sample_time());
}

StateSpace feedback(const StateSpace& forward, const StateSpace& back, int sign) {
  require_same_sample_time(forward.sample_time(), back.sample_time(), "feedback");
  if (sign != 1 && sign != -1) {
    throw InvalidArgument("feedback: sign is " + std::to_string(sign) + ", expected +1 or -1");
  }
  if (back.inputs() != forward.outputs() || back.outputs() != forward.inputs()) {
    throw InvalidArgument("feedback: back is " + std::to_string(back.outputs()) + "x" +
                          std::to_string(back.inputs()) + " (outputs x inputs), expected " +
                          std::to_string(forward.inputs()) + "x" +
                          std::to_string(forward.outputs()));
  }
  // y = Cf xf + Df e, e = r + s (Cb xb + Db y), xb' = Ab xb + Bb y.
  // (I - s Df Db) y = Cf xf + s Df Cb xb + Df r.
  const double s = sign;
  const Eigen::Index p = forward.outputs(), n1 = forward.order(), n2 = back.order();
  const Eigen::MatrixXd E = Eigen::MatrixXd::Identity(p, p) - s * forward.D() * back.D();
  Eigen::FullPivLU<Eigen::MatrixXd> lu(E);
  if (!lu.isInvertible() || lu.rcond() < 1e3 * std::numeric_limits<double>::epsilon()) {
    throw NumericalError("feedback: I - sign * Df * Db is singular (ill-posed algebraic loop)");
  }
  Eigen::MatrixXd Cy(p, n1 + n2);  // y = Cy x + Dy r
  Cy << forward.C(), s * forward.D() * back.C();
  Cy = lu.solve(Cy);
  const Eigen::MatrixXd Dy = lu.solve(forward.D());
  // e = r + s (Cb xb + Db y)
  Eigen::MatrixXd Ce(forward.inputs(), n1 + n2);
  Ce.setZero();
  Ce.rightCols(n2) = s * back.C();
  Ce += s * back.D() * Cy;
  const Eigen::MatrixXd De =
      Eigen::MatrixXd::Identity(forward.inputs(), forward.inputs()) + s * back.D() * Dy;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  A.topLeftCorner(n1, n1) = forward.A();
  A.bottomRightCorner(n2, n2) = back.A();
  A.topRows(n1) += forward.B() * Ce;
  A.bottomRows(n2) += back.B() * Cy;
  Eigen::MatrixXd B(n1 + n2, forward.inputs());
  B << forward.B() * De, back.B() * Dy;
  return StateSpace(A, B, Cy, Dy, forward.sample_time());
}

}  // namespace keel
