// A problem kind added from outside keel by this one file and its registration line (the last
// line): the case-file task {"task": "toy_quadratic", "target": [...], "solvers": [...]}, which
// poses min_x ||x - target||^2 over one variable per plant state (optimum x = target, value 0).
// Linked into keel_toy (tests/CMakeLists.txt); tests/cli/toy_solver.sh runs it through a case file
// and `keel bench`, and checks the optimum in the bench records.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "problems/case_file.hpp"
#include "problems/problem_kind.hpp"

namespace {

// The NLP: f(x) = ||x - t||^2, gradient 2 (x - t), unbounded; starts at 0 and at 1 (every entry).
class ToyQuadratic final : public keel::Problem {
 public:
  explicit ToyQuadratic(Eigen::VectorXd target) : t_(std::move(target)) {}
  std::string name() const override { return "toy-quadratic"; }
  Eigen::Index dimension() const override { return t_.size(); }
  std::vector<keel::StartingPoint> starting_points() const override {
    return {{"origin", Eigen::VectorXd::Zero(t_.size())},
            {"ones", Eigen::VectorXd::Ones(t_.size())}};
  }
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return (x - t_).squaredNorm();
  }
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return 2.0 * (x - t_);
  }
  keel::ProblemCapabilities capabilities() const override { return {.gradient = true}; }

 private:
  Eigen::VectorXd t_;
};

// What the task poses for `keel bench`: the NLP and the solvers named in the task.
class ToyPosed final : public keel::PosedProblem {
 public:
  ToyPosed(Eigen::VectorXd target, std::vector<std::string> solvers)
      : target_(std::move(target)), solvers_(std::move(solvers)) {}
  std::string kind() const override { return "toy-quadratic"; }
  std::vector<std::string> solvers() const override { return solvers_; }
  std::unique_ptr<keel::Problem> make_problem() const override {
    return std::make_unique<ToyQuadratic>(target_);
  }
  keel::SolverOptions solver_options(const std::string&, const keel::Problem&) const override {
    keel::SolverOptions o;
    o.tolerance = 1e-12;
    return o;
  }

 private:
  Eigen::VectorXd target_;
  std::vector<std::string> solvers_;
};

// The task parser: "target" (required, one number per plant state), "solvers" (default
// nlopt:lbfgs).
keel::ProblemKind toy_quadratic() {
  return {
      .task = "toy_quadratic",
      .keys = {"target", "solvers"},
      .parse =
          [](const keel::TaskInput& in) -> std::vector<std::shared_ptr<const keel::PosedProblem>> {
        if (!in.task.contains("target")) in.fail("target", "missing required key");
        const nlohmann::json& t = in.task.at("target");
        const Eigen::Index n = in.case_file.plant.order();
        if (!t.is_array() || static_cast<Eigen::Index>(t.size()) != n) {
          in.fail("target",
                  "expected an array of " + std::to_string(n) + " numbers (one per plant state)");
        }
        Eigen::VectorXd target(n);
        for (Eigen::Index i = 0; i < n; ++i) {
          const nlohmann::json& v = t[static_cast<std::size_t>(i)];
          if (!v.is_number()) in.fail("target", "entry " + std::to_string(i) + " is not a number");
          target[i] = v.get<double>();
        }
        return {std::make_shared<ToyPosed>(target, in.solvers("solvers", {"nlopt:lbfgs"}))};
      }};
}

}  // namespace

[[maybe_unused]] const bool kToyQuadraticRegistered =
    (keel::register_problem_kind(toy_quadratic()), true);
