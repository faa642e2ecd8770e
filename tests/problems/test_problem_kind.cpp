// The problem-kind registry (problems/problem_kind.hpp) and how the case-file parser hands a
// registered task to its kind: keys checked first, the kind's parser sees the parsed case, its
// errors become the case file's one-line errors at the task's path.
#include "problems/problem_kind.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/error.hpp"
#include "problems/case_file.hpp"

namespace keel {
namespace {

// f(x) = (x - c)^2 on one variable; c is the plant's A(0, 0), so the posed problem shows that the
// parser saw the case.
class Shift final : public Problem {
 public:
  explicit Shift(double c) : c_(c) {}
  std::string name() const override { return "shift"; }
  Eigen::Index dimension() const override { return 1; }
  std::vector<StartingPoint> starting_points() const override {
    return {{"zero", Eigen::VectorXd::Zero(1)}};
  }
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return (x[0] - c_) * (x[0] - c_);
  }

 private:
  double c_;
};

class ShiftPosed final : public PosedProblem {
 public:
  explicit ShiftPosed(double c) : c_(c) {}
  std::string kind() const override { return "unit-shift"; }
  std::vector<std::string> solvers() const override { return {"nlopt:bobyqa"}; }
  std::unique_ptr<Problem> make_problem() const override { return std::make_unique<Shift>(c_); }

 private:
  double c_;
};

void register_test_kinds() {
  static const bool once = [] {
    register_problem_kind(
        {.task = "unit_shift", .keys = {"mode"}, .parse = [](const TaskInput& in) {
           const std::string mode = in.task.value("mode", "ok");
           if (mode == "fail") in.fail("mode", "the kind refuses \"fail\"");
           if (mode == "throw") throw std::runtime_error("boom");
           if (mode == "none") {
             return std::vector<std::shared_ptr<const PosedProblem>>{};
           }
           return std::vector<std::shared_ptr<const PosedProblem>>{
               std::make_shared<ShiftPosed>(in.case_file.plant.A()(0, 0))};
         }});
    return true;
  }();
  (void)once;
}

std::string case_text(const std::string& task) {
  return R"({"name": "k", "plant": {"type": "state_space", "A": [[-3]], "B": [[1]], "C": [[1]]},
             "run": [{"task": "analyze_not"}, )" +
         task + "]}";
}

std::string kind_error_of(const std::string& text) {
  try {
    parse_case_json(text, "k.json");
  } catch (const CaseFileError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ProblemKind, RegistryRefusesBuiltInDuplicateAndEmptyKinds) {
  register_test_kinds();
  auto parse = [](const TaskInput&) { return std::vector<std::shared_ptr<const PosedProblem>>{}; };
  EXPECT_THROW(register_problem_kind({.task = "realize", .keys = {}, .parse = parse}),
               InvalidArgument);
  EXPECT_THROW(register_problem_kind({.task = "unit_shift", .keys = {}, .parse = parse}),
               InvalidArgument);
  EXPECT_THROW(register_problem_kind({.task = "", .keys = {}, .parse = parse}), InvalidArgument);
  EXPECT_THROW(register_problem_kind({.task = "x", .keys = {}, .parse = nullptr}), InvalidArgument);
  ASSERT_NE(find_problem_kind("unit_shift"), nullptr);
  EXPECT_EQ(find_problem_kind("nope"), nullptr);
  const std::vector<std::string> names = problem_kind_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "unit_shift"), names.end());
}

TEST(ProblemKind, CaseFileHandsTheTaskToItsKind) {
  register_test_kinds();
  const std::string plant = R"({"name": "k", "plant": {"type": "state_space", "A": [[-3]],
                                "B": [[1]], "C": [[1]]}, "run": [)";
  const CaseFile c = parse_case_json(plant + R"({"task": "unit_shift"}]})", "k.json");
  ASSERT_EQ(c.tasks.size(), 1u);
  const auto& t = std::get<PosedTask>(c.tasks[0]);
  EXPECT_EQ(t.task, "unit_shift");
  ASSERT_EQ(t.problems.size(), 1u);
  const std::unique_ptr<Problem> p = t.problems[0]->make_problem();
  // The posed problem's minimum is at the plant's A = -3: f(-3) = 0, f(0) = 9.
  EXPECT_EQ(p->objective(Eigen::VectorXd::Constant(1, -3.0)), 0.0);
  EXPECT_EQ(p->objective(Eigen::VectorXd::Zero(1)), 9.0);

  // The unknown-task message lists the registered kind; keys are checked before its parser runs.
  EXPECT_NE(
      kind_error_of(case_text(R"({"task": "unit_shift"})"))
          .find("run[0].task: unknown task \"analyze_not\" (expected one of: analyze, realize, "
                "lqr_tuning, unit_shift"),
      std::string::npos);
  EXPECT_EQ(kind_error_of(plant + R"({"task": "unit_shift", "speed": 1}]})"),
            "k.json: run[0].speed: unknown key (expected one of: task, mode)");
  EXPECT_EQ(kind_error_of(plant + R"({"task": "unit_shift", "mode": "fail"}]})"),
            "k.json: run[0].mode: the kind refuses \"fail\"");
  EXPECT_EQ(kind_error_of(plant + R"({"task": "unit_shift", "mode": "throw"}]})"),
            "k.json: run[0]: unit_shift: boom");
  EXPECT_EQ(kind_error_of(plant + R"({"task": "unit_shift", "mode": "none"}]})"),
            "k.json: run[0]: unit_shift: the task poses no problem");
}

}  // namespace
}  // namespace keel
