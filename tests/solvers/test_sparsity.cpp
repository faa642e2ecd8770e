// Declared constraint-Jacobian structure: Ipopt uses only those entries and reaches the known
// optimum; the derivative checker rejects a structure that omits a nonzero entry.
#include <gtest/gtest.h>

#include <cmath>

#include "require_solvers.hpp"
#include "solvers/problem.hpp"
#include "solvers/registry.hpp"

namespace keel {
namespace {

// min (x0 - 2)^2 + (x1 - 2)^2 + x2^2  s.t.  x0^2 <= 1,  x1 + x2 >= 3.
// KKT: x0 = 1 (x0^2 <= 1 active); min (x1 - 2)^2 + x2^2 on x1 + x2 = 3
// gives x1 - 2 = x2, so x1 = 2.5, x2 = 0.5; f* = 1 + 0.25 + 0.25 = 1.5.
class SparseConstraints : public Problem {
 public:
  explicit SparseConstraints(bool honest) : honest_(honest) {}
  std::string name() const override { return "sparse-constraints"; }
  Eigen::Index dimension() const override { return 3; }
  std::vector<StartingPoint> starting_points() const override {
    return {{"zero", Eigen::Vector3d(0.5, 0.0, 0.0)}};
  }
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return std::pow(x[0] - 2, 2) + std::pow(x[1] - 2, 2) + x[2] * x[2];
  }
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return Eigen::Vector3d(2 * (x[0] - 2), 2 * (x[1] - 2), 2 * x[2]);
  }
  Eigen::Index constraint_count() const override { return 2; }
  Eigen::VectorXd constraint_lower_bounds() const override {
    return Eigen::Vector2d(-INFINITY, 3.0);
  }
  Eigen::VectorXd constraint_upper_bounds() const override {
    return Eigen::Vector2d(1.0, INFINITY);
  }
  Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return Eigen::Vector2d(x[0] * x[0], x[1] + x[2]);
  }
  Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2, 3);
    J(0, 0) = 2 * x[0];
    J(1, 1) = J(1, 2) = 1.0;
    return J;
  }
  std::vector<std::pair<Eigen::Index, Eigen::Index>> constraint_jacobian_structure()
      const override {
    if (honest_) return {{0, 0}, {1, 1}, {1, 2}};
    return {{0, 0}, {1, 1}};  // omits (1, 2)
  }
  ProblemCapabilities capabilities() const override { return {true, true, true}; }

 private:
  bool honest_;
};

TEST(solvers, IpoptUsesTheDeclaredJacobianStructure) {
  KEEL_REQUIRE_SOLVERS("ipopt");
  const SparseConstraints problem(true);
  const Eigen::VectorXd x0 = problem.starting_points()[0].x;
  EXPECT_TRUE(check_derivatives(problem, x0).passed);
  const SolverResult r = make_solver("ipopt")->solve(problem, x0, {});
  ASSERT_TRUE(r.converged()) << r.message;
  EXPECT_LT((r.x - Eigen::Vector3d(1.0, 2.5, 0.5)).norm(), 1e-6);
  EXPECT_NEAR(r.objective, 1.5, 1e-6);  // interior point: within its tolerances
}

TEST(solvers, DerivativeCheckRejectsAStructureThatOmitsANonzero) {
  const SparseConstraints problem(false);
  const DerivativeCheck c = check_derivatives(problem, problem.starting_points()[0].x);
  EXPECT_FALSE(c.passed);
  EXPECT_EQ(c.worst_row, 1);
  EXPECT_EQ(c.worst_col, 2);
}

}  // namespace
}  // namespace keel
