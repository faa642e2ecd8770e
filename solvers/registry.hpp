// Solvers by name (CasADi-style): "ipopt", "nlopt:<algorithm>", "ceres:<direction>".
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "solvers/solver.hpp"

namespace keel {

/// Every registered name, in registry order: "ipopt", "nlopt:lbfgs", "nlopt:slsqp",
/// "nlopt:mma", "nlopt:ccsaq", "nlopt:bobyqa", "nlopt:cobyla", "nlopt:neldermead",
/// "nlopt:sbplx", "nlopt:isres", "nlopt:direct_l", "ceres:lbfgs", "ceres:bfgs", "ceres:ncg".
std::vector<std::string> solver_names();

/// A new solver for `name` (one of solver_names()). Throws InvalidArgument, listing the valid
/// names, for an unknown name.
std::unique_ptr<Solver> make_solver(const std::string& name);

}  // namespace keel
