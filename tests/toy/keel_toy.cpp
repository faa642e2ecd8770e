// `keel` with one more solver, registered by one line from outside keel: "toy:bobyqa", a Solver
// class of this file that hands the problem to NLopt's BOBYQA under its own name. Every subcommand
// then takes the name where it takes a solver (case files, --solver, --solvers);
// tests/cli/toy_solver.sh runs it through a case file, `keel realize` and `keel bench`.
#include <memory>
#include <string>

#include "cli/app.hpp"
#include "solvers/nlopt_solver.hpp"
#include "solvers/registry.hpp"

namespace {

// A backend of its own name. It forwards solve() to NLopt's BOBYQA and reports itself as
// "toy:bobyqa": the seam is what is under test here, not a new algorithm.
class ToyBobyqa final : public keel::Solver {
 public:
  std::string name() const override { return "toy:bobyqa"; }
  keel::SolverRequirements capabilities() const override { return inner_.capabilities(); }
  keel::SolverResult solve(const keel::Problem& problem, const Eigen::VectorXd& x0,
                           const keel::SolverOptions& options) const override {
    keel::SolverResult r = inner_.solve(problem, x0, options);
    r.solver = name();
    return r;
  }

 private:
  keel::NloptSolver inner_{keel::NloptAlgorithm::Bobyqa};
};

}  // namespace

int main(int argc, char** argv) {
  keel::register_solver([] { return std::make_unique<ToyBobyqa>(); });
  return keel::cli::run(argc, argv);
}
