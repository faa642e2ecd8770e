// Solvers by name (CasADi-style): "ipopt", "nlopt:<algorithm>", "ceres:<direction>". The
// registry says what each solver needs and supports, whether it may run in several threads at
// once and which backend options it recommends for a problem, without constructing it.
//
// A backend is one file plus one line: the file defines a function returning its
// RegisteredSolver entries, and registry.cpp calls it (behind the backend's KEEL_WITH_* switch).
// Code outside solvers/ (a user's backend, a test's toy solver) adds entries at run time with
// register_solver.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "solvers/solver.hpp"

namespace keel {

/// What the registry knows of a solver.
struct SolverInfo {
  std::string name;     ///< registry name, e.g. "nlopt:slsqp"; what Solver::name() returns
  std::string backend;  ///< library behind it: "ipopt", "nlopt", "ceres", or a user's name
  SolverRequirements requirements;  ///< what Solver::capabilities() returns
  /// Several instances may solve at the same time in threads of one process. Runners that
  /// solve in parallel serialize the solvers for which this is false (Ipopt 3.11 with MUMPS).
  bool thread_safe = true;
  /// Backend options (SolverOptions::backend_options) the backend recommends for a problem, from
  /// what the problem says of itself (Problem::initial_step); may be empty. Options a caller
  /// sets explicitly take precedence.
  std::function<std::map<std::string, std::string>(const Problem&)> recommended_options;
};

/// Creates a new solver instance.
using SolverFactory = std::function<std::unique_ptr<Solver>()>;

/// One registry entry.
struct RegisteredSolver {
  SolverInfo info;
  SolverFactory make;
};

/// Every registered name, in registry order: the built-in backends ("ipopt", then "nlopt:lbfgs",
/// "nlopt:slsqp", "nlopt:mma", "nlopt:ccsaq", "nlopt:bobyqa", "nlopt:cobyla",
/// "nlopt:neldermead", "nlopt:sbplx", "nlopt:isres", "nlopt:direct_l", then "ceres:lbfgs",
/// "ceres:bfgs", "ceres:ncg"; each backend only when built, see KEEL_WITH_IPOPT/NLOPT/CERES),
/// then the ones added by register_solver in the order added.
std::vector<std::string> solver_names();

/// The entry for `name`. Throws InvalidArgument, listing the valid names, for an unknown name
/// (and the backends this build leaves out, for a name of theirs).
const SolverInfo& solver_info(const std::string& name);

/// For a name of a built-in backend this build leaves out ("nlopt:..." without NLopt): "this keel
/// is built without NLopt (configure with -DKEEL_WITH_NLOPT=ON)"; empty for any other name.
std::string solver_not_built_reason(const std::string& name);

/// False when `name` is registered with SolverInfo::thread_safe false; true for any other name
/// (also an unregistered one: a test's or a user's solver object that was never registered).
/// SolverBase::solve serializes the solves of the solvers for which it is false.
bool solver_is_thread_safe(const std::string& name);

/// A new solver for `name` (one of solver_names()). Throws InvalidArgument, listing the valid
/// names, for an unknown name.
std::unique_ptr<Solver> make_solver(const std::string& name);

/// The solver keel uses where a caller names none (`keel realize --solver`, the min-Psi searches
/// of the studies): "nlopt:lbfgs"; in a build without NLopt "ceres:lbfgs", then "ipopt".
/// InvalidArgument when none of them is built.
std::string default_solver();

/// The names in `names` that are registered, in their order: a built-in solver list (a bench
/// suite's, a study's default) in a build without some backend.
std::vector<std::string> registered_solvers(const std::vector<std::string>& names);

/// solver_info(name).recommended_options(problem), or none.
std::map<std::string, std::string> recommended_options(const std::string& name,
                                                       const Problem& problem);

/// Adds a solver. Throws InvalidArgument when the name is empty, already registered, or does not
/// match what the factory's solver reports as its name(), or when the factory is empty. Call it
/// before solvers are looked up from other threads (lookups and registration are serialized,
/// but a name registered late is not seen by a lookup that came first).
void register_solver(RegisteredSolver entry);

/// The same for the common case: the entry's name and requirements are those of a solver made by
/// `make`, its backend the part of the name before ':', no recommended options.
void register_solver(const SolverFactory& make, bool thread_safe = true);

}  // namespace keel
