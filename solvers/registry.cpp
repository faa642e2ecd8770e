#include "solvers/registry.hpp"

#include <deque>
#include <mutex>
#include <utility>

#include "base/error.hpp"
#include "solvers/ceres_solver.hpp"
#include "solvers/ipopt_solver.hpp"
#include "solvers/nlopt_solver.hpp"

namespace keel {

namespace {

void append(std::deque<RegisteredSolver>& to, std::vector<RegisteredSolver> from) {
  for (RegisteredSolver& e : from) to.push_back(std::move(e));
}

// The built-in backends, one line each (their order is the order of solver_names()). A deque:
// registering appends without moving the entries, so solver_info's references stay valid.
struct Registry {
  Registry() {
    append(entries, ipopt_solvers());
    append(entries, nlopt_solvers());
    append(entries, ceres_solvers());
  }
  std::mutex mutex;
  std::deque<RegisteredSolver> entries;
};

Registry& registry() {
  static Registry r;
  return r;
}

std::string valid_names(const std::deque<RegisteredSolver>& entries) {
  std::string valid;
  for (const RegisteredSolver& e : entries) valid += (valid.empty() ? "" : ", ") + e.info.name;
  return valid;
}

const RegisteredSolver& find(const std::deque<RegisteredSolver>& entries, const std::string& name) {
  for (const RegisteredSolver& e : entries) {
    if (e.info.name == name) return e;
  }
  throw InvalidArgument("unknown solver '" + name + "'; valid names: " + valid_names(entries));
}

}  // namespace

std::vector<std::string> solver_names() {
  Registry& r = registry();
  const std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> names;
  for (const RegisteredSolver& e : r.entries) names.push_back(e.info.name);
  return names;
}

const SolverInfo& solver_info(const std::string& name) {
  Registry& r = registry();
  const std::lock_guard<std::mutex> lock(r.mutex);
  return find(r.entries, name).info;
}

std::unique_ptr<Solver> make_solver(const std::string& name) {
  SolverFactory make;
  {
    Registry& r = registry();
    const std::lock_guard<std::mutex> lock(r.mutex);
    make = find(r.entries, name).make;
  }
  return make();
}

std::map<std::string, std::string> recommended_options(const std::string& name,
                                                       const Problem& problem) {
  const SolverInfo& info = solver_info(name);
  if (!info.recommended_options) return {};
  return info.recommended_options(problem);
}

namespace {

// Appends an entry whose name is known to match its factory's solver.
void add(RegisteredSolver entry) {
  if (entry.info.name.empty()) throw InvalidArgument("register_solver: the name is empty");
  Registry& r = registry();
  const std::lock_guard<std::mutex> lock(r.mutex);
  for (const RegisteredSolver& e : r.entries) {
    if (e.info.name == entry.info.name) {
      throw InvalidArgument("register_solver: '" + entry.info.name + "' is already registered");
    }
  }
  r.entries.push_back(std::move(entry));
}

}  // namespace

void register_solver(RegisteredSolver entry) {
  if (!entry.make) {
    throw InvalidArgument("register_solver: '" + entry.info.name + "' has no factory");
  }
  const std::string made = entry.make()->name();
  if (made != entry.info.name) {
    throw InvalidArgument("register_solver: '" + entry.info.name + "' makes a solver named '" +
                          made + "'");
  }
  add(std::move(entry));
}

void register_solver(const SolverFactory& make, bool thread_safe) {
  if (!make) throw InvalidArgument("register_solver: no factory");
  const std::unique_ptr<Solver> prototype = make();
  RegisteredSolver entry;
  entry.info.name = prototype->name();
  entry.info.backend = entry.info.name.substr(0, entry.info.name.find(':'));
  entry.info.requirements = prototype->capabilities();
  entry.info.thread_safe = thread_safe;
  entry.make = make;
  add(std::move(entry));
}

}  // namespace keel
