// The quadrotor realization table: every standard form of the hover LQG controller realizes the
// same transfer matrix, the block companion forms have their structure, the min-Psi optimum is a
// stationary point (and a local minimum) below every form, the max-r_R optimum is above every
// form and its destabilizing perturbation has norm r_R and puts a pole on the imaginary axis,
// and the sampled loop of a transform is that of the Tustin image (Tustin commutes with T).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "models/quadrotor_lqg.hpp"
#include "require_solvers.hpp"
#include "solvers/registry.hpp"
#include "studies/quadrotor_realize.hpp"
#include "studies/realize.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/stability_radius.hpp"
#include "test_util.hpp"

namespace keel::studies {
namespace {

double sigma_max(const Eigen::MatrixXcd& M) {
  return Eigen::JacobiSVD<Eigen::MatrixXcd>(M).singularValues()(0);
}

TEST(QuadrotorRealization, EveryFormRealizesTheGivenTransferMatrix) {
  const StateSpace given = models::hover_attitude_lqg().controller;
  const std::vector<ControllerForm> forms = quadrotor_controller_forms();
  // observer, two block companions, three modal, balanced, Schur, Schur/QR.
  ASSERT_EQ(forms.size(), 9u);
  for (const ControllerForm& f : forms) {
    ASSERT_EQ(f.system.order(), 6) << f.name;
    EXPECT_EQ((f.system.D() - given.D()).norm(), 0.0) << f.name;
    for (double w : {0.0, 0.3, 2.0, 9.0, 40.0, 300.0}) {
      const Eigen::MatrixXcd k = given.frequency_response(w);
      EXPECT_LT(sigma_max(f.system.frequency_response(w) - k), 1e-9 * sigma_max(k))
          << f.name << " at " << w << " rad/s";
    }
  }
}

TEST(QuadrotorRealization, BlockCompanionFormsHaveCompanionStructure) {
  const std::vector<ControllerForm> forms = quadrotor_controller_forms();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(3, 3);
  const StateSpace& c = forms[1].system;  // T = [B, A B]: B = [I; 0], A = [0 *; I *]
  const double tol = 1e-10 * c.A().norm();
  EXPECT_LT((c.B().topRows(3) - I).norm(), 1e-10);
  EXPECT_LT(c.B().bottomRows(3).norm(), 1e-10);
  EXPECT_LT(c.A().topLeftCorner(3, 3).norm(), tol);
  EXPECT_LT((c.A().bottomLeftCorner(3, 3) - I).norm(), tol);
  const StateSpace& o = forms[2].system;  // T^-1 = [C; C A]: C = [I 0], A = [0 I; * *]
  EXPECT_LT((o.C().leftCols(3) - I).norm(), 1e-10);
  EXPECT_LT(o.C().rightCols(3).norm(), 1e-10);
  EXPECT_LT(o.A().topLeftCorner(3, 3).norm(), 1e-10 * o.A().norm());
  EXPECT_LT((o.A().topRightCorner(3, 3) - I).norm(), 1e-10 * o.A().norm());
}

TEST(QuadrotorRealization, MinPsiOptimumIsALocalMinimumBelowEveryForm) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs");
  const RealizationSearch search = quadrotor_realization_search(0.0);
  const Eigen::VectorXd x0 = test::named(search.starting_points(), "schur-qr").x;
  const std::unique_ptr<Solver> solver = make_solver("nlopt:lbfgs");
  const SolverResult r =
      solver->solve(search, x0, realization_solver_options("nlopt:lbfgs", search, 1e-12));
  ASSERT_TRUE(r.converged()) << r.message;
  const RealizationValidation v = validate_realization(search, r.x);
  ASSERT_TRUE(v.passed) << v.reasons.front();
  // First-order condition of the unconstrained problem (f = log Psi, order-one variables).
  EXPECT_LT(search.gradient(r.x).norm(), 1e-5);

  const Eigen::MatrixXd T = search.transform(r.x);
  const StateSpace best = search.realization(T);
  const double psi_opt = psi_total(form_closed_loop(search.plant(), best));
  for (const ControllerForm& f : quadrotor_controller_forms()) {
    EXPECT_LE(psi_opt, psi_total(form_closed_loop(search.plant(), f.system)) * (1.0 + 1e-9))
        << f.name;
  }
  // Psi is invariant under T -> T Q (Q orthogonal), and no small step lowers it.
  std::mt19937 rng(7);
  std::normal_distribution<double> nd;
  for (int trial = 0; trial < 4; ++trial) {
    Eigen::MatrixXd E(6, 6);
    for (Eigen::Index i = 0; i < E.size(); ++i) E(i) = nd(rng);
    const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(E).householderQ();
    EXPECT_NEAR(search.psi(T * Q), v.psi, 1e-9 * v.psi);
    EXPECT_GE(search.psi(T * (Eigen::MatrixXd::Identity(6, 6) + 1e-3 * E)), v.psi * (1 - 1e-12));
  }
}

TEST(QuadrotorRealization, MaxRealRadiusBeatsEveryFormAndItsPerturbationDestabilizes) {
  KEEL_REQUIRE_SOLVERS("nlopt:slsqp");
  RealizationSearchOptions o;
  o.objective = RealizationObjective::RealRadius;
  const RealizationSearch search = quadrotor_realization_search(0.0, o);
  const std::unique_ptr<Solver> solver = make_solver("nlopt:slsqp");
  const nlohmann::json r = realize("quadrotor", search, *solver,
                                   realization_solver_options("nlopt:slsqp", search, 1e-10),
                                   quadrotor_controller_forms());
  ASSERT_FALSE(r["best"].is_null());
  Eigen::MatrixXd T(6, 6);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) T(i, j) = r["best"]["T"][i][j].get<double>();
  const ClosedLoop cl = form_closed_loop(search.plant(), search.realization(T));
  const RealStabilityRadius rr = real_stability_radius(cl);
  for (const ControllerForm& f : quadrotor_controller_forms()) {
    EXPECT_GE(rr.radius * (1.0 + 1e-9),
              real_stability_radius(form_closed_loop(search.plant(), f.system)).radius)
        << f.name;
  }
  // ||Delta*||_2 = r_R, and A_cl + M1 Delta* M2 has an eigenvalue at j w*.
  const Eigen::MatrixXd& D = rr.destabilizing_perturbation;
  ASSERT_EQ(D.rows(), cl.X.rows());
  ASSERT_EQ(D.cols(), cl.X.cols());
  EXPECT_NEAR(Eigen::JacobiSVD<Eigen::MatrixXd>(D).singularValues()(0), rr.radius,
              1e-8 * rr.radius);
  const Eigen::VectorXcd ev = Eigen::MatrixXd(cl.A_cl(cl.X + D)).eigenvalues();
  double dist = INFINITY;
  for (Eigen::Index k = 0; k < ev.size(); ++k) {
    dist = std::min(dist, std::abs(ev[k] - std::complex<double>(0.0, rr.frequency)));
  }
  EXPECT_LT(dist, 1e-6 * std::max(1.0, rr.frequency));
}

TEST(QuadrotorRealization, SampledLoopOfATransformIsThatOfItsTustinImage) {
  const double h = 0.01;
  const RealizationSearch search = quadrotor_realization_search(h);
  const StateSpace given = models::hover_attitude_lqg().controller;
  const StateSpace plant_d = discretize(models::hover_attitude_lqg().plant, h);
  for (const TransformedRealization& f :
       {normalized_modal_form(given), balanced_realization(given)}) {
    const StateSpace k_d = discretize(f.system, h, Discretization::Tustin);
    const ClosedLoop cl = form_closed_loop(plant_d, k_d);
    EXPECT_NEAR(search.psi(f.T), psi_total(cl), 1e-7 * psi_total(cl));
    EXPECT_NEAR(search.real_radius(f.T), real_stability_radius(cl).radius,
                1e-7 * real_stability_radius(cl).radius);
  }
}

TEST(QuadrotorRealization, TableOptimaDominateEveryStandardRow) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  QuadrotorRealizeOptions o;
  o.psi_solvers = {"nlopt:lbfgs"};
  o.radius_solvers = {"nlopt:slsqp"};
  o.mixed_solvers = {};
  const nlohmann::json t = quadrotor_realization_table(o);
  const nlohmann::json& rows = t["rows"];
  auto find = [&](const std::string& name) -> const nlohmann::json& {
    for (const auto& r : rows)
      if (r["name"] == name) return r;
    ADD_FAILURE() << name;
    return rows[0];
  };
  const auto& psi_c = find("min Psi_total optimum (continuous loop)");
  const auto& rr_c = find("max r_R optimum (continuous loop)");
  const auto& psi_d = find("min Psi_total optimum (discrete loop)");
  const auto& rr_d = find("max r_R optimum (discrete loop)");
  int standard = 0;
  for (const auto& r : rows) {
    EXPECT_LT(r["tf_max_rel_error"].get<double>(), 1e-9) << r["name"];
    if (r["kind"] != "standard") continue;
    ++standard;
    const double tol = 1.0 + 1e-9;
    EXPECT_LE(psi_c["psi_total"].get<double>(), r["psi_total"].get<double>() * tol) << r["name"];
    EXPECT_GE(rr_c["real_radius"].get<double>() * tol, r["real_radius"].get<double>()) << r["name"];
    EXPECT_LE(psi_d["psi_total_discrete"].get<double>(),
              r["psi_total_discrete"].get<double>() * tol)
        << r["name"];
    EXPECT_GE(rr_d["real_radius_discrete"].get<double>() * tol,
              r["real_radius_discrete"].get<double>())
        << r["name"];
  }
  EXPECT_EQ(standard, 9);
  // No realization beats the T-independent bounds (docs/references.md 3b).
  const double psi_lo = t["certificates"]["continuous"]["psi_lower_bound"].get<double>();
  const double rr_hi = t["certificates"]["continuous"]["real_radius_upper_bound"].get<double>();
  const double psi_lo_d = t["certificates"]["discrete"]["psi_lower_bound"].get<double>();
  const double rr_hi_d = t["certificates"]["discrete"]["real_radius_upper_bound"].get<double>();
  for (const auto& r : rows) {
    EXPECT_GE(r["psi_total"].get<double>(), psi_lo * (1 - 1e-9)) << r["name"];
    EXPECT_LE(r["real_radius"].get<double>(), rr_hi * (1 + 1e-9)) << r["name"];
    EXPECT_GE(r["psi_total_discrete"].get<double>(), psi_lo_d * (1 - 1e-9)) << r["name"];
    EXPECT_LE(r["real_radius_discrete"].get<double>(), rr_hi_d * (1 + 1e-9)) << r["name"];
  }
  const std::string md = quadrotor_realization_markdown(t);
  for (const auto& r : rows) EXPECT_NE(md.find(r["name"].get<std::string>()), std::string::npos);
}

}  // namespace
}  // namespace keel::studies
