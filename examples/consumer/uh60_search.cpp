// The UH-60 pitch-hold controller's min-Psi realization, found by keel as a library: the loop
// from keel's models, the search from its problems, a solver from its registry, the multi-start
// driver and report from its studies. Prints the report; exits 1 unless the search found a
// realization with a lower Psi_total than the given (transfer-function form) one.
#include <cstdio>
#include <iostream>
#include <memory>

#include "solvers/registry.hpp"
#include "studies/realize.hpp"

int main() {
  keel::RealizationSearchOptions options;
  options.objective = keel::RealizationObjective::Psi;
  const keel::RealizationSearch search = keel::studies::uh60_realization_search(
      keel::models::Uh60Variant::RadianConsistent, /*sample_time=*/0.0, options);
  const std::string name = keel::default_solver();
  const std::unique_ptr<keel::Solver> solver = keel::make_solver(name);
  const keel::studies::RealizeResult r = keel::studies::realize_search(
      "uh60", search, *solver, keel::studies::realization_solver_options(name, search, 1e-10),
      keel::studies::uh60_controller_forms());
  std::cout << keel::studies::realize_text(r.report);
  const double given = r.report["given"]["psi_total"].get<double>();
  if (!r.best || !(r.best_psi < given)) {
    std::cerr << "uh60_search: no realization below the given Psi_total " << given << "\n";
    return 1;
  }
  std::printf("Psi_total: given %.6g, found %.6g (%s from %s)\n", given, r.best_psi, name.c_str(),
              r.best_start.c_str());
  return 0;
}
