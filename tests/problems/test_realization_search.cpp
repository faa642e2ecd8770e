// RealizationSearch: derivatives against finite differences, starting points, the Schur/QR
// (sensitivity-balancing) start, constraints, and the solver-independent validation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "models/uh60.hpp"
#include "problems/realization_search.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/realization.hpp"

namespace keel {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

TEST(RealizationSearch, GradientAndConstraintJacobianMatchFiniteDifferences) {
  std::mt19937 rng(80);
  RealizationSearchOptions o;
  o.l2_scaling = true;
  o.max_condition = 1e6;
  int checked = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const double h = trial % 2 ? 0.1 : 0.0;
    const Index nc = 1 + trial % 3;
    const test::PlantController pc =
        test::random_stable_pair(rng, 2 + trial % 3, 1 + trial % 2, 1 + (trial / 2) % 2, nc, h);
    o.fragility.eigenvalue_weighting =
        trial % 4 < 2 ? EigenvalueWeighting::Unit : EigenvalueWeighting::StabilityMargin;
    const RealizationSearch search(pc.plant, pc.controller, o);
    for (const StartingPoint& s : search.starting_points()) {
      const DerivativeCheck c = check_derivatives(search, s.x, 1e-6, 1e-6);
      EXPECT_TRUE(c.passed) << trial << " " << s.name << ": " << c.max_rel_error << " at row "
                            << c.worst_row << " col " << c.worst_col;
      ++checked;
    }
  }
  EXPECT_GE(checked, 24);
  // The UH-60 loop (integrator in the controller: the l2 Gramian is the closed-loop one).
  const RealizationSearch uh60(models::uh60_plant(), test::uh60_companion_controller(), o);
  for (const StartingPoint& s : uh60.starting_points()) {
    const DerivativeCheck c = check_derivatives(uh60, s.x, 1e-5, 1e-6);
    EXPECT_TRUE(c.passed) << s.name << ": " << c.max_rel_error << " at row " << c.worst_row
                          << " col " << c.worst_col;
  }
}

TEST(RealizationSearch, StartsAreValidRealizationsOfTheSameController) {
  RealizationSearchOptions o;
  o.random_starts = 3;
  const RealizationSearch search(models::uh60_plant(), test::uh60_companion_controller(), o);
  std::vector<std::string> names;
  for (const StartingPoint& s : search.starting_points()) {
    names.push_back(s.name);
    const RealizationValidation v = validate_realization(search, s.x);
    EXPECT_TRUE(v.passed) << s.name << ": " << (v.reasons.empty() ? "" : v.reasons[0]);
    EXPECT_LT(v.eigenvalue_error, 1e-8);
    EXPECT_LT(v.frequency_response_error, 1e-9);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"identity", "modal", "balanced", "schur-qr",
                                             "random-0", "random-1", "random-2"}));
  EXPECT_TRUE(search.skipped_starts().empty());
}

// Repeated passes of the sensitivity balancing converge to a fixed point that does not depend on
// the coordinates the controller is given in, and a fixed point is a stationary point of Psi
// (the linearized model and Psi have the same gradient there, and the model is minimized).
TEST(SensitivityBalancing, FixedPointIsCoordinateFreeAndStationary) {
  const StateSpace tf = test::uh60_companion_controller();
  SensitivityBalancingOptions sb;
  sb.passes = 60;
  std::vector<double> psi;
  for (const StateSpace& k :
       {tf, balanced_realization(tf).system, normalized_modal_form(tf).system}) {
    const ClosedLoop cl = form_closed_loop(models::uh60_plant(), k);
    const SensitivityBalancing b = sensitivity_balancing_transform(cl, sb);
    const PsiOfTransform p(cl);
    MatrixXd g;
    psi.push_back(p.value_and_gradient(b.T, g));
    // Relative gradient (d Psi / d log T-scale): ||T^T grad|| / Psi.
    EXPECT_LT((b.T.transpose() * g).norm() / psi.back(), 1e-6);
  }
  EXPECT_NEAR(psi[1], psi[0], 1e-8 * psi[0]);
  EXPECT_NEAR(psi[2], psi[0], 1e-8 * psi[0]);
  // Random MIMO loops: the fixed point is stationary there too.
  std::mt19937 rng(81);
  for (int trial = 0; trial < 4; ++trial) {
    const test::PlantController pc = test::random_stable_pair(rng, 3, 2, 2, 2 + trial % 2, 0.0);
    const ClosedLoop cl = form_closed_loop(pc.plant, pc.controller);
    const SensitivityBalancing b = sensitivity_balancing_transform(cl, sb);
    MatrixXd g;
    const double v = PsiOfTransform(cl).value_and_gradient(b.T, g);
    EXPECT_LT((b.T.transpose() * g).norm() / v, 1e-6) << trial;
  }
  EXPECT_THROW(sensitivity_balancing_transform(form_closed_loop(models::uh60_plant(), tf),
                                               SensitivityBalancingOptions{0, {}}),
               InvalidArgument);
}

TEST(RealizationSearch, L2ScalingConstraintHoldsForTheDiagonalScaling) {
  RealizationSearchOptions o;
  o.l2_scaling = true;
  const RealizationSearch search(models::uh60_plant(), test::uh60_companion_controller(), o);
  // With W the controller-state Gramian, T = diag(sqrt(W_ii)) gives diag(T^-1 W T^-T) = 1.
  const VectorXd c0 = search.constraints(search.variables(MatrixXd::Identity(3, 3)));
  const MatrixXd T = c0.cwiseSqrt().asDiagonal();
  EXPECT_LT((search.constraints(search.variables(T)) - VectorXd::Ones(3)).norm(), 1e-12);
  EXPECT_EQ(search.constraint_lower_bounds(), VectorXd::Ones(3));
  EXPECT_EQ(search.constraint_upper_bounds(), VectorXd::Ones(3));
}

TEST(RealizationSearch, ConditionConstraintIsTheLogFrobeniusConditionNumber) {
  RealizationSearchOptions o;
  o.max_condition = 100.0;
  const RealizationSearch search(models::uh60_plant(), test::uh60_companion_controller(), o);
  const MatrixXd T = (Eigen::Vector3d() << 1.0, 2.0, 4.0).finished().asDiagonal();
  // ||T||_F ||T^-1||_F = sqrt(21) sqrt(1 + 1/4 + 1/16).
  EXPECT_NEAR(search.constraints(search.variables(T))(0),
              std::log(std::sqrt(21.0) * std::sqrt(1.3125)), 1e-14);
  EXPECT_NEAR(search.constraint_upper_bounds()(0), std::log(100.0), 1e-15);
}

TEST(RealizationValidation, RejectsCorruptedRealizationsAndTransforms) {
  const RealizationSearch search(models::uh60_plant(), test::uh60_companion_controller());
  const VectorXd x = search.starting_points()[3].x;  // schur-qr
  const StateSpace good = search.realization(search.transform(x));
  EXPECT_TRUE(validate_realization(search, x, good).passed);
  // One coefficient rounded badly: A(0, 0) moved by 1e-6 relative.
  MatrixXd A = good.A();
  A(0, 0) *= 1.0 + 1e-6;
  const RealizationValidation bad =
      validate_realization(search, x, StateSpace(A, good.B(), good.C(), good.D()));
  EXPECT_FALSE(bad.passed);
  EXPECT_GT(bad.frequency_response_error, 1e-9);
  // Nearly singular T and non-finite x.
  MatrixXd T = MatrixXd::Identity(3, 3);
  T(2, 2) = 1e-10;
  EXPECT_FALSE(validate_realization(search, search.variables(T)).passed);
  VectorXd nan = x;
  nan[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(validate_realization(search, nan).passed);
}

TEST(RealizationSearch, RejectsStaticControllersUnstableLoopsAndBadSizes) {
  const StateSpace plant = models::uh60_plant();
  EXPECT_THROW(RealizationSearch(plant, StateSpace::gain(MatrixXd::Constant(1, 1, 0.1))),
               InvalidArgument);
  const StateSpace unstable(MatrixXd::Constant(1, 1, 1.0), MatrixXd::Ones(1, 1),
                            MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1));
  const StateSpace integrator(MatrixXd::Zero(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                              MatrixXd::Zero(1, 1));
  EXPECT_THROW(RealizationSearch(unstable, integrator), InvalidArgument);
  const RealizationSearch search(plant, test::uh60_companion_controller());
  EXPECT_THROW(search.objective(VectorXd::Ones(4)), InvalidArgument);
  EXPECT_EQ(parse_realization_objective("rs"), RealizationObjective::RealRadius);
  EXPECT_THROW(parse_realization_objective("psy"), InvalidArgument);
}

// The SkipTrivial mask is fixed at T = I, so the searched value is not Psi_total of the
// transformed realization: the search refuses it instead of reporting a fake optimum.
TEST(RealizationSearch, RefusesTheSkipTrivialMask) {
  const StateSpace plant = models::uh60_plant();
  RealizationSearchOptions o;
  o.fragility.parameter_weighting = ParameterWeighting::SkipTrivial;
  EXPECT_THROW(RealizationSearch(plant, test::uh60_companion_controller(), o), InvalidArgument);
  // Why: at a T that fills the zero entries, the fixed-mask value differs from Psi_total of the
  // realization (which weights the new nonzeros).
  const ClosedLoop loop = form_closed_loop(plant, test::uh60_companion_controller());
  const PsiOfTransform fixed_mask(loop, o.fragility);
  std::mt19937 rng(3);
  const Eigen::MatrixXd T = test::random_transform(rng, test::uh60_companion_controller().order());
  const StateSpace k = similarity_transform(test::uh60_companion_controller(), T);
  const double realized = psi_total(form_closed_loop(plant, k), o.fragility);
  EXPECT_GT(std::abs(fixed_mask.value(T) - realized), 1e-3 * realized);
}

// Is sigma_2 of P(gamma*) a simple singular value at every frequency of the epigraph at x? Where
// it is double (sigma_2 = sigma_3, typical at the minimizing gamma of a crossing) mu_R is not
// differentiable and only the generalized gradient exists.
bool smooth_at(const RealizationSearch& search, const std::vector<double>& ws, const VectorXd& x) {
  const LoopFrequencyResponse response(search.loop());
  const MatrixXd T = search.transform(x);
  for (double w : ws) {
    Eigen::MatrixXcd G = response(w);
    transform_frequency_response(G, T, T.inverse());
    const RealMu rm = real_mu(G);
    const MatrixXd R = G.real(), I = G.imag();
    if (I.norm() <= 1e-14 * G.norm()) continue;  // real G: mu = sigma_1, checked below anyway
    MatrixXd P(2 * R.rows(), 2 * R.cols());
    P << R, -rm.gamma * I, I / rm.gamma, R;
    const VectorXd sv = Eigen::JacobiSVD<MatrixXd>(P).singularValues();
    if (sv.size() > 2 && sv(2) > (1 - 1e-4) * sv(1)) return false;
    if (rm.gamma < 1.0 && sv(0) < (1 + 1e-4) * sv(1)) return false;
  }
  return true;
}

// The epigraph constraints log mu_R(G_T(w_j)) - s: envelope-theorem gradients against central
// differences, on random MIMO loops (continuous and discrete) and the UH-60 loop, at every start
// where mu_R is differentiable (see smooth_at; the others are counted and skipped).
TEST(RealRadiusEpigraph, ConstraintJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(82);
  int checked = 0, nonsmooth = 0;
  const std::vector<double> ws{0.0, 0.7, 3.0};
  for (int trial = 0; trial < 8; ++trial) {
    const double h = trial % 2 ? 0.1 : 0.0;
    const test::PlantController pc =
        test::random_stable_pair(rng, 2 + trial % 3, 1 + trial % 2, 1 + (trial / 2) % 2, 2, h);
    const RealizationSearch search(pc.plant, pc.controller);
    const RealRadiusEpigraph epi(search, ws);
    for (const StartingPoint& s : epi.starting_points()) {
      // The start is feasible with its s = max_j log mu_j (one constraint active).
      EXPECT_LE(epi.constraints(s.x).maxCoeff(), 1e-12);
      if (!smooth_at(search, ws, s.x.head(search.dimension()))) {
        ++nonsmooth;
        continue;
      }
      const DerivativeCheck c = check_derivatives(epi, s.x, 1e-6, 1e-5);
      EXPECT_TRUE(c.passed) << trial << " " << s.name << ": " << c.max_rel_error << " row "
                            << c.worst_row << " col " << c.worst_col;
      ++checked;
    }
  }
  EXPECT_GE(checked, 20) << nonsmooth << " nonsmooth starts skipped";
  const RealizationSearch uh60(models::uh60_plant(), test::uh60_companion_controller());
  const std::vector<double> wu{0.0, 1.0, 13.5};
  const RealRadiusEpigraph epi(uh60, wu);
  for (const StartingPoint& s : epi.starting_points()) {
    if (s.name == "identity") continue;  // entries of 1e4 relative to the Schur/QR transform
    if (!smooth_at(uh60, wu, s.x.head(9))) continue;
    const DerivativeCheck c = check_derivatives(epi, s.x, 1e-6, 1e-5);
    EXPECT_TRUE(c.passed) << s.name << ": " << c.max_rel_error;
  }
  EXPECT_THROW(RealRadiusEpigraph(uh60, {}), InvalidArgument);
}

}  // namespace
}  // namespace keel
