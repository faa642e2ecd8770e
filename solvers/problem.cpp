#include "solvers/problem.hpp"
#include "base/numbers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "base/error.hpp"

namespace keel {

namespace {}

Eigen::VectorXd Problem::lower_bounds() const {
  return Eigen::VectorXd::Constant(dimension(), -kInf);
}
Eigen::VectorXd Problem::upper_bounds() const {
  return Eigen::VectorXd::Constant(dimension(), kInf);
}
Eigen::VectorXd Problem::constraint_lower_bounds() const {
  return Eigen::VectorXd::Constant(constraint_count(), -kInf);
}
Eigen::VectorXd Problem::constraint_upper_bounds() const {
  return Eigen::VectorXd::Zero(constraint_count());
}

Eigen::VectorXd Problem::gradient(const Eigen::Ref<const Eigen::VectorXd>&) const {
  throw InvalidArgument("Problem " + name() +
                        ": no analytic gradient (capabilities().gradient is false)");
}

Eigen::VectorXd Problem::constraints(const Eigen::Ref<const Eigen::VectorXd>&) const {
  if (constraint_count() == 0) return Eigen::VectorXd(0);
  throw InvalidArgument("Problem " + name() + ": constraints() not implemented");
}

Eigen::MatrixXd Problem::constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>&) const {
  if (constraint_count() == 0) return Eigen::MatrixXd(0, dimension());
  throw InvalidArgument("Problem " + name() + ": no constraint Jacobian");
}

DerivativeCheck check_derivatives(const Problem& p, const Eigen::Ref<const Eigen::VectorXd>& x,
                                  double h, double tolerance) {
  const Eigen::Index n = p.dimension();
  if (x.size() != n) {
    throw InvalidArgument("check_derivatives: x has " + std::to_string(x.size()) +
                          " entries, expected " + std::to_string(n) + " (problem dimension)");
  }
  if (!(h > 0.0)) throw InvalidArgument("check_derivatives: step h must be positive");
  const ProblemCapabilities caps = p.capabilities();
  const bool with_c = p.constraint_count() > 0 && caps.constraint_jacobian;
  if (!caps.gradient && !with_c) {
    throw InvalidArgument("check_derivatives: problem " + p.name() +
                          " has no analytic derivatives");
  }
  DerivativeCheck out;
  auto record = [&](double analytic, double fd, Eigen::Index row, Eigen::Index col) {
    const double abs_err = std::abs(analytic - fd);
    const double rel = abs_err / std::max(1.0, std::abs(fd));
    out.max_abs_error = std::max(out.max_abs_error, abs_err);
    if (rel > out.max_rel_error || out.worst_col < 0) {
      out.max_rel_error = std::max(out.max_rel_error, rel);
      out.worst_row = row;
      out.worst_col = col;
    }
  };
  const Eigen::VectorXd g = caps.gradient ? p.gradient(x) : Eigen::VectorXd();
  const Eigen::MatrixXd J = with_c ? p.constraint_jacobian(x) : Eigen::MatrixXd();
  // Entries outside a declared Jacobian structure must be zero.
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> structural;
  if (with_c) {
    const auto pattern = p.constraint_jacobian_structure();
    structural.setConstant(J.rows(), J.cols(), pattern.empty());
    for (const auto& [r, c] : pattern) {
      if (r < 0 || r >= J.rows() || c < 0 || c >= J.cols()) {
        throw InvalidArgument("check_derivatives: problem " + p.name() +
                              " declares Jacobian entry (" + std::to_string(r) + ", " +
                              std::to_string(c) + ") outside its " + std::to_string(J.rows()) +
                              " x " + std::to_string(J.cols()) + " Jacobian");
      }
      structural(r, c) = true;
    }
  }
  Eigen::VectorXd xp = x, xm = x;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double step = h * std::max(1.0, std::abs(x[i]));
    xp[i] = x[i] + step;
    xm[i] = x[i] - step;
    if (caps.gradient) record(g[i], (p.objective(xp) - p.objective(xm)) / (2 * step), -1, i);
    if (with_c) {
      const Eigen::VectorXd dc = (p.constraints(xp) - p.constraints(xm)) / (2 * step);
      for (Eigen::Index r = 0; r < dc.size(); ++r) {
        record(J(r, i), dc[r], r, i);
        if (!structural(r, i) && std::max(std::abs(J(r, i)), std::abs(dc[r])) > tolerance) {
          // Nonzero outside the declared structure: fail, pointing at the entry.
          out.max_rel_error = std::numeric_limits<double>::infinity();
          out.worst_row = r;
          out.worst_col = i;
        }
      }
    }
    xp[i] = x[i];
    xm[i] = x[i];
  }
  out.passed = out.max_rel_error <= tolerance;
  return out;
}

}  // namespace keel
