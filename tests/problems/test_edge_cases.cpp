// Numerical edge cases of the fragility measures and the realization search (the table
// with the documented behaviour is docs/edge-cases.md): repeated and defective closed-loop
// eigenvalues, poles on the stability boundary, unstable loops, non-minimal and static
// controllers, singular T during a search, NaN/Inf/exceptions in solver callbacks, the time limit,
// and a controller of order 100. Expected values come from closed forms, finite differences of
// recomputed eigenvalues and invariants, never from the code under test.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <complex>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <string>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "models/uh60.hpp"
#include "problems/realization_search.hpp"
#include "require_solvers.hpp"
#include "solvers/multistart.hpp"
#include "solvers/registry.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/stability_radius.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using test::contains;

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Scalar-entry state-space model from row-major lists.
StateSpace ss(Index n, Index m, Index p, std::initializer_list<double> a,
              std::initializer_list<double> b, std::initializer_list<double> c,
              std::initializer_list<double> d, double h = 0.0) {
  auto fill = [](Index r, Index cols, std::initializer_list<double> v) {
    MatrixXd M(r, cols);
    Index i = 0;
    for (double x : v) M(i / cols, i % cols) = x, ++i;
    return M;
  };
  return StateSpace(fill(n, n, a), fill(n, m, b), fill(p, n, c), fill(p, m, d), h);
}

// Psi_total (unit weights, additive, every entry) by central differences of recomputed
// eigenvalues: sum_k sum_ij |d lambda_k / d X_ij|^2, eigenvalues matched to the nearest one of
// the unperturbed loop (distinct eigenvalues only).
double psi_by_finite_differences(const ClosedLoop& cl, double h = 1e-6) {
  const VectorXcd ev = Eigen::EigenSolver<MatrixXd>(cl.A_cl()).eigenvalues();
  auto nearest = [&](const MatrixXd& X, cd lambda) {
    const VectorXcd e = Eigen::EigenSolver<MatrixXd>(cl.A_cl(X)).eigenvalues();
    Index best = 0;
    for (Index q = 1; q < e.size(); ++q)
      if (std::abs(e[q] - lambda) < std::abs(e[best] - lambda)) best = q;
    return e[best];
  };
  double total = 0.0;
  for (Index i = 0; i < cl.X.rows(); ++i) {
    for (Index j = 0; j < cl.X.cols(); ++j) {
      MatrixXd Xp = cl.X, Xm = cl.X;
      Xp(i, j) += h;
      Xm(i, j) -= h;
      for (Index k = 0; k < ev.size(); ++k) {
        total += std::norm((nearest(Xp, ev[k]) - nearest(Xm, ev[k])) / (2 * h));
      }
    }
  }
  return total;
}

// Max relative difference of two controllers' frequency responses at a few frequencies.
double tf_difference(const StateSpace& a, const StateSpace& b) {
  double worst = 0.0;
  for (double w : {0.0, 0.1, 0.7, 1.0, 3.0, 20.0}) {
    const Eigen::MatrixXcd ka = a.frequency_response(w), kb = b.frequency_response(w);
    worst = std::max(worst, (ka - kb).norm() / std::max(kb.norm(), 1e-300));
  }
  return worst;
}

// ---------------------------------------------------------------------------------------------
// Repeated eigenvalues.

// Two identical, decoupled first-order loops (the x/y symmetry of a quadrotor): every
// closed-loop eigenvalue is double and semisimple (A_cl = blkdiag(A1, A1) up to ordering).
struct TwinLoop {
  StateSpace plant = ss(2, 2, 2, {-2, 0, 0, -2}, {1, 0, 0, 1}, {1, 0, 0, 1}, {0, 0, 0, 0});
  // Cross gains d12, d21 couple the copies; d22 detunes the second copy.
  StateSpace controller(double d12 = 0.0, double d21 = 0.0, double d22 = 0.0) const {
    return ss(2, 2, 2, {-1, 0, 0, -1}, {1, 0, 0, 1}, {-0.5, 0, 0, -0.5}, {0, d12, d21, d22});
  }
  double psi(double d12, double d21, double d22) const {
    return psi_total(form_closed_loop(plant, controller(d12, d21, d22)));
  }
};

TEST(EdgeCases, RepeatedSemisimpleEigenvalueMakesPsiUndefined) {
  const TwinLoop twin;
  const ClosedLoop cl = form_closed_loop(twin.plant, twin.controller());
  // A1 = [-2 -0.5; 1 -1]: eigenvalues (-3 +- j)/2, each twice; the eigenvectors are well
  // conditioned (the two copies are orthogonal), so the condition test alone cannot catch this.
  const EigenSensitivities s = closed_loop_eigen_sensitivity(cl);
  EXPECT_LT(s.eigenvector_condition, 10.0);
  // Why Psi has no value here: within each double eigenvalue any basis of the eigenspace is a
  // valid pair of eigenvectors, and sum ||a_k||^2 ||b_k||^2 changes with it. So Psi of loops
  // that split the eigenvalues has different limits along different directions: detuning one
  // copy keeps the copies' eigenvectors, cross gains (eps, 4 eps) mix them non-orthogonally.
  const double detuned = twin.psi(0, 0, 1e-6), mixed = twin.psi(1e-6, 4e-6, 0);
  ASSERT_TRUE(std::isfinite(detuned) && std::isfinite(mixed));
  EXPECT_NEAR(twin.psi(0, 0, 1e-8), detuned, 1e-4 * detuned);  // each limit exists
  EXPECT_NEAR(twin.psi(1e-8, 4e-8, 0), mixed, 1e-4 * mixed);
  EXPECT_GT(std::abs(detuned - mixed), 0.05 * detuned) << detuned << " vs " << mixed;
  // A split loop is an ordinary one: Psi is its finite-difference value.
  const ClosedLoop split = form_closed_loop(twin.plant, twin.controller(1e-3, 4e-3, 0));
  EXPECT_NEAR(psi_total(split), psi_by_finite_differences(split, 1e-6), 1e-4 * psi_total(split));
  // So keel reports the measure as undefined at the repeated eigenvalue itself.
  EXPECT_FALSE(s.well_defined);
  EXPECT_TRUE(std::isinf(s.eigenvector_error));
  EXPECT_TRUE(std::isinf(psi_total(cl)));
  EXPECT_EQ(fwl_stability_measure(cl).mu, 0.0);
  EXPECT_THROW(PsiOfTransform{cl}, NumericalError);
  // The search cannot start from it (its objective would depend on the eigensolver's basis).
  try {
    RealizationSearch search(twin.plant, twin.controller());
    ADD_FAILURE() << "search accepted a loop with repeated eigenvalues";
  } catch (const NumericalError& e) {
    EXPECT_TRUE(contains(e.what(), "repeated or defective")) << e.what();
  }
  // The stability radii do not need eigenvectors: r_R of the twin loop is that of one copy
  // (a block-diagonal perturbation of one copy is allowed; a coupled one cannot do better than
  // 1 / sup mu_R, checked against the single loop).
  const ClosedLoop one =
      form_closed_loop(ss(1, 1, 1, {-2}, {1}, {1}, {0}), ss(1, 1, 1, {-1}, {1}, {-0.5}, {0}));
  EXPECT_LE(real_stability_radius(cl).radius, real_stability_radius(one).radius * (1 + 1e-9));
  EXPECT_GT(real_stability_radius(cl).radius, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Defective eigenvalues that rounding splits: A_cl = [-2 -1/4; 1 -1] has the double eigenvalue
// -3/2 with a single eigenvector (A_cl + 3/2 I = [-1/2 -1/4; 1 1/2] != 0 has rank 1). The
// computed eigenvalues are split by ~1e-8, so the eigenvector matrix has condition ~1e8, below
// max_eigenvector_condition (1e10).
// Distinct but badly conditioned eigenvalues are not an edge case: the UH-60 loop with the
// unscaled modal (real Jordan) controller has eigenvector condition ~1e7 and an eigenvector error
// bound ~0.05, far below the split Jordan block's 37 and below max_eigenvector_error; its Psi is
// a (poor) value, and PsiOfTransform at T = I and a similar realization give the same.
TEST(EdgeCases, IllConditionedDistinctEigenvaluesKeepAFinitePsi) {
  const StateSpace tf = controllable_companion(models::uh60_pitch_controller());
  const StateSpace modal = modal_form(tf).system;
  const ClosedLoop cl = form_closed_loop(models::uh60_plant(), modal);
  const EigenSensitivities s = closed_loop_eigen_sensitivity(cl);
  EXPECT_TRUE(s.well_defined);
  EXPECT_GT(s.eigenvector_condition, 1e6);
  EXPECT_GT(s.eigenvector_error, 1e-3);
  EXPECT_LT(s.eigenvector_error, FragilityOptions{}.max_eigenvector_error);
  const double psi = psi_total(cl);
  ASSERT_TRUE(std::isfinite(psi));
  EXPECT_GT(psi, 1e10);
  const PsiOfTransform of_t(cl);
  EXPECT_NEAR(of_t.value(MatrixXd::Identity(3, 3)), psi, 1e-9 * psi);
  // Psi is a function of the realization: the TF-form loop's PsiOfTransform at the modal
  // transform gives the same value to the eigenvector error bound.
  const PsiOfTransform from_tf(form_closed_loop(models::uh60_plant(), tf));
  EXPECT_NEAR(from_tf.value(modal_form(tf).T), psi, 2 * s.eigenvector_error * psi);
}

TEST(EdgeCases, DefectiveEigenvalueSplitByRoundingIsUndefined) {
  for (double h : {0.0, 0.1}) {
    SCOPED_TRACE(h);
    // Discrete: A_cl = [1/2 -1/100; 1 3/10] has the double eigenvalue 2/5 (trace 4/5,
    // det 3/20 + 1/100 = 4/25), also defective.
    const StateSpace plant =
        h > 0 ? ss(1, 1, 1, {0.5}, {1}, {1}, {0}, h) : ss(1, 1, 1, {-2}, {1}, {1}, {0});
    const StateSpace ctrl =
        h > 0 ? ss(1, 1, 1, {0.3}, {1}, {-0.01}, {0}, h) : ss(1, 1, 1, {-1}, {1}, {-0.25}, {0});
    const ClosedLoop cl = form_closed_loop(plant, ctrl);
    const MatrixXd N = cl.A_cl() - (h > 0 ? 0.4 : -1.5) * MatrixXd::Identity(2, 2);
    ASSERT_LT((N * N).norm(), 1e-15);  // nilpotent: a Jordan block
    ASSERT_GT(N.norm(), 0.1);
    const EigenSensitivities s = closed_loop_eigen_sensitivity(cl);
    EXPECT_FALSE(s.well_defined) << "cond " << s.eigenvector_condition;
    // The error bound is what catches it when rounding splits the block (the condition of the
    // eigenvectors alone would let a finite, meaningless Psi through).
    FragilityOptions condition_only;
    condition_only.max_eigenvector_error = kInf;
    const double psi_condition_only = psi_total(cl, condition_only);
    std::cout << "defective, h = " << h << ": eigenvalues " << s.eigenvalues.transpose()
              << ", eigenvector condition " << s.eigenvector_condition << ", error bound "
              << s.eigenvector_error << ", Psi with the condition test only " << psi_condition_only
              << "\n";
    if (std::isfinite(psi_condition_only)) {
      EXPECT_GT(s.eigenvector_error, FragilityOptions{}.max_eigenvector_error);
    }
    EXPECT_TRUE(std::isinf(psi_total(cl)));
    EXPECT_THROW(PsiOfTransform{cl}, NumericalError);
    EXPECT_THROW(RealizationSearch(plant, ctrl), NumericalError);
    // The loop is stable and r_R is defined: a 1x1... r_R > 0.
    EXPECT_GT(real_stability_radius(cl).radius, 0.0);
  }
}

// ---------------------------------------------------------------------------------------------
// Poles on the stability boundary (exact in binary): continuous s = 0 and s = +-j, discrete
// z = 1 and z = exp(+-j pi/3).
struct BoundaryCase {
  std::string name;
  StateSpace plant, controller;
  std::vector<cd> boundary_eigenvalues;
};

// max |(A_cl 1)_i|: zero when every row of A_cl sums to zero.
double A_times_ones(const ClosedLoop& cl) {
  return (cl.A_cl() * VectorXd::Ones(cl.A_cl().rows())).cwiseAbs().maxCoeff();
}

std::vector<BoundaryCase> boundary_cases() {
  const double h = 0.1;
  return {
      // A_cl = [-1 1; 1 -1]: eigenvalues 0 and -2.
      {"s=0", ss(1, 1, 1, {-1}, {1}, {1}, {0}), ss(1, 1, 1, {-1}, {1}, {1}, {0}), {0.0}},
      // A_cl = [-0.3 0.2 0.1; 0.1 -0.7 0.6; 0.25 0.35 -0.6] (plant 0 with B_p = C_p = I): every
      // row sums to 0, so A_cl (1, 1, 1)^T = 0; the computed eigenvalue is -8e-17, on the
      // "stable" side of the boundary.
      {"s=0 (rounded)",
       ss(2, 2, 2, {0, 0, 0, 0}, {1, 0, 0, 1}, {1, 0, 0, 1}, {0, 0, 0, 0}),
       ss(1, 2, 2, {-0.6}, {0.25, 0.35}, {0.1, 0.6}, {-0.3, 0.2, 0.1, -0.7}),
       {0.0}},
      // A_cl = [-1 -2; 1 1]: trace 0, det 1: eigenvalues +-j.
      {"s=+-j",
       ss(1, 1, 1, {-1}, {1}, {1}, {0}),
       ss(1, 1, 1, {1}, {1}, {-2}, {0}),
       {cd(0, 1), cd(0, -1)}},
      // A_cl = [1/4 -3/16; 1 5/4]: trace 3/2, det 1/2: eigenvalues 1 and 1/2.
      {"z=1",
       ss(1, 1, 1, {0.25}, {1}, {1}, {0}, h),
       ss(1, 1, 1, {1.25}, {1}, {-0.1875}, {0}, h),
       {1.0}},
      // A_cl = [1/2 -3/4; 1 1/2]: trace 1, det 1: eigenvalues exp(+-j pi/3).
      {"z=exp(+-j pi/3)",
       ss(1, 1, 1, {0.5}, {1}, {1}, {0}, h),
       ss(1, 1, 1, {0.5}, {1}, {-0.75}, {0}, h),
       {std::polar(1.0, std::acos(-1.0) / 3), std::polar(1.0, -std::acos(-1.0) / 3)}},
  };
}

TEST(EdgeCases, PolesOnTheBoundary) {
  for (const BoundaryCase& c : boundary_cases()) {
    SCOPED_TRACE(c.name);
    const ClosedLoop cl = form_closed_loop(c.plant, c.controller);
    const VectorXcd ev = Eigen::EigenSolver<MatrixXd>(cl.A_cl()).eigenvalues();
    for (cd z : c.boundary_eigenvalues) {
      double d = kInf;
      for (Index k = 0; k < ev.size(); ++k) d = std::min(d, std::abs(ev[k] - z));
      ASSERT_LT(d, 1e-14) << "the loop has no eigenvalue at " << z;
      if (c.name == "s=0 (rounded)") {
        EXPECT_LT(std::abs(A_times_ones(cl)), 1e-16);
      }
    }
    // The real and complex radii are 0 (no perturbation is needed), whichever side of the
    // boundary rounding puts the computed eigenvalue.
    const RealStabilityRadius rr = real_stability_radius(cl);
    std::cout << c.name << ": computed eigenvalues " << ev.transpose() << ", r_R " << rr.radius
              << ", r_C " << complex_stability_radius(cl).radius << ", Psi " << psi_total(cl)
              << "\n";
    EXPECT_LE(rr.radius, 1e-12);
    EXPECT_LE(complex_stability_radius(cl).radius, 1e-12);
    EXPECT_LE(fwl_stability_measure(cl).mu, 1e-12);
    // Psi is a sensitivity, defined at simple boundary eigenvalues: it equals the finite
    // difference value.
    const double psi = psi_total(cl);
    EXPECT_NEAR(psi, psi_by_finite_differences(cl), 1e-5 * psi);
    // Stability-margin weights 1/dist^2 are infinite: refused when the computed eigenvalue is
    // on the boundary or outside; the rounded case gets a weight of order 1e32.
    FragilityOptions margin;
    margin.eigenvalue_weighting = EigenvalueWeighting::StabilityMargin;
    if (c.name != "s=0 (rounded)") {
      EXPECT_THROW(psi_total(cl, margin), InvalidArgument);
    }
    // The search refuses the loop as not stable.
    try {
      RealizationSearch search(c.plant, c.controller);
      ADD_FAILURE() << "search accepted a loop with a pole on the boundary";
    } catch (const InvalidArgument& e) {
      EXPECT_TRUE(contains(e.what(), "the closed loop is not stable")) << e.what();
    }
  }
}

// s = 0: Psi in closed form. A_cl = [-1 1; 1 -1] is symmetric, so y_k = x_k: x = (1, 1)/sqrt2
// (lambda = 0) and (1, -1)/sqrt2 (lambda = -2); M1 = M2 = I, so a_k = b_k = x_k and
// Psi = sum_k ||x_k||^4 = 2.
TEST(EdgeCases, PsiAtAPoleAtTheOriginIsTheClosedForm) {
  const BoundaryCase c = boundary_cases()[0];
  EXPECT_NEAR(psi_total(form_closed_loop(c.plant, c.controller)), 2.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Unstable closed loops.
TEST(EdgeCases, UnstableLoopIntoMeasuresAndSearch) {
  for (double h : {0.0, 0.1}) {
    SCOPED_TRACE(h);
    // Continuous: A_cl = [1 1; 1 -1] (eigenvalues +-sqrt2). Discrete: A_cl = [1.5 1; 1 0.5]
    // (eigenvalues 1 +- sqrt(1.25)... i.e. 2.118 and -0.118).
    const StateSpace plant =
        h > 0 ? ss(1, 1, 1, {1.5}, {1}, {1}, {0}, h) : ss(1, 1, 1, {1}, {1}, {1}, {0});
    const StateSpace ctrl =
        h > 0 ? ss(1, 1, 1, {0.5}, {1}, {1}, {0}, h) : ss(1, 1, 1, {-1}, {1}, {1}, {0});
    const ClosedLoop cl = form_closed_loop(plant, ctrl);
    EXPECT_EQ(real_stability_radius(cl).radius, 0.0);
    EXPECT_EQ(complex_stability_radius(cl).radius, 0.0);
    EXPECT_EQ(fwl_stability_measure(cl).mu, 0.0);
    EXPECT_EQ(fwl_stability_measure(cl).bits, -1);
    const StabilityRadiiOfTransform radii(cl);
    EXPECT_FALSE(radii.stable());
    EXPECT_EQ(radii.real(MatrixXd::Identity(1, 1)).radius, 0.0);
    EXPECT_EQ(radii.complex(MatrixXd::Identity(1, 1)).radius, 0.0);
    // Psi is a sensitivity and does not need stability: symmetric A_cl, M1 = M2 = I, so
    // Psi = sum_k ||x_k||^4 = 2 (as at s = 0 above), and it matches finite differences.
    EXPECT_NEAR(psi_total(cl), 2.0, 1e-12);
    EXPECT_NEAR(psi_total(cl), psi_by_finite_differences(cl), 1e-6);
    FragilityOptions margin;
    margin.eigenvalue_weighting = EigenvalueWeighting::StabilityMargin;
    try {
      psi_total(cl, margin);
      ADD_FAILURE() << "stability-margin weights on an unstable loop";
    } catch (const InvalidArgument& e) {
      EXPECT_TRUE(contains(e.what(), "need a stable closed loop")) << e.what();
    }
    try {
      RealizationSearch search(plant, ctrl);
      ADD_FAILURE() << "search accepted an unstable loop";
    } catch (const InvalidArgument& e) {
      EXPECT_TRUE(contains(e.what(), "the closed loop is not stable")) << e.what();
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Static controllers: no T.
TEST(EdgeCases, StaticControllerMeasuresAndRefusedSearch) {
  // Plant 2 * 3 / (s + 2), u = k y with k = 0.1: lambda = -2 + 6k = -1.4, d lambda / dk = 6:
  // Psi = 36; r_R = 1.4 / 6 (the real Delta on k that moves lambda to 0).
  const StateSpace plant = ss(1, 1, 1, {-2}, {2}, {3}, {0});
  const StateSpace gain = StateSpace::gain(MatrixXd::Constant(1, 1, 0.1));
  const ClosedLoop cl = form_closed_loop(plant, gain);
  EXPECT_NEAR(psi_total(cl), 36.0, 1e-12);
  EXPECT_NEAR(real_stability_radius(cl).radius, 1.4 / 6.0, 1e-12);
  EXPECT_NEAR(complex_stability_radius(cl).radius, 1.4 / 6.0, 1e-9);
  const PsiOfTransform psi(cl);
  EXPECT_EQ(psi.controller_order(), 0);
  EXPECT_NEAR(psi.value(MatrixXd(0, 0)), 36.0, 1e-12);
  try {
    RealizationSearch search(plant, gain);
    ADD_FAILURE() << "search accepted a static controller";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "RealizationSearch: static controller (n_c = 0): no T to search");
  }
}

// ---------------------------------------------------------------------------------------------
// Non-minimal controllers: state 1 is the minimal part 1/(s + 1); state 2 (pole -2) is
// uncontrollable (B row 0) but observable; state 3 (pole -3) is controllable but unobservable
// (C column 0). Transfer function: 1/(s + 1) exactly. Their poles stay closed-loop eigenvalues.
StateSpace nonminimal_controller() {
  return ss(3, 1, 1, {-1, 0, 0, 0, -2, 0, 0, 0, -3}, {1, 0, 1}, {-1, 0.5, 0}, {0});
}

TEST(EdgeCases, NonMinimalControllerSearchKeepsTheTransferFunction) {
  KEEL_REQUIRE_SOLVERS("ceres:lbfgs", "ipopt", "nlopt:bobyqa", "nlopt:lbfgs");
  const StateSpace plant = ss(2, 1, 1, {0, 1, -2, -3}, {0, 1}, {1, 0}, {0});  // 1/((s+1)(s+2))
  const StateSpace K = nonminimal_controller();
  for (double w : {0.0, 0.5, 2.0}) {
    const cd s(0, w);
    EXPECT_LT(std::abs(K.frequency_response(w)(0, 0) - (-1.0) / (s + 1.0)), 1e-15);
  }
  const ClosedLoop cl = form_closed_loop(plant, K);
  const VectorXcd ev = Eigen::EigenSolver<MatrixXd>(cl.A_cl()).eigenvalues();
  for (double pole : {-2.0, -3.0}) {
    double d = kInf;
    for (Index k = 0; k < ev.size(); ++k) d = std::min(d, std::abs(ev[k] - pole));
    EXPECT_LT(d, 1e-12) << "hidden mode " << pole << " is not a closed-loop eigenvalue";
  }
  // Psi is defined (distinct closed-loop eigenvalues) and is the finite-difference value.
  const double psi = psi_total(cl);
  EXPECT_NEAR(psi, psi_by_finite_differences(cl), 1e-5 * psi);
  // The search runs; the balanced start cannot be built for a non-minimal controller.
  const RealizationSearch search(plant, K);
  bool balanced_skipped = false;
  for (const std::string& r : search.skipped_starts()) balanced_skipped |= contains(r, "balanced");
  EXPECT_TRUE(balanced_skipped);
  // Psi has no minimizer: scaling the unobservable state 3 by t divides its entries of b_k by t
  // for every eigenvalue, and multiplies the a_k entry only of its own eigenvalue -3 (the left
  // eigenvectors of the others vanish there, state 3 feeds nothing), whose product term
  // (alpha + t^2) / t^2 decreases too; so Psi decreases as t grows and T becomes singular.
  double last = kInf;
  for (double t : {1.0, 10.0, 100.0, 1e3, 1e4}) {
    MatrixXd T = MatrixXd::Identity(3, 3);
    T(2, 2) = t;
    const double p = search.psi(T);
    EXPECT_LT(p, last) << "t = " << t;
    last = p;
  }
  // Whatever the solvers do along that valley, a result is accepted only if it is a valid
  // realization of the same controller (cond(T) <= 1e8, transfer function kept); one that ran
  // off to an ill-conditioned T is rejected with the cond(T) reason.
  const auto validator = [&](const VectorXd& x) {
    const RealizationValidation v = validate_realization(search, x);
    return v.reasons.empty() ? std::string() : v.reasons.front();
  };
  SolverOptions o;
  o.tolerance = 1e-14;
  o.max_evaluations = o.max_iterations = 3000;
  int ran_off = 0;  // runs that ended at cond(T) > 1e8
  for (const std::string name : {"nlopt:lbfgs", "ceres:lbfgs", "ipopt", "nlopt:bobyqa"}) {
    SCOPED_TRACE(name);
    const MultiStartResult ms =
        multi_start(*make_solver(name), search, search.starting_points(), o, validator);
    for (const MultiStartRun& run : ms.runs) {
      const MatrixXd T = search.transform(run.result.x);
      const double cond =
          T.jacobiSvd().singularValues()(0) / T.jacobiSvd().singularValues()(T.rows() - 1);
      std::cout << name << " from " << run.start << " (Psi " << std::exp(run.start_objective)
                << "): " << to_string(run.result.status) << ", cond(T) " << cond << ", Psi "
                << std::exp(run.result.objective)
                << (run.accepted ? " accepted" : " not accepted: ") << run.result.message << "\n";
      if (run.accepted) {
        EXPECT_LE(cond, 1e8);
        EXPECT_LT(tf_difference(search.realization(T), K), 1e-9);
        EXPECT_LT(run.result.objective, std::log(psi));
      } else if (run.result.status == SolverStatus::Failed && cond > 1e8) {
        EXPECT_TRUE(contains(run.result.message, "cond(T)")) << run.result.message;
      }
      if (cond > 1e8) {
        EXPECT_FALSE(run.accepted);
        ++ran_off;
      }
    }
  }
  // The valley is real: at least one solver follows it past cond(T) = 1e8 (ceres:lbfgs does,
  // to ~1e9), and is rejected.
  EXPECT_GE(ran_off, 1);
}

// ---------------------------------------------------------------------------------------------
// Singular and ill-conditioned T during a search.

// The unobservable state of the non-minimal controller has no lower bound on its share of Psi:
// scaling it by t multiplies its b_c entry by 1/t and the a_c entry of its own eigenvalue by t,
// so Psi decreases towards its infimum as t -> infinity, i.e. as T becomes singular... (checked
// below: Psi(diag(1, 1, t)) is decreasing in t).
TEST(EdgeCases, SingularTransformsAreGuardedAndReported) {
  KEEL_REQUIRE_SOLVERS("ceres:lbfgs", "ipopt", "nlopt:lbfgs", "nlopt:neldermead");
  const RealizationSearch search(models::uh60_plant(), test::uh60_companion_controller());
  const Index n = search.controller_order();
  // Exactly singular T: the objective throws NumericalError with the reason.
  MatrixXd T0 = MatrixXd::Identity(n, n);
  T0(n - 1, n - 1) = 0.0;
  try {
    search.objective(search.variables(T0));
    ADD_FAILURE() << "objective at a singular T";
  } catch (const NumericalError& e) {
    EXPECT_TRUE(contains(e.what(), "T is singular")) << e.what();
  }
  // A start there: every solver reports failed with the message, nothing is accepted.
  const auto validator = [&](const VectorXd& x) {
    const RealizationValidation v = validate_realization(search, x);
    std::string r;
    for (const std::string& reason : v.reasons) r += (r.empty() ? "" : "; ") + reason;
    return r;
  };
  for (const std::string name : {"nlopt:lbfgs", "ceres:lbfgs", "ipopt", "nlopt:neldermead"}) {
    SCOPED_TRACE(name);
    const MultiStartResult ms = multi_start(*make_solver(name), search,
                                            {{"singular", search.variables(T0)}}, {}, validator);
    ASSERT_EQ(ms.runs.size(), 1u);
    EXPECT_EQ(ms.runs[0].result.status, SolverStatus::Failed) << ms.runs[0].result.message;
    EXPECT_TRUE(contains(ms.runs[0].result.message, "T is singular")) << ms.runs[0].result.message;
    EXPECT_FALSE(ms.runs[0].accepted);
    EXPECT_EQ(ms.best_run(), nullptr);
  }
  // cond(T) = 1e12: the objective is finite, the validation refuses the point with the reason.
  MatrixXd T12 = MatrixXd::Identity(n, n);
  T12(n - 1, n - 1) = 1e-12;
  const RealizationValidation v = validate_realization(search, search.variables(T12));
  EXPECT_FALSE(v.passed);
  ASSERT_EQ(v.reasons.size(), 1u);
  EXPECT_EQ(v.reasons[0], "cond(T) = 1.000e+12 exceeds 1.000e+08");
  EXPECT_NEAR(v.condition, 1e12, 1e-3 * 1e12);
}

// A converged run at an ill-conditioned T is turned into a failure by the validator: Nelder-Mead
// with a zero tolerance budget... (the accept path itself is what matters: accept_if_valid).
TEST(EdgeCases, ConvergedRunAtIllConditionedTIsRejected) {
  const RealizationSearch search(models::uh60_plant(), test::uh60_companion_controller());
  const Index n = search.controller_order();
  MatrixXd T = MatrixXd::Identity(n, n);
  T(0, 0) = 1e10;
  MultiStartRun run;
  run.result.status = SolverStatus::Converged;
  run.result.x = search.variables(T);
  accept_if_valid(run, [&](const VectorXd& x) {
    const RealizationValidation v = validate_realization(search, x);
    return v.passed ? std::string() : v.reasons.front();
  });
  EXPECT_FALSE(run.accepted);
  EXPECT_EQ(run.result.status, SolverStatus::Failed);
  EXPECT_TRUE(contains(run.result.message, "validation failed: cond(T) = ")) << run.result.message;
}

// ---------------------------------------------------------------------------------------------
// Faults injected into the callbacks of a real RealizationSearch (UH-60, TF-form controller).
class FaultySearch : public Problem {
 public:
  enum class Fault { NaNObjective, InfObjective, NaNGradient, Throw, Slow };
  FaultySearch(const RealizationSearch& search, Fault fault, long after)
      : search_(search), fault_(fault), after_(after) {}
  std::string name() const override { return "faulty-" + search_.name(); }
  Index dimension() const override { return search_.dimension(); }
  std::vector<StartingPoint> starting_points() const override { return search_.starting_points(); }
  VectorXd lower_bounds() const override { return search_.lower_bounds(); }
  VectorXd upper_bounds() const override { return search_.upper_bounds(); }
  double objective(const Eigen::Ref<const VectorXd>& x) const override {
    const double f = search_.objective(x);
    if (++calls_ <= after_) return f;
    switch (fault_) {
      case Fault::NaNObjective:
        return std::numeric_limits<double>::quiet_NaN();
      case Fault::InfObjective:
        return kInf;
      case Fault::Throw:
        throw NumericalError("injected: eigensolver gave up");
      case Fault::Slow: {
        const auto t0 = std::chrono::steady_clock::now();
        while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(2)) {
        }
        return f;
      }
      case Fault::NaNGradient:
        return f;
    }
    return f;
  }
  VectorXd gradient(const Eigen::Ref<const VectorXd>& x) const override {
    VectorXd g = search_.gradient(x);
    if (fault_ == Fault::NaNGradient && calls_ > after_) g[0] = std::nan("");
    return g;
  }
  ProblemCapabilities capabilities() const override { return search_.capabilities(); }

 private:
  const RealizationSearch& search_;
  Fault fault_;
  long after_;
  mutable long calls_ = 0;
};

TEST(EdgeCases, NanInfAndExceptionsInARealSearchAreFailed) {
  KEEL_REQUIRE_SOLVERS("ceres:lbfgs", "ipopt", "nlopt:bobyqa", "nlopt:lbfgs", "nlopt:neldermead",
                       "nlopt:slsqp");
  const RealizationSearch search(models::uh60_plant(), test::uh60_companion_controller());
  const std::vector<StartingPoint> starts{search.starting_points()[0]};  // identity: far away
  struct Expect {
    FaultySearch::Fault fault;
    std::string message;
  };
  for (const Expect& e : {Expect{FaultySearch::Fault::NaNObjective, "objective returned nan"},
                          Expect{FaultySearch::Fault::InfObjective, "objective returned inf"},
                          Expect{FaultySearch::Fault::NaNGradient, "gradient has a NaN/Inf entry"},
                          Expect{FaultySearch::Fault::Throw, "injected: eigensolver gave up"}}) {
    for (const std::string name : {"nlopt:lbfgs", "nlopt:slsqp", "ceres:lbfgs", "ipopt",
                                   "nlopt:bobyqa", "nlopt:neldermead"}) {
      SCOPED_TRACE(name + " / " + e.message);
      if (e.fault == FaultySearch::Fault::NaNGradient && name.find("bobyqa") != std::string::npos)
        continue;  // derivative-free: never asks for the gradient
      if (e.fault == FaultySearch::Fault::NaNGradient &&
          name.find("neldermead") != std::string::npos)
        continue;
      const FaultySearch faulty(search, e.fault, 3);
      bool validated = false;
      const MultiStartResult ms =
          multi_start(*make_solver(name), faulty, starts, {}, [&](const VectorXd&) {
            validated = true;
            return std::string();
          });
      const SolverResult& r = ms.runs.at(0).result;
      EXPECT_EQ(r.status, SolverStatus::Failed) << r.message;
      EXPECT_TRUE(contains(r.message, e.message)) << r.message;
      EXPECT_FALSE(ms.runs[0].accepted);
      EXPECT_FALSE(validated);  // only converged runs are validated
      EXPECT_EQ(ms.best_run(), nullptr);
    }
  }
}

TEST(EdgeCases, TimeLimitOnARealSearchIsMaxTime) {
  KEEL_REQUIRE_SOLVERS("ceres:lbfgs", "ipopt", "nlopt:bobyqa", "nlopt:lbfgs");
  const RealizationSearch search(models::uh60_plant(), test::uh60_companion_controller());
  const FaultySearch slow(search, FaultySearch::Fault::Slow, 0);  // 2 ms per evaluation
  for (const std::string name : {"nlopt:lbfgs", "ceres:lbfgs", "ipopt", "nlopt:bobyqa"}) {
    SCOPED_TRACE(name);
    SolverOptions o;
    o.time_limit = 0.02;
    const MultiStartResult ms =
        multi_start(*make_solver(name), slow, {search.starting_points()[0]}, o);
    const SolverResult& r = ms.runs.at(0).result;
    EXPECT_EQ(r.status, SolverStatus::MaxTime) << r.message;
    EXPECT_FALSE(ms.runs[0].accepted);
    EXPECT_LT(r.objective_evaluations, 20);
    EXPECT_LT(r.wall_time_seconds, 0.5);
    EXPECT_TRUE(std::isfinite(r.objective));  // the point reached is still reported
  }
  // Without the injected delay: the real r_R objective (about 0.1-0.2 ms per evaluation) under a
  // 1 ms limit with BOBYQA, which needs ~100 evaluations.
  RealizationSearchOptions ro;
  ro.objective = RealizationObjective::RealRadius;
  const RealizationSearch rs(models::uh60_plant(), test::uh60_companion_controller(), ro);
  SolverOptions o;
  o.time_limit = 1e-3;
  const SolverResult r = make_solver("nlopt:bobyqa")->solve(rs, rs.starting_points()[0].x, o);
  EXPECT_EQ(r.status, SolverStatus::MaxTime) << r.message << " after " << r.objective_evaluations;
}

// ---------------------------------------------------------------------------------------------
// Controller order 100 on a small stable plant.
long peak_rss_kib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  }
  struct rusage u {};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// Order 100 (order 40 under the sanitizers, where the dense eigenvector work of 102 states
// takes minutes).
TEST(EdgeCases, ControllerOfOrder100) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs");
  const int order = test::kInstrumented ? 40 : 100;
  const auto t0 = std::chrono::steady_clock::now();
  const long rss0 = peak_rss_kib();
  std::mt19937 rng(100);
  const test::PlantController pc = test::random_stable_pair(rng, 2, 1, 1, order, 0.0);
  const ClosedLoop cl = form_closed_loop(pc.plant, pc.controller);
  ASSERT_EQ(cl.A_cl().rows(), order + 2);
  const EigenSensitivities s = closed_loop_eigen_sensitivity(cl);
  ASSERT_TRUE(s.well_defined) << s.eigenvector_condition << " " << s.eigenvector_error;
  const double psi = psi_total(cl);
  ASSERT_TRUE(std::isfinite(psi));
  // Psi at T = I and its gradient along a random direction against central differences.
  const PsiOfTransform P(cl);
  MatrixXd G;
  EXPECT_NEAR(P.value_and_gradient(MatrixXd::Identity(order, order), G), psi, 1e-9 * psi);
  const MatrixXd T = test::random_transform(rng, order), D = test::random_matrix(rng, order, order);
  const double h = 1e-6;
  const double fd = (P.value(T + h * D) - P.value(T - h * D)) / (2 * h);
  P.value_and_gradient(T, G);
  EXPECT_NEAR((G.array() * D.array()).sum(), fd, 1e-5 * std::abs(fd));
  // The value at T equals Psi of the explicitly transformed loop (recomputed eigenvectors).
  const double psiT = psi_total(form_closed_loop(pc.plant, similarity_transform(pc.controller, T)));
  EXPECT_NEAR(P.value(T), psiT, 1e-6 * psiT);

  const auto t1 = std::chrono::steady_clock::now();
  // A short search.
  const RealizationSearch search(pc.plant, pc.controller);
  const auto t2 = std::chrono::steady_clock::now();
  SolverOptions o;
  o.max_evaluations = 30;
  const VectorXd x0 = search.starting_points()[0].x;  // identity
  const SolverResult r = make_solver("nlopt:lbfgs")->solve(search, x0, o);
  EXPECT_TRUE(r.status == SolverStatus::Converged || r.status == SolverStatus::MaxIterations)
      << to_string(r.status) << ": " << r.message;
  EXPECT_LT(r.objective, search.objective(x0));
  const auto t3 = std::chrono::steady_clock::now();
  const RealizationValidation v = validate_realization(search, r.x);
  const auto t4 = std::chrono::steady_clock::now();
  EXPECT_TRUE(v.passed) << (v.reasons.empty() ? "" : v.reasons.front());
  const StateSpace KT = search.realization(search.transform(r.x));
  EXPECT_LT(tf_difference(KT, pc.controller), 1e-9);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long rss1 = peak_rss_kib();
  const auto sec = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  std::cout << "order " << order << ": peak RSS " << rss1 / 1024.0 << " MiB (" << rss0 / 1024.0
            << " MiB before the test), " << seconds << " s in all: loop + Psi + gradient checks "
            << sec(t0, t1) << " s, RealizationSearch setup (starts, r_R grid) " << sec(t1, t2)
            << " s, solve " << r.wall_time_seconds << " s (" << r.objective_evaluations
            << " evaluations, " << to_string(r.status) << "), validation " << sec(t3, t4)
            << " s; Psi " << std::exp(search.objective(x0)) << " -> " << v.psi << ", cond(T) "
            << v.condition << ", TF error " << v.frequency_response_error << "\n";
}

}  // namespace
}  // namespace keel
