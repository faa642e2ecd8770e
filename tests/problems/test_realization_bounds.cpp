// Bounds over all realizations (synthesis/realization_bounds.hpp, docs/references.md
// section 3b): the Psi_total lower bound is never above Psi_total(T) and the r_R upper bound never
// below r_R(T), on 10^4 transforms per case (random and near the min-Psi optimum) for 12 random
// loops (SISO and MIMO, continuous and discrete) and the two UH-60 plants; both bounds are
// invariant under T; the r_R bound's perturbation really puts a pole on the boundary; the
// published UH-60 figures (tabulated plant: 63.8 and 0.0221; radian-consistent r_R bound 0.63).
#include <gtest/gtest.h>
#include <chrono>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include "loop_util.hpp"
#include "models/uh60.hpp"
#include "problems/realization_search.hpp"
#include "solvers/registry.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/realization_bounds.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Case {
  std::string name;
  StateSpace plant, controller;
  FragilityOptions fragility;
};

std::vector<Case> bound_cases() {
  std::vector<Case> cases;
  cases.push_back({"uh60",
                   models::uh60_plant(models::Uh60Variant::RadianConsistent),
                   test::uh60_companion_controller(),
                   {}});
  cases.push_back({"uh60-deg",
                   models::uh60_plant(models::Uh60Variant::Tabulated),
                   test::uh60_companion_controller(),
                   {}});
  std::mt19937 rng(9001);
  for (int i = 0; i < 12; ++i) {
    const double h = i % 2 ? 0.1 : 0.0;
    const Index np = 2 + i % 3, nc = 1 + i % 4, m = 1 + (i / 3) % 2, p = 1 + (i / 2) % 2;
    const test::PlantController pc = test::random_stable_pair(rng, np, m, p, nc, h);
    Case c{"random-" + std::to_string(i) + (h > 0 ? " (discrete)" : " (continuous)") +
               " np=" + std::to_string(np) + " nc=" + std::to_string(nc) +
               " m=" + std::to_string(m) + " p=" + std::to_string(p),
           pc.plant,
           pc.controller,
           {}};
    // Eigenvalue weights carry through the bound: a third of the cases use the margin weights.
    if (i % 3 == 2) c.fragility.eigenvalue_weighting = EigenvalueWeighting::StabilityMargin;
    cases.push_back(c);
  }
  return cases;
}

// The UH-60 discrete loops as well (plant by ZOH, controller by Tustin at 0.01 s).
std::vector<Case> uh60_discrete_cases() {
  std::vector<Case> cases;
  for (const auto v : {models::Uh60Variant::RadianConsistent, models::Uh60Variant::Tabulated}) {
    cases.push_back({models::uh60_variant_name(v) + " discrete h = 0.01",
                     discretize(models::uh60_plant(v), 0.01),
                     discretize(test::uh60_companion_controller(), 0.01, Discretization::Tustin),
                     {}});
  }
  return cases;
}

// 10^4 transforms: a third random well-conditioned (I + noise, column scales), a third random
// Gaussian (possibly ill-conditioned), a third the min-Psi optimum T* perturbed by relative
// noise of 1e-4 .. 1 (where the bound is tightest).
std::vector<MatrixXd> transforms(std::mt19937& rng, const MatrixXd& T_opt, int count) {
  std::vector<MatrixXd> out;
  const Index n = T_opt.rows();
  std::uniform_real_distribution<double> log_scale(-4.0, 0.0);
  for (int j = 0; j < count; ++j) {
    MatrixXd T;
    if (j % 3 == 0) {
      T = test::random_transform(rng, n);
    } else if (j % 3 == 1) {
      T = test::random_matrix(rng, n, n);
    } else {
      const double s = std::pow(10.0, log_scale(rng));
      const MatrixXd E = test::random_matrix(rng, n, n);
      T = T_opt * (MatrixXd::Identity(n, n) + s * E);
    }
    if (std::abs(T.determinant()) > 1e-8 * std::pow(T.norm(), static_cast<double>(n))) {
      out.push_back(T);
    }
  }
  return out;
}

// The min-Psi optimum of `search` (default_solver(), nlopt:lbfgs where built, from the Schur/QR
// start, tolerance 1e-10).
MatrixXd min_psi_transform(const RealizationSearch& search) {
  const auto solver = make_solver(default_solver());
  SolverOptions so;
  so.tolerance = 1e-10;
  so.max_evaluations = 3000;
  VectorXd x0;
  for (const StartingPoint& s : search.starting_points()) {
    if (s.name == "schur-qr") x0 = s.x;
  }
  if (x0.size() == 0) x0 = search.starting_points().front().x;
  return search.transform(solver->solve(search, x0, so).x);
}

TEST(RealizationBounds, PsiBoundNeverAbovePsiOfTenThousandTransforms) {
  std::vector<Case> cases = bound_cases();
  for (Case& c : uh60_discrete_cases()) cases.push_back(c);
  std::mt19937 rng(17);
  int total = 0;
  for (const Case& c : cases) {
    RealizationSearchOptions o;
    o.fragility = c.fragility;
    const RealizationSearch search(c.plant, c.controller, o);
    const PsiLowerBound bound = psi_lower_bound(search.loop(), c.fragility);
    ASSERT_TRUE(bound.valid) << c.name << ": " << bound.reason;
    ASSERT_GT(bound.value, 0.0) << c.name;
    // The min-Psi optimum from the Schur/QR start: the bound must hold there too, and the gap
    // says how tight it is.
    const MatrixXd T_opt = min_psi_transform(search);
    const double psi_opt = search.psi(T_opt);
    ASSERT_TRUE(std::isfinite(psi_opt)) << c.name;
    EXPECT_LE(bound.value, psi_opt * (1 + 1e-12)) << c.name;
    double min_ratio = psi_opt / bound.value;
    int checked = 0;
    for (const MatrixXd& T : transforms(rng, T_opt, 10000)) {
      const double psi = search.psi(T);
      if (!std::isfinite(psi)) continue;
      ++checked;
      min_ratio = std::min(min_ratio, psi / bound.value);
      // Psi(T) is computed in floating point; the tolerance is rounding, not slack.
      ASSERT_LE(bound.value, psi * (1 + 1e-10)) << c.name << " T =\n" << T;
    }
    EXPECT_GE(checked, 9900) << c.name;
    total += checked;
    std::cout << "  " << c.name << ": Psi bound " << bound.value << ", min-Psi found " << psi_opt
              << " (gap " << psi_opt / bound.value - 1 << "), smallest Psi(T)/bound over "
              << checked << " T: " << min_ratio << "\n";
  }
  EXPECT_GE(total, 16 * 9900);
}

// 10^4 transforms per case (the same 10^4 as one test would draw, seed 23), dealt to three
// shards in consecutive triples, one of each kind (three ctest tests of about 6 s each instead of
// one of 18 s: the r_R of one case, random-7, costs 1.4 ms per T against 10 to 40 us for the
// others).
constexpr int kRadiusShards = 3;
constexpr int kInstrumentedStride = test::kInstrumented ? 8 : 1;

void radius_bound_shard(int shard) {
  std::vector<Case> cases = bound_cases();
  for (Case& c : uh60_discrete_cases()) cases.push_back(c);
  int valid = 0;  // over all cases: at least 12 have an r_R bound
  for (const Case& c : cases) {
    valid += real_radius_upper_bound(RealizationSearch(c.plant, c.controller, {}).loop()).valid;
  }
  EXPECT_GE(valid, 12);
  std::mt19937 rng(23);
  for (const Case& c : cases) {
    RealizationSearchOptions o;
    // A coarser grid than the default (40 points + the always-included w = 0, Nyquist and the
    // lightly damped pole frequencies, with Brent refinement): r_R from fewer frequencies is
    // never below the full one (it is 1 / a max over a subset), so the check is stronger.
    o.radius.grid_points = 40;
    // The scan alone (no certificate): its r_R is never below the certified one (it is 1 / a
    // peak found on the way), so checking it against the bound is the stronger check, and 10^4
    // transforms stay cheap.
    o.radius.certify = false;
    const RealizationSearch search(c.plant, c.controller, o);
    const RadiusUpperBound bound = real_radius_upper_bound(search.loop());
    if (!bound.valid) {
      // Allowed only when no G_cc(s0) has a real eigenvalue; say so in the log.
      std::cout << "  " << c.name << ": no r_R bound (" << bound.reason << ")\n";
      EXPECT_EQ(bound.reason, "no real eigenvalue of G_cc at the real boundary point(s)");
      continue;
    }
    // Centred on the min-Psi optimum, whose r_R is typically far better than the given
    // realization's (UH-60 TF form: 100x), so that the transforms come near the bound.
    double max_ratio = 0.0;
    int checked = 0, index = 0;
    const auto start = std::chrono::steady_clock::now();
    for (const MatrixXd& T : transforms(rng, min_psi_transform(search), 10000)) {
      // Whole triples; under the sanitizers (150 s a shard there) every eighth triple of the shard.
      if ((index++ / kRadiusShards) % (kRadiusShards * kInstrumentedStride) != shard) continue;
      const double rr = search.real_radius(T);
      ++checked;
      max_ratio = std::max(max_ratio, rr / bound.value);
      ASSERT_LE(rr, bound.value * (1 + 1e-9)) << c.name << " T =\n" << T;
    }
    EXPECT_GE(checked, 3300 / kInstrumentedStride) << c.name;
    std::cout << "  " << c.name << ": r_R bound " << bound.value
              << " at s0 = " << bound.boundary_point << ", largest r_R(T)/bound over " << checked
              << " T: " << max_ratio << " ("
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
              << " s)\n";
  }
}

TEST(RealizationBounds, RadiusBoundNeverBelowRadiusOfTenThousandTransforms0) {
  radius_bound_shard(0);
}
TEST(RealizationBounds, RadiusBoundNeverBelowRadiusOfTenThousandTransforms1) {
  radius_bound_shard(1);
}
TEST(RealizationBounds, RadiusBoundNeverBelowRadiusOfTenThousandTransforms2) {
  radius_bound_shard(2);
}

// Both bounds depend only on T-invariant quantities: the bound of the transformed loop is the
// same, and the r_R bound's perturbation (built in the transformed loop) has norm `value` and
// puts a closed-loop eigenvalue on the boundary point s0.
TEST(RealizationBounds, BoundsAreInvariantAndTheDestabilizerIsExact) {
  std::mt19937 rng(5);
  std::vector<Case> cases = bound_cases();
  for (Case& c : uh60_discrete_cases()) cases.push_back(c);
  int destabilizers = 0;
  for (const Case& c : cases) {
    const ClosedLoop cl = form_closed_loop(c.plant, c.controller);
    const PsiLowerBound pb = psi_lower_bound(cl, c.fragility);
    const RadiusUpperBound rb = real_radius_upper_bound(cl);
    for (int j = 0; j < 5; ++j) {
      const MatrixXd T = test::random_transform(rng, c.controller.order());
      const ClosedLoop t = form_closed_loop(c.plant, similarity_transform(c.controller, T));
      const PsiLowerBound pt = psi_lower_bound(t, c.fragility);
      ASSERT_TRUE(pt.valid);
      EXPECT_NEAR(pt.value, pb.value, 1e-8 * pb.value) << c.name;
      const RadiusUpperBound rt = real_radius_upper_bound(t);
      ASSERT_EQ(rt.valid, rb.valid) << c.name;
      if (!rt.valid) continue;
      EXPECT_NEAR(rt.value, rb.value, 1e-8 * rb.value) << c.name;
      const Eigen::JacobiSVD<MatrixXd> svd(rt.destabilizing_perturbation);
      EXPECT_NEAR(svd.singularValues()(0), rt.value, 1e-12 * rt.value) << c.name;
      // A_cl + M1 Delta M2 has the eigenvalue s0: s0 I - A' is singular (relative sigma_min).
      MatrixXd E = -t.A_cl(t.X + rt.destabilizing_perturbation);
      E.diagonal().array() += rt.boundary_point;
      const Eigen::JacobiSVD<MatrixXd> e(E);
      const VectorXd sv = e.singularValues();
      EXPECT_LT(sv(sv.size() - 1), 1e-9 * sv(0)) << c.name;
      ++destabilizers;
    }
  }
  EXPECT_GE(destabilizers, 50);
}

// docs/references.md section 3b: tabulated UH-60 plant, unit weights: Psi bound about 63.8 (best
// realization found about 67.4), r_R bound 0.0221; radian-consistent plant: r_R bound about 0.63.
TEST(RealizationBounds, Uh60FiguresOfReferences) {
  const ClosedLoop deg = form_closed_loop(models::uh60_plant(models::Uh60Variant::Tabulated),
                                          test::uh60_companion_controller());
  const PsiLowerBound pb = psi_lower_bound(deg);
  ASSERT_TRUE(pb.valid);
  EXPECT_NEAR(pb.value, 63.8, 0.05);
  const RadiusUpperBound rb = real_radius_upper_bound(deg);
  ASSERT_TRUE(rb.valid);
  EXPECT_NEAR(rb.value, 0.0221, 0.00005);
  EXPECT_EQ(rb.boundary_point, 0.0);
  const ClosedLoop rad = form_closed_loop(models::uh60_plant(models::Uh60Variant::RadianConsistent),
                                          test::uh60_companion_controller());
  const RadiusUpperBound rr = real_radius_upper_bound(rad);
  ASSERT_TRUE(rr.valid);
  EXPECT_NEAR(rr.value, 0.63, 0.005);
  std::cout << "  uh60-deg: Psi bound " << pb.value << ", r_R bound " << rb.value
            << "; uh60: Psi bound " << psi_lower_bound(rad).value << ", r_R bound " << rr.value
            << "\n";
}

// Option sets without a realization-independent bound say so instead of giving a number.
TEST(RealizationBounds, OptionsWithoutABoundAreRefusedWithAReason) {
  const ClosedLoop cl = form_closed_loop(models::uh60_plant(), test::uh60_companion_controller());
  FragilityOptions mult, skip, dist;
  mult.perturbation = Perturbation::Multiplicative;
  skip.parameter_weighting = ParameterWeighting::SkipTrivial;
  dist.sensitivity_of = SensitivityOf::StabilityDistance;
  for (const FragilityOptions& o : {mult, skip, dist}) {
    const PsiLowerBound b = psi_lower_bound(cl, o);
    EXPECT_FALSE(b.valid);
    EXPECT_FALSE(b.reason.empty());
    EXPECT_TRUE(std::isnan(psi_gap(100.0, b)));
  }
  EXPECT_NE(psi_lower_bound(cl, mult).reason.find("multiplicative"), std::string::npos);
  EXPECT_NE(psi_lower_bound(cl, skip).reason.find("mask"), std::string::npos);
  // Static controller: nothing to transform, no r_R bound; the Psi bound is Psi itself.
  const StateSpace k0(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(1, 0),
                      MatrixXd::Constant(1, 1, 0.2));
  std::mt19937 rng(3);
  const StateSpace p = test::random_system(rng, 2, 1, 1, true, false);
  const ClosedLoop s = form_closed_loop(p, k0);
  if (s.A_cl().eigenvalues().real().maxCoeff() < 0.0) {
    EXPECT_FALSE(real_radius_upper_bound(s).valid);
    const PsiLowerBound b = psi_lower_bound(s);
    ASSERT_TRUE(b.valid);
    EXPECT_NEAR(b.value, psi_total(s), 1e-10 * psi_total(s));
  }
  // An unstable loop has r_R(T) = 0 for every T: the bound is 0.
  const StateSpace unstable(MatrixXd::Constant(1, 1, 0.5), MatrixXd::Ones(1, 1),
                            MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1));
  const StateSpace k1(MatrixXd::Constant(1, 1, -1.0), MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1),
                      MatrixXd::Zero(1, 1));
  const RadiusUpperBound u = real_radius_upper_bound(form_closed_loop(unstable, k1));
  EXPECT_TRUE(u.valid);
  EXPECT_EQ(u.value, 0.0);
  // Gaps: Psi / bound - 1 and r / bound.
  PsiLowerBound pb;
  pb.valid = true;
  pb.value = 50.0;
  EXPECT_DOUBLE_EQ(psi_gap(60.0, pb), 0.2);
  RadiusUpperBound rb;
  rb.valid = true;
  rb.value = 0.5;
  EXPECT_DOUBLE_EQ(radius_ratio(0.25, rb), 0.5);
}

}  // namespace
}  // namespace keel
