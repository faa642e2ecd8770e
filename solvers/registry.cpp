#include "solvers/registry.hpp"

#include <functional>
#include <utility>

#include "solvers/ceres_solver.hpp"
#include "solvers/ipopt_solver.hpp"
#include "solvers/nlopt_solver.hpp"
#include "synthesis/error.hpp"

namespace keel {

namespace {

using Factory = std::function<std::unique_ptr<Solver>()>;

// One line per solver; the order is the order of solver_names().
const std::vector<std::pair<std::string, Factory>>& registry() {
  static const std::vector<std::pair<std::string, Factory>> entries = [] {
    std::vector<std::pair<std::string, Factory>> e;
    e.emplace_back("ipopt", [] { return std::make_unique<IpoptSolver>(); });
    for (NloptAlgorithm a :
         {NloptAlgorithm::Lbfgs, NloptAlgorithm::Slsqp, NloptAlgorithm::Mma, NloptAlgorithm::Ccsaq,
          NloptAlgorithm::Bobyqa, NloptAlgorithm::Cobyla, NloptAlgorithm::NelderMead,
          NloptAlgorithm::Sbplx, NloptAlgorithm::Isres, NloptAlgorithm::DirectL}) {
      e.emplace_back("nlopt:" + nlopt_algorithm_key(a),
                     [a] { return std::make_unique<NloptSolver>(a); });
    }
    for (CeresDirection d : {CeresDirection::Lbfgs, CeresDirection::Bfgs,
                             CeresDirection::NonlinearConjugateGradient}) {
      e.emplace_back(CeresSolver(d).name(), [d] { return std::make_unique<CeresSolver>(d); });
    }
    return e;
  }();
  return entries;
}

}  // namespace

std::vector<std::string> solver_names() {
  std::vector<std::string> names;
  for (const auto& [name, factory] : registry()) names.push_back(name);
  return names;
}

std::unique_ptr<Solver> make_solver(const std::string& name) {
  for (const auto& [registered, factory] : registry()) {
    if (registered == name) return factory();
  }
  std::string valid;
  for (const auto& n : solver_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw InvalidArgument("make_solver: unknown solver '" + name + "'; valid names: " + valid);
}

}  // namespace keel
