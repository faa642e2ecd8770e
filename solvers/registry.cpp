#include "solvers/registry.hpp"

#include <deque>
#include <mutex>
#include <utility>

#include "base/error.hpp"
#if KEEL_WITH_CERES
#include "solvers/ceres_solver.hpp"
#endif
#if KEEL_WITH_IPOPT
#include "solvers/ipopt_solver.hpp"
#endif
#if KEEL_WITH_NLOPT
#include "solvers/nlopt_solver.hpp"
#endif

namespace keel {

namespace {

[[maybe_unused]] void append(std::deque<RegisteredSolver>& to, std::vector<RegisteredSolver> from) {
  for (RegisteredSolver& e : from) to.push_back(std::move(e));
}

// The built-in backends, one line each (their order is the order of solver_names()). A deque:
// registering appends without moving the entries, so solver_info's references stay valid.
struct Registry {
  Registry() {
#if KEEL_WITH_IPOPT
    append(entries, ipopt_solvers());
#endif
#if KEEL_WITH_NLOPT
    append(entries, nlopt_solvers());
#endif
#if KEEL_WITH_CERES
    append(entries, ceres_solvers());
#endif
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

// The built-in backends this build leaves out (configured OFF), with the switch that adds them:
// {name prefix, backend, CMake option}.
struct MissingBackend {
  const char* prefix;
  const char* backend;
  const char* option;
};
constexpr MissingBackend kMissingBackends[] = {
#if !KEEL_WITH_IPOPT
    {"ipopt", "Ipopt", "KEEL_WITH_IPOPT"},
#endif
#if !KEEL_WITH_NLOPT
    {"nlopt:", "NLopt", "KEEL_WITH_NLOPT"},
#endif
#if !KEEL_WITH_CERES
    {"ceres:", "Ceres", "KEEL_WITH_CERES"},
#endif
    {nullptr, nullptr, nullptr}};

const RegisteredSolver& find(const std::deque<RegisteredSolver>& entries, const std::string& name) {
  for (const RegisteredSolver& e : entries) {
    if (e.info.name == name) return e;
  }
  const std::string not_built = solver_not_built_reason(name);
  if (!not_built.empty()) {
    throw InvalidArgument("solver '" + name + "': " + not_built +
                          "; valid names: " + valid_names(entries));
  }
  throw InvalidArgument("unknown solver '" + name + "'; valid names: " + valid_names(entries));
}

}  // namespace

std::string solver_not_built_reason(const std::string& name) {
  for (const MissingBackend& m : kMissingBackends) {
    if (m.prefix != nullptr && name.rfind(m.prefix, 0) == 0) {
      return std::string("this keel is built without ") + m.backend + " (configure with -D" +
             m.option + "=ON)";
    }
  }
  return "";
}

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

bool solver_is_thread_safe(const std::string& name) {
  Registry& r = registry();
  const std::lock_guard<std::mutex> lock(r.mutex);
  for (const RegisteredSolver& e : r.entries) {
    if (e.info.name == name) return e.info.thread_safe;
  }
  return true;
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

std::string default_solver() {
  const std::vector<std::string> built =
      registered_solvers({"nlopt:lbfgs", "ceres:lbfgs", "ipopt"});
  if (built.empty()) {
    throw InvalidArgument(
        "no default solver: this keel is built without NLopt, Ceres and Ipopt; name a solver");
  }
  return built.front();
}

std::vector<std::string> registered_solvers(const std::vector<std::string>& names) {
  Registry& r = registry();
  const std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> out;
  for (const std::string& name : names) {
    for (const RegisteredSolver& e : r.entries) {
      if (e.info.name == name) out.push_back(name);
    }
  }
  return out;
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
