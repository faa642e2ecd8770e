// The Problem interface: a nonlinear program as the solver backends see it (pagmo/Drake style,
// no solver types here; nothing of keel but base/error.hpp). Minimize f(x) subject to lower <= x <=
// upper and constraint_lower <= c(x) <= constraint_upper.
#pragma once

#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace keel {

/// What a Problem provides; solvers refuse problems that lack what they need.
struct ProblemCapabilities {
  bool gradient = false;             ///< gradient() is implemented (analytic)
  bool constraint_jacobian = false;  ///< constraint_jacobian() is implemented
  bool smooth = true;                ///< f and c are continuously differentiable
};

/// A named starting point.
struct StartingPoint {
  std::string name;
  Eigen::VectorXd x;
};

/// Abstract NLP. Implementations must be thread-compatible: const methods may be called
/// concurrently on distinct objects.
class Problem {
 public:
  virtual ~Problem() = default;

  virtual std::string name() const = 0;
  /// Number of decision variables.
  virtual Eigen::Index dimension() const = 0;
  /// Variable bounds; default: unbounded (-inf, +inf).
  virtual Eigen::VectorXd lower_bounds() const;
  virtual Eigen::VectorXd upper_bounds() const;
  /// Named starting points (at least one).
  virtual std::vector<StartingPoint> starting_points() const = 0;

  /// Objective value at x (size dimension()).
  virtual double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const = 0;
  /// Gradient of the objective; only if capabilities().gradient. Default throws.
  virtual Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const;

  /// Number of general constraints c(x); default 0.
  virtual Eigen::Index constraint_count() const { return 0; }
  virtual Eigen::VectorXd constraint_lower_bounds() const;
  virtual Eigen::VectorXd constraint_upper_bounds() const;
  /// c(x), size constraint_count(). Default throws when constraint_count() > 0.
  virtual Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Dense Jacobian dc/dx (constraint_count() x dimension()). Default throws.
  virtual Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Sparsity pattern of the constraint Jacobian: the (row, column) entries that can be nonzero
  /// (every other entry is zero for every x). Empty (the default) = dense. Solvers with sparse
  /// Jacobians (Ipopt) pass only these entries; check_derivatives verifies the claim.
  virtual std::vector<std::pair<Eigen::Index, Eigen::Index>> constraint_jacobian_structure() const {
    return {};
  }

  virtual ProblemCapabilities capabilities() const { return {}; }

  /// Size of a sensible first step in x for methods that pick one themselves (NLopt's
  /// derivative-free algorithms: `initial_step`, SolverInfo::recommended_options), from the
  /// scale of the variables; NaN (the default) leaves it to the backend's own heuristic.
  virtual double initial_step() const { return std::numeric_limits<double>::quiet_NaN(); }
};

/// Result of comparing analytic derivatives with central finite differences.
struct DerivativeCheck {
  double max_abs_error = 0.0;
  /// max |analytic - fd| / max(1, |fd|) over all entries.
  double max_rel_error = 0.0;
  Eigen::Index worst_row = -1;  ///< constraint row (-1 for the objective)
  Eigen::Index worst_col = -1;  ///< variable index
  bool passed = false;          ///< max_rel_error <= tolerance
};

/// Central differences with step h * max(1, |x_i|) for the objective gradient and, if the problem
/// has constraints with a Jacobian, for every constraint. Errors O(h^2) for smooth problems.
/// With a declared Jacobian structure, an entry outside it that is nonzero in the analytic or the
/// finite-difference Jacobian (|value| > tolerance) fails the check (reported as that entry).
DerivativeCheck check_derivatives(const Problem& problem,
                                  const Eigen::Ref<const Eigen::VectorXd>& x, double h = 1e-6,
                                  double tolerance = 1e-6);

}  // namespace keel
