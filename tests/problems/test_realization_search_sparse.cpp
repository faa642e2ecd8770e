// RealizationSearch on sparse plants (problems/realization_search.hpp, docs/large-plants.md):
// with every eigenvalue in the spectrum it is the dense search (the reference); with the
// Arnoldi spectrum its Psi(T) is the sum of the dense terms of the eigenvalues found, its r_R(T)
// is the dense r_R of the transformed loop, its gradient matches finite differences, and a solve
// on a 1000-state chain returns a validated realization within the certified bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "base/error.hpp"
#include "models/large_plants.hpp"
#include "problems/realization_search.hpp"
#include "require_solvers.hpp"
#include "solvers/registry.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/stability_radius.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

MatrixXd random_transform(std::mt19937& rng, Index n) {
  std::normal_distribution<double> nd(0.0, 1.0);
  MatrixXd R(n, n);
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) R(i, j) = (i == j ? 1.0 : 0.0) + 0.3 * nd(rng);
  return R;
}

double rel(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(b), 1e-300);
}

struct Pair {
  std::string name;
  SparseStateSpace plant;
  StateSpace controller;
};

// Loops small enough for the dense eigensolver inside the sparse spectrum (every eigenvalue).
std::vector<Pair> small_pairs() {
  std::vector<Pair> out;
  out.push_back({"chain-60", models::mass_spring_chain(60),
                 models::passive_lowpass_controller(3, 0.5, 0.5, 5.0)});
  out.push_back(
      {"heat-40", models::heat_rod(40), models::passive_lowpass_controller(2, 1.0, 0.01, 1.0)});
  const double h = 0.05;
  out.push_back(
      {"chain-40-discrete",
       SparseStateSpace::from_dense(discretize(models::mass_spring_chain(40).to_dense(), h)),
       discretize(models::passive_lowpass_controller(3, 0.5, 0.5, 5.0), h,
                  Discretization::Tustin)});
  return out;
}

TEST(SparseRealizationSearch, WithEveryEigenvalueItIsTheDenseSearch) {
  std::mt19937 rng(1010);
  for (const Pair& pr : small_pairs()) {
    SCOPED_TRACE(pr.name);
    for (const RealizationObjective objective :
         {RealizationObjective::Psi, RealizationObjective::RealRadius}) {
      RealizationSearchOptions o;
      o.objective = objective;
      o.fragility.eigenvalue_weighting = objective == RealizationObjective::Psi
                                             ? EigenvalueWeighting::StabilityMargin
                                             : EigenvalueWeighting::Unit;
      const RealizationSearch dense(pr.plant.to_dense(), pr.controller, o);
      const RealizationSearch sparse(pr.plant, pr.controller, o);
      ASSERT_TRUE(sparse.sparse());
      ASSERT_FALSE(dense.sparse());
      EXPECT_EQ(sparse.closed_loop_eigenvalues().size(), dense.closed_loop_eigenvalues().size());
      EXPECT_EQ(sparse.starting_points().size(), dense.starting_points().size());
      EXPECT_EQ(sparse.plant_order(), pr.plant.order());
      const Index nc = pr.controller.order();
      for (int t = 0; t < 3; ++t) {
        const MatrixXd T = random_transform(rng, nc);
        EXPECT_LT(rel(sparse.psi(T), dense.psi(T)), 1e-8);
        EXPECT_LT(rel(sparse.real_radius(T), dense.real_radius(T)), 1e-8);
        // The searches differ in T_ref (Schur/QR from sensitivities with other eigenvector
        // phases), so compare at the same T through each one's own variables.
        EXPECT_LT(
            std::abs(sparse.objective(sparse.variables(T)) - dense.objective(dense.variables(T))),
            1e-8);
      }
      const PsiLowerBound pb = sparse.psi_bound(), pd = dense.psi_bound();
      EXPECT_EQ(pb.valid, pd.valid);
      if (pd.valid) {
        EXPECT_LT(rel(pb.value, pd.value), 1e-8);
      }
      const RadiusUpperBound rb = sparse.radius_bound(), rd = dense.radius_bound();
      EXPECT_EQ(rb.valid, rd.valid) << rb.reason << " / " << rd.reason;
      if (rd.valid) {
        EXPECT_LT(rel(rb.value, rd.value), 1e-9);
      }
      // The Schur/QR start reaches the same Psi from either set of sensitivities.
      for (std::size_t s = 0; s < dense.starting_points().size(); ++s) {
        if (dense.starting_points()[s].name != "schur-qr") continue;
        EXPECT_LT(rel(sparse.psi(sparse.transform(sparse.starting_points()[s].x)),
                      dense.psi(dense.transform(dense.starting_points()[s].x))),
                  1e-6);
      }
    }
  }
}

// Chain and heat rod of 300 states: the spectrum is partial (shift-invert Arnoldi).
TEST(SparseRealizationSearch, PartialPsiAndRadiusAgreeWithTheDenseTransformedLoop) {
  std::mt19937 rng(1011);
  // 300 states above the dense limit 200; under the sanitizers (128 s there, the dense
  // sensitivities of the reference) 120 states above a dense limit of 100: the same path.
  const int n = test::kInstrumented ? 120 : 300;
  SparseSpectrumOptions spectrum;
  if (test::kInstrumented) spectrum.dense_limit = 100;
  const std::vector<Pair> pairs = {{"chain-" + std::to_string(n), models::mass_spring_chain(n),
                                    models::passive_lowpass_controller(3, 0.5, 0.5, 5.0)},
                                   {"heat-" + std::to_string(n), models::heat_rod(n),
                                    models::passive_lowpass_controller(3, 1.0, 0.01, 1.0)}};
  for (const Pair& pr : pairs) {
    SCOPED_TRACE(pr.name);
    RealizationSearchOptions o;
    const RealizationSearch search(pr.plant, pr.controller, o, spectrum);
    const Eigen::VectorXcd& found = search.closed_loop_eigenvalues();
    const Index N = pr.plant.order() + pr.controller.order();
    ASSERT_LT(found.size(), N);  // a partial spectrum
    ASSERT_GE(found.size(), 12);
    const StateSpace P = pr.plant.to_dense();
    const MatrixXd T = random_transform(rng, pr.controller.order());
    const StateSpace KT = similarity_transform(pr.controller, T);
    const ClosedLoop cl = form_closed_loop(P, KT);
    // The dense terms of the transformed loop, summed over the eigenvalues found.
    const EigenSensitivities es = closed_loop_eigen_sensitivity(cl, o.fragility);
    ASSERT_TRUE(es.well_defined);
    const VectorXd terms = psi_terms(es, cl.X, 0.0, o.fragility);
    double partial = 0.0;
    int matched = 0;
    for (Index k = 0; k < found.size(); ++k) {
      Index best = 0;
      for (Index j = 1; j < es.eigenvalues.size(); ++j) {
        if (std::abs(es.eigenvalues[j] - found[k]) < std::abs(es.eigenvalues[best] - found[k])) {
          best = j;
        }
      }
      ASSERT_LT(std::abs(es.eigenvalues[best] - found[k]),
                1e-8 * std::max(1.0, std::abs(found[k])));
      partial += terms[best];
      ++matched;
    }
    EXPECT_EQ(matched, found.size());
    EXPECT_LT(rel(search.psi(T), partial), 1e-7);
    EXPECT_LT(search.psi(T), terms.sum());
    // r_R of the realization T equals the dense r_R of the transformed loop.
    EXPECT_LT(rel(search.real_radius(T), real_stability_radius(cl).radius), 1e-8);
    // Gradient of f = log Psi against central differences.
    const VectorXd x = search.variables(T);
    const VectorXd g = search.gradient(x);
    for (Index i = 0; i < x.size(); ++i) {
      VectorXd xp = x, xm = x;
      const double step = 1e-6 * std::max(1.0, std::abs(x[i]));
      xp[i] += step;
      xm[i] -= step;
      const double fd = (search.objective(xp) - search.objective(xm)) / (2.0 * step);
      EXPECT_NEAR(g[i], fd, 1e-5 * std::max(1.0, std::abs(fd))) << i;
    }
    // The bounds hold for the partial sum and the radius at every start.
    const PsiLowerBound pb = search.psi_bound();
    const RadiusUpperBound rb = search.radius_bound();
    ASSERT_TRUE(pb.valid) << pb.reason;
    ASSERT_TRUE(rb.valid) << rb.reason;
    EXPECT_LT(rel(rb.value, real_radius_upper_bound(form_closed_loop(P, pr.controller)).value),
              1e-9);
    for (const StartingPoint& s : search.starting_points()) {
      const MatrixXd Ts = search.transform(s.x);
      EXPECT_GE(search.psi(Ts), pb.value * (1.0 - 1e-9)) << s.name;
      EXPECT_LE(search.real_radius(Ts), rb.value * (1.0 + 1e-9)) << s.name;
    }
  }
}

// One L-BFGS solve on a 1000-state chain: the result is validated (eigenvalues, frequency
// response, objective recomputed from the realization alone) and lies between the start and the
// bound; a realization that is not a similarity of the controller is rejected.
TEST(SparseRealizationSearch, SolvesAndValidatesOnAThousandStateChain) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs");
  const SparseStateSpace plant = models::mass_spring_chain(1000);
  const StateSpace K = models::passive_lowpass_controller(3, 0.5, 0.5, 5.0);
  RealizationSearchOptions o;
  const RealizationSearch search(plant, K, o);
  const std::vector<StartingPoint> starts = search.starting_points();
  ASSERT_FALSE(starts.empty());
  const std::unique_ptr<Solver> solver = make_solver("nlopt:lbfgs");
  SolverOptions so;
  so.tolerance = 1e-10;
  const StartingPoint& start = starts.front();
  ASSERT_EQ(start.name, "identity");
  const SolverResult r = solver->solve(search, start.x, so);
  ASSERT_TRUE(r.x.allFinite());
  const RealizationValidation v = validate_realization(search, r.x);
  EXPECT_TRUE(v.passed) << (v.reasons.empty() ? "" : v.reasons.front());
  EXPECT_LT(v.eigenvalue_error, 1e-10);
  const double psi0 = search.psi(MatrixXd::Identity(3, 3));
  EXPECT_LT(v.psi, psi0);
  EXPECT_LT(rel(std::log(v.psi), r.objective), 1e-6);
  EXPECT_GE(v.psi, search.psi_bound().value * (1.0 - 1e-9));
  // The measures from the realization alone (new Arnoldi spectrum, new eigenvectors).
  const RealizationMeasures m = search.measures(search.realization(search.transform(r.x)));
  const double psi_k = m.psi, rr_k = m.real_radius;
  EXPECT_LT(rel(psi_k, search.psi(search.transform(r.x))), 1e-7);
  EXPECT_LT(rel(rr_k, search.real_radius(search.transform(r.x))), 1e-8);
  // Not a similarity: A_c(0, 0) moved by 1e-3 moves closed-loop eigenvalues.
  MatrixXd Ac = K.A();
  Ac(0, 0) += 1e-3;
  const StateSpace wrong(Ac, K.B(), K.C(), K.D());
  const RealizationValidation bad =
      validate_realization(search, search.variables(MatrixXd::Identity(3, 3)), wrong);
  EXPECT_FALSE(bad.passed);
  EXPECT_GT(bad.eigenvalue_error, 1e-8);
}

// Controller order 30 on a 400-state chain: the search builds and its gradient is right.
TEST(SparseRealizationSearch, HighOrderControllerOnALargePlant) {
  const SparseStateSpace plant = models::mass_spring_chain(400);
  const StateSpace K = models::passive_lowpass_controller(30, 0.5, 0.5, 5.0);
  const RealizationSearch search(plant, K, {});
  EXPECT_EQ(search.dimension(), 900);
  std::mt19937 rng(1012);
  const VectorXd x = search.variables(random_transform(rng, 30));
  const VectorXd g = search.gradient(x);
  std::uniform_int_distribution<Index> pick(0, x.size() - 1);
  for (int t = 0; t < 12; ++t) {
    const Index i = pick(rng);
    VectorXd xp = x, xm = x;
    const double step = 1e-6;
    xp[i] += step;
    xm[i] -= step;
    const double fd = (search.objective(xp) - search.objective(xm)) / (2.0 * step);
    EXPECT_NEAR(g[i], fd, 1e-5 * std::max(1.0, std::abs(fd))) << i;
  }
  EXPECT_GE(std::exp(search.objective(x)), search.psi_bound().value * (1.0 - 1e-9));
}

TEST(SparseRealizationSearch, RefusesWhatItCannotDo) {
  const SparseStateSpace plant = models::mass_spring_chain(400);
  const StateSpace K = models::passive_lowpass_controller(3, 0.5, 0.5, 5.0);
  RealizationSearchOptions o;
  o.l2_scaling = true;
  EXPECT_THROW(RealizationSearch(plant, K, o), InvalidArgument);
  o.l2_scaling = false;
  o.fragility.eigenvalue_weighting = EigenvalueWeighting::User;
  EXPECT_THROW(RealizationSearch(plant, K, o), InvalidArgument);
  // An unstable plant (the heat rod shifted right by 20 1/s) under a small gain stays unstable.
  const SparseStateSpace rod = models::heat_rod(300);
  SparseMatrixD I(300, 300);
  I.setIdentity();
  const SparseStateSpace hot(SparseMatrixD(rod.A() + 20.0 * I), rod.B(), rod.C(), rod.D());
  try {
    const RealizationSearch s(hot, models::passive_lowpass_controller(3, 1e-3, 0.01, 1.0), {});
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("not stable"), std::string::npos) << e.what();
  }
  const RealizationSearch ok(plant, K, {});
  EXPECT_THROW(ok.plant(), InvalidArgument);
  EXPECT_THROW(ok.loop(), InvalidArgument);
  EXPECT_EQ(ok.sparse_loop().plant_order, 400);
}

}  // namespace
}  // namespace keel
