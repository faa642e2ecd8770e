// Small NLPs with known optima (from the mathematics, not from a solver run) for the solver
// tests, plus variants that misbehave on purpose (NaN, exceptions, slow evaluations).
#pragma once

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "synthesis/eigen.hpp"

#include "solvers/problem.hpp"
#include "solvers/solver.hpp"

namespace keel::testing {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// Rosenbrock f = 100 (x2 - x1^2)^2 + (1 - x1)^2; unique minimizer (1, 1), f* = 0. Start
/// (-1.2, 1). `bounded`: -2 <= x_i <= 2 (the minimizer stays interior).
/// `fault` makes it misbehave once x1 > 0.5 (every path to (1, 1) crosses that line).
class Rosenbrock : public Problem {
 public:
  enum class Fault { None, NaN, Throw, Slow };
  struct Config {
    bool bounded = false;
    bool gradient = true;
    Fault fault = Fault::None;
  };
  Rosenbrock() = default;
  explicit Rosenbrock(Config config) : config_(config) {}

  std::string name() const override { return "rosenbrock"; }
  Eigen::Index dimension() const override { return 2; }
  Eigen::VectorXd lower_bounds() const override {
    return Eigen::VectorXd::Constant(2, config_.bounded ? -2.0 : -kInf);
  }
  Eigen::VectorXd upper_bounds() const override {
    return Eigen::VectorXd::Constant(2, config_.bounded ? 2.0 : kInf);
  }
  std::vector<StartingPoint> starting_points() const override {
    return {{"classic", Eigen::Vector2d(-1.2, 1.0)}};
  }
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    if (x[0] > 0.5) {
      if (config_.fault == Fault::NaN) return std::numeric_limits<double>::quiet_NaN();
      if (config_.fault == Fault::Throw) throw std::runtime_error("rosenbrock exploded");
    }
    if (config_.fault == Fault::Slow) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2);
  }
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    if (!config_.gradient) return Problem::gradient(x);
    Eigen::VectorXd g(2);
    g << -400 * x[0] * (x[1] - x[0] * x[0]) - 2 * (1 - x[0]), 200 * (x[1] - x[0] * x[0]);
    return g;
  }
  ProblemCapabilities capabilities() const override { return {config_.gradient, false, true}; }

 private:
  Config config_;
};

/// Hock-Schittkowski 71: min x1 x4 (x1 + x2 + x3) + x3 s.t. x1 x2 x3 x4 >= 25,
/// x1^2 + x2^2 + x3^2 + x4^2 = 40, 1 <= x <= 5, x0 = (1, 5, 5, 1).
/// f* = 17.0140173 at x* = (1, 4.7429994, 3.8211503, 1.3794082) (Hock & Schittkowski 1981).
class Hs71 : public Problem {
 public:
  static constexpr double kOptimalValue = 17.0140173;
  static Eigen::Vector4d optimum() { return {1.0, 4.7429994, 3.8211503, 1.3794082}; }

  std::string name() const override { return "hs71"; }
  Eigen::Index dimension() const override { return 4; }
  Eigen::VectorXd lower_bounds() const override { return Eigen::VectorXd::Constant(4, 1.0); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::VectorXd::Constant(4, 5.0); }
  std::vector<StartingPoint> starting_points() const override {
    return {{"hs", Eigen::Vector4d(1.0, 5.0, 5.0, 1.0)}};
  }
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
  }
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    Eigen::VectorXd g(4);
    g << x[3] * (2 * x[0] + x[1] + x[2]), x[0] * x[3], x[0] * x[3] + 1, x[0] * (x[0] + x[1] + x[2]);
    return g;
  }
  Eigen::Index constraint_count() const override { return 2; }
  Eigen::VectorXd constraint_lower_bounds() const override { return Eigen::Vector2d(25.0, 40.0); }
  Eigen::VectorXd constraint_upper_bounds() const override { return Eigen::Vector2d(kInf, 40.0); }
  Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return Eigen::Vector2d(x.prod(), x.squaredNorm());
  }
  Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    Eigen::MatrixXd j(2, 4);
    j.row(0) << x[1] * x[2] * x[3], x[0] * x[2] * x[3], x[0] * x[1] * x[3], x[0] * x[1] * x[2];
    j.row(1) = 2.0 * x.transpose();
    return j;
  }
  ProblemCapabilities capabilities() const override { return {true, true, true}; }
};

/// Inequality-only, bounded: min x1 + x2 + x3 s.t. 1 <= x1 x2 x3 <= 100 (two-sided row),
/// x1 <= 0.8 (upper-only row), 0.1 <= x <= 10, x0 = (0.5, 3, 3) (feasible).
/// Optimum: for fixed x1, AM-GM gives x2 = x3 = x1^(-1/2) on x1 x2 x3 = 1, so f = g(x1) =
/// x1 + 2 x1^(-1/2) with g'(x1) = 1 - x1^(-3/2) < 0 for x1 < 1: x1 = 0.8 is active.
/// x* = (0.8, 1/sqrt(0.8), 1/sqrt(0.8)), f* = 0.8 + 2/sqrt(0.8) = 0.8 + sqrt(5).
class ProductConstrained : public Problem {
 public:
  static double optimal_value() { return 0.8 + std::sqrt(5.0); }
  static Eigen::Vector3d optimum() {
    const double s = 1.0 / std::sqrt(0.8);
    return {0.8, s, s};
  }

  std::string name() const override { return "product_constrained"; }
  Eigen::Index dimension() const override { return 3; }
  Eigen::VectorXd lower_bounds() const override { return Eigen::VectorXd::Constant(3, 0.1); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::VectorXd::Constant(3, 10.0); }
  std::vector<StartingPoint> starting_points() const override {
    return {{"feasible", Eigen::Vector3d(0.5, 3.0, 3.0)}};
  }
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override { return x.sum(); }
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>&) const override {
    return Eigen::VectorXd::Ones(3);
  }
  Eigen::Index constraint_count() const override { return 2; }
  Eigen::VectorXd constraint_lower_bounds() const override { return Eigen::Vector2d(1.0, -kInf); }
  Eigen::VectorXd constraint_upper_bounds() const override { return Eigen::Vector2d(100.0, 0.8); }
  Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return Eigen::Vector2d(x.prod(), x[0]);
  }
  Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    Eigen::MatrixXd j(2, 3);
    j << x[1] * x[2], x[0] * x[2], x[0] * x[1], 1.0, 0.0, 0.0;
    return j;
  }
  ProblemCapabilities capabilities() const override { return {true, true, true}; }
};

/// Infeasible: min x1^2 + x2^2 s.t. x1 >= 1 and x1 <= 0 (two constraint rows on x1).
class InfeasibleLinear : public Problem {
 public:
  std::string name() const override { return "infeasible_linear"; }
  Eigen::Index dimension() const override { return 2; }
  std::vector<StartingPoint> starting_points() const override {
    return {{"origin", Eigen::Vector2d(0.3, 0.3)}};
  }
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return x.squaredNorm();
  }
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return 2.0 * x;
  }
  Eigen::Index constraint_count() const override { return 2; }
  Eigen::VectorXd constraint_lower_bounds() const override { return Eigen::Vector2d(1.0, -kInf); }
  Eigen::VectorXd constraint_upper_bounds() const override { return Eigen::Vector2d(kInf, 0.0); }
  Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return Eigen::Vector2d(x[0], x[0]);
  }
  Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>&) const override {
    Eigen::MatrixXd j(2, 2);
    j << 1.0, 0.0, 1.0, 0.0;
    return j;
  }
  ProblemCapabilities capabilities() const override { return {true, true, true}; }
};

/// Checks that a solver refused the problem without evaluating it: status Refused, a message
/// containing `part`, no objective evaluation and a NaN objective.
inline void expect_refused(const SolverResult& r, const std::string& part) {
  EXPECT_EQ(r.status, SolverStatus::Refused) << r.message;
  EXPECT_NE(r.message.find(part), std::string::npos) << r.message;
  EXPECT_EQ(r.objective_evaluations, 0);
  EXPECT_TRUE(std::isnan(r.objective));
}

}  // namespace keel::testing
