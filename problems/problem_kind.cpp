#include "problems/problem_kind.hpp"

#include <deque>
#include <mutex>

#include "base/error.hpp"
#include "problems/case_file.hpp"

namespace keel {

namespace {

struct Registry {
  std::mutex mutex;
  std::deque<ProblemKind> kinds;  // push_back keeps references: find_problem_kind hands them out
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

SolverOptions PosedProblem::solver_options(const std::string&, const Problem&) const {
  return {};
}

std::string PosedProblem::validate(const Problem&, const Eigen::VectorXd& x) const {
  return x.allFinite() ? "" : "the point has a non-finite entry";
}

std::pair<double, double> PosedProblem::fragility_at(const Problem&, const Eigen::VectorXd&) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return {nan, nan};
}

void TaskInput::fail(const std::string& key, const std::string& message) const {
  throw CaseFileError(source, key.empty() ? path : path + "." + key, message);
}

void register_problem_kind(ProblemKind kind) {
  if (kind.task.empty() || !kind.parse) {
    throw InvalidArgument("register_problem_kind: a kind needs a task name and a parser");
  }
  for (const char* builtin : {"analyze", "realize", "lqr_tuning"}) {
    if (kind.task == builtin) {
      throw InvalidArgument("register_problem_kind: \"" + kind.task + "\" is a built-in task");
    }
  }
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (const ProblemKind& k : r.kinds) {
    if (k.task == kind.task) {
      throw InvalidArgument("register_problem_kind: \"" + kind.task + "\" is already registered");
    }
  }
  r.kinds.push_back(std::move(kind));
}

const ProblemKind* find_problem_kind(const std::string& task) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (const ProblemKind& k : r.kinds) {
    if (k.task == task) return &k;
  }
  return nullptr;
}

std::vector<std::string> problem_kind_names() {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> out;
  for (const ProblemKind& k : r.kinds) out.push_back(k.task);
  return out;
}

}  // namespace keel
