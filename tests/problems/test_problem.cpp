// The Problem interface and the finite-difference derivative checker.
#include <gtest/gtest.h>

#include <cmath>

#include "base/error.hpp"
#include "solvers/problem.hpp"

namespace keel {
namespace {

// Rosenbrock with one constraint x0^2 + x1^2 <= 2; `wrong` corrupts the gradient on purpose.
class Rosenbrock : public Problem {
 public:
  explicit Rosenbrock(bool wrong = false) : wrong_(wrong) {}
  std::string name() const override { return "rosenbrock"; }
  Eigen::Index dimension() const override { return 2; }
  std::vector<StartingPoint> starting_points() const override {
    return {{"classic", Eigen::Vector2d(-1.2, 1.0)}};
  }
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2);
  }
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    Eigen::VectorXd g(2);
    g << -400 * x[0] * (x[1] - x[0] * x[0]) - 2 * (1 - x[0]), 200 * (x[1] - x[0] * x[0]);
    if (wrong_) g[1] += 1e-3;
    return g;
  }
  Eigen::Index constraint_count() const override { return 1; }
  Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return Eigen::VectorXd::Constant(1, x.squaredNorm() - 2.0);
  }
  Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return 2.0 * x.transpose();
  }
  ProblemCapabilities capabilities() const override { return {true, true, true}; }

 private:
  bool wrong_;
};

TEST(DerivativeCheck, AcceptsCorrectAndFlagsWrongGradients) {
  const Eigen::Vector2d x(-1.2, 1.0);
  const DerivativeCheck ok = check_derivatives(Rosenbrock(), x);
  EXPECT_TRUE(ok.passed);
  EXPECT_LT(ok.max_rel_error, 1e-7);
  const DerivativeCheck bad = check_derivatives(Rosenbrock(true), x);
  EXPECT_FALSE(bad.passed);
  EXPECT_EQ(bad.worst_row, -1);
  EXPECT_EQ(bad.worst_col, 1);
  EXPECT_NEAR(bad.max_abs_error, 1e-3, 1e-6);
  EXPECT_THROW(check_derivatives(Rosenbrock(), Eigen::VectorXd::Zero(3)), InvalidArgument);
}

TEST(Problem, DefaultsAreUnboundedAndRefuseMissingDerivatives) {
  struct Plain : Problem {
    std::string name() const override { return "plain"; }
    Eigen::Index dimension() const override { return 3; }
    std::vector<StartingPoint> starting_points() const override {
      return {{"zero", Eigen::VectorXd::Zero(3)}};
    }
    double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
      return x.squaredNorm();
    }
  } p;
  EXPECT_TRUE(std::isinf(p.lower_bounds()[0]) && p.lower_bounds()[0] < 0);
  EXPECT_TRUE(std::isinf(p.upper_bounds()[2]) && p.upper_bounds()[2] > 0);
  EXPECT_EQ(p.constraints(Eigen::VectorXd::Zero(3)).size(), 0);
  EXPECT_THROW(p.gradient(Eigen::VectorXd::Zero(3)), InvalidArgument);
  EXPECT_THROW(check_derivatives(p, Eigen::VectorXd::Zero(3)), InvalidArgument);
}

}  // namespace
}  // namespace keel
