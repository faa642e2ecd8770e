// Problem kinds that register themselves: a new kind of case-file task (a "task" name, its keys,
// and the problems it poses) is one file that defines a ProblemKind and one register_problem_kind
// line before the case file is read (docs/add-a-problem.md, part 3). Case files then accept the
// task (problems/case_file.hpp: PosedTask) and `keel bench FILE` runs every problem it poses on
// every solver it names, from every starting point, into the same records and report as the
// built-in kinds. The built-in tasks (analyze, realize, lqr_tuning) keep their own typed tasks.
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "solvers/problem.hpp"
#include "solvers/solver.hpp"

namespace keel {

struct CaseFile;

/// One problem a task poses: the NLP that `keel bench` solves, the solvers it runs on it, their
/// options and how a converged point is validated. Thread-compatible: the bench calls the const
/// methods from several threads at once.
class PosedProblem {
 public:
  virtual ~PosedProblem() = default;
  /// The bench problem name (results.json records' "problem", the report's headings), e.g.
  /// "toy-quadratic"; distinct from the built-in "min-psi", "max-rs", "mix", "lqr-psi", "lqr-rs".
  virtual std::string kind() const = 0;
  /// Registry names of the solvers to run (solvers/registry.hpp), at least one.
  virtual std::vector<std::string> solvers() const = 0;
  /// A fresh instance of the NLP; its starting_points() are the bench's starts (one record per
  /// solver and start).
  virtual std::unique_ptr<Problem> make_problem() const = 0;
  /// Options for `solver` on `problem` (one of make_problem()'s); the bench caps time_limit at
  /// its own limit per solve (5 s). Default: SolverOptions{}.
  virtual SolverOptions solver_options(const std::string& solver, const Problem& problem) const;
  /// "" when the converged point x is accepted, else why not (multi_start's validator; a rejected
  /// point is recorded as failed). Default: accepted when every entry of x is finite.
  virtual std::string validate(const Problem& problem, const Eigen::VectorXd& x) const;
  /// Psi_total and r_R of the loop the point x stands for, when the problem designs one (NaN,
  /// recorded as null, when it does not: the default).
  virtual std::pair<double, double> fragility_at(const Problem& problem,
                                                 const Eigen::VectorXd& x) const;
};

/// What a kind's parser gets for one task of a case file.
struct TaskInput {
  const nlohmann::json& task;  ///< the task object; its keys are checked against ProblemKind::keys
  std::string path;            ///< its JSON path, "run[2]"
  std::string source;          ///< the file path (or source name) that starts every message
  const CaseFile& case_file;   ///< the rest of the file, parsed and validated (tasks excluded)
  /// The solver list at `key` of the task, checked as a realize task's "solvers" ("all" = every
  /// registered solver); `fallback` when the key is absent.
  std::function<std::vector<std::string>(const std::string& key,
                                         const std::vector<std::string>& fallback)>
      solvers;
  /// Throws the case file's one-line error "<source>: <path>.<key>: <message>" (key may be "").
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
};

/// A kind of case-file task.
struct ProblemKind {
  std::string task;               ///< the "task" value, e.g. "toy_quadratic" (not a built-in one)
  std::vector<std::string> keys;  ///< the keys it takes besides "task"; any other is an error
  /// The problems the task poses (at least one). Bad input: TaskInput::fail (other exceptions
  /// are reported as the task's error, with their message).
  std::function<std::vector<std::shared_ptr<const PosedProblem>>(const TaskInput&)> parse;
};

/// Adds a kind (call before any case file is read, e.g. first in main). InvalidArgument for an
/// empty name or parser, a built-in task name or one already registered.
void register_problem_kind(ProblemKind kind);

/// The registered kind named `task`, or nullptr.
const ProblemKind* find_problem_kind(const std::string& task);

/// Names of the registered kinds, in registration order (the built-in tasks not included).
std::vector<std::string> problem_kind_names();

}  // namespace keel
