// Finite-word-length measures (synthesis/fwl_measures.hpp): the closed-loop L2 sensitivity and
// the roundoff noise gain against an independent Octave computation (tests/fixtures/
// generate_fwl.m: frequency-domain trapezoid integration on the unit circle, direct dlyap
// Gramians on the explicitly l2-scaled realization, hsvd), their analytic gradients in T against
// central differences, and the invariances of the transform classes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include "synthesis/eigen.hpp"

#include "base/error.hpp"
#include "fixture_io.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/fwl_measures.hpp"
#include "synthesis/state_space.hpp"

namespace keel {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using test::Json;
using test::to_matrix;

struct FwlCase {
  std::string name;
  StateSpace plant, controller;
  Json data;
};

const Json& fwl_fixture() {
  static const Json j = test::load_fixture("fwl.json");
  return j;
}

FwlCase fwl_case(std::size_t k) {
  const Json& c = fwl_fixture().at("cases")[k];
  const double h = c.at("h").get<double>();
  const MatrixXd Bp = to_matrix(c.at("Bp")), Cp = to_matrix(c.at("Cp"));
  StateSpace plant(to_matrix(c.at("Ap")), Bp, Cp, MatrixXd::Zero(Cp.rows(), Bp.cols()), h);
  StateSpace ctrl(to_matrix(c.at("Ac")), to_matrix(c.at("Bc")), to_matrix(c.at("Cc")),
                  to_matrix(c.at("Dc")), h);
  return {c.at("name").get<std::string>(), plant, ctrl, c};
}

FwlCase fwl_case_named(const std::string& name) {
  const Json& cases = fwl_fixture().at("cases");
  for (std::size_t k = 0; k < cases.size(); ++k)
    if (cases[k].at("name").get<std::string>() == name) return fwl_case(k);
  throw std::runtime_error("fwl.json: no case " + name);
}

double fwl_rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

FwlChannels fwl_full_channels() {
  FwlChannels ch;
  ch.measurement_noise = true;
  ch.output_u = true;
  return ch;
}

StateSpace fwl_transformed(const StateSpace& c, const MatrixXd& T) {
  const MatrixXd Ti = T.inverse();
  return StateSpace(Ti * c.A() * T, Ti * c.B(), c.C() * T, c.D(), c.sample_time());
}

// A random non-orthogonal T: I + 0.4 * standard normal (cond ~ 2-10).
MatrixXd fwl_random_T(std::mt19937& rng, Index n) {
  std::normal_distribution<double> g;
  MatrixXd T = MatrixXd::Identity(n, n);
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) T(i, j) += 0.4 * g(rng);
  return T;
}

// Max over entries of |analytic - central difference| / max |analytic|.
template <class F>
double fwl_gradient_error(const F& f, const MatrixXd& T) {
  MatrixXd G;
  f.value_and_gradient(T, G);
  MatrixXd fd(T.rows(), T.cols());
  for (Index j = 0; j < T.cols(); ++j)
    for (Index i = 0; i < T.rows(); ++i) {
      const double step = 1e-5 * std::max(1.0, std::abs(T(i, j)));
      MatrixXd Tp = T, Tm = T;
      Tp(i, j) += step;
      Tm(i, j) -= step;
      fd(i, j) = (f.value(Tp) - f.value(Tm)) / (2.0 * step);
    }
  return (G - fd).cwiseAbs().maxCoeff() / G.cwiseAbs().maxCoeff();
}

TEST(FwlMeasures, AgreeWithOctaveFrequencyIntegrationAndGramians) {
  const Json& cases = fwl_fixture().at("cases");
  ASSERT_GE(cases.size(), 10u);
  int mimo = 0, at_1e8 = 0;
  double worst_l2 = 0.0, worst_noise = 0.0, worst_mr = 0.0, worst_ill = 0.0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const FwlCase c = fwl_case(k);
    SCOPED_TRACE(c.name);
    if (!c.plant.is_siso()) ++mimo;
    // 1e-8, or 10x the spread of two Octave Gramian solvers when the realization is
    // ill-conditioned (the UH-60 companion form, cond(A_cl) ~ 2e7: 3.6e-6).
    const double tol = c.data.at("tolerance").get<double>();
    ASSERT_GE(tol, 1e-8);
    ASSERT_LE(tol, 1e-5);
    if (tol == 1e-8) ++at_1e8;
    const ClosedLoop loop = form_closed_loop(c.plant, c.controller);
    for (const bool full : {false, true}) {
      for (const bool skip : {false, true}) {
        L2SensitivityOptions o;
        if (full) o.channels = fwl_full_channels();
        o.parameter_weighting = skip ? ParameterWeighting::SkipTrivial : ParameterWeighting::All;
        const std::string key =
            std::string("l2_") + (full ? "wv_yu_" : "w_y_") + (skip ? "skip" : "all");
        const double expected = c.data.at(key).get<double>();
        const double got = l2_sensitivity(loop, o);
        EXPECT_LE(fwl_rel(got, expected), tol) << key << ": " << got << " vs " << expected;
        (tol == 1e-8 ? worst_l2 : worst_ill) =
            std::max(tol == 1e-8 ? worst_l2 : worst_ill, fwl_rel(got, expected));
      }
    }
    for (const bool skip : {false, true}) {
      const std::string kind = skip ? "skip" : "all";
      RoundoffNoiseOptions o;
      o.parameter_weighting = skip ? ParameterWeighting::SkipTrivial : ParameterWeighting::All;
      for (const std::string scaling : {"none", "l2_w", "l2_wv"}) {
        o.scaling = scaling == "none" ? DynamicRangeScaling::None : DynamicRangeScaling::L2;
        o.channels = FwlChannels{};
        o.channels.measurement_noise = scaling == "l2_wv";
        const RoundoffNoise n = roundoff_noise(loop, o);
        const double ey = c.data.at("noise_" + scaling + "_" + kind + "_y").get<double>();
        const double eu = c.data.at("noise_" + scaling + "_" + kind + "_u").get<double>();
        EXPECT_LE(fwl_rel(n.gain_y, ey), tol) << scaling << " " << kind << " y";
        EXPECT_LE(fwl_rel(n.gain_u, eu), tol) << scaling << " " << kind << " u";
        double& w = tol == 1e-8 ? worst_noise : worst_ill;
        w = std::max({w, fwl_rel(n.gain_y, ey), fwl_rel(n.gain_u, eu)});
        // The transform class at T = I gives the same gains (output y, then output u).
        const MatrixXd I = MatrixXd::Identity(loop.controller_order, loop.controller_order);
        EXPECT_LE(fwl_rel(RoundoffNoiseOfTransform(loop, o).value(I), ey), tol);
        RoundoffNoiseOptions ou = o;
        ou.channels.output_y = false;
        ou.channels.output_u = true;
        EXPECT_LE(fwl_rel(RoundoffNoiseOfTransform(loop, ou).value(I), eu), tol);
        EXPECT_NEAR(n.power_y, n.gain_y / 12.0, 1e-15 * n.gain_y);
      }
    }
    if (c.data.contains("mullis_roberts_min")) {
      const double v = mullis_roberts_gain(c.controller);
      const double mn = mullis_roberts_minimum(c.controller);
      EXPECT_LE(fwl_rel(v, c.data.at("mullis_roberts_value").get<double>()), 1e-8);
      EXPECT_LE(fwl_rel(mn, c.data.at("mullis_roberts_min").get<double>()), 1e-8);
      EXPECT_LE(mn, v * (1.0 + 1e-12));
      worst_mr = std::max({worst_mr, fwl_rel(v, c.data.at("mullis_roberts_value").get<double>()),
                           fwl_rel(mn, c.data.at("mullis_roberts_min").get<double>())});
    }
  }
  EXPECT_GE(mimo, 4);
  EXPECT_GE(at_1e8, 10);
  std::printf(
      "max relative error vs Octave (%d loops at 1e-8): L2 sensitivity %.2e, noise gain "
      "%.2e, Mullis-Roberts %.2e; ill-conditioned loops (both measures) %.2e\n",
      at_1e8, worst_l2, worst_noise, worst_mr, worst_ill);
}

TEST(FwlMeasures, GradientsMatchCentralDifferences) {
  std::mt19937 rng(2525);
  double worst = 0.0;
  for (const std::string name :
       {"siso4_current_companion", "mimo2x2_predictor", "mimo3x2_current", "mimo2x3_current"}) {
    SCOPED_TRACE(name);
    const FwlCase c = fwl_case_named(name);
    const ClosedLoop loop = form_closed_loop(c.plant, c.controller);
    const MatrixXd T = fwl_random_T(rng, loop.controller_order);
    for (const auto w : {ParameterWeighting::All, ParameterWeighting::SkipTrivial}) {
      for (const bool full : {false, true}) {
        L2SensitivityOptions lo;
        lo.parameter_weighting = w;
        if (full) lo.channels = fwl_full_channels();
        const double el = fwl_gradient_error(L2SensitivityOfTransform(loop, lo), T);
        EXPECT_LE(el, 1e-6) << "L2 sensitivity, full " << full;
        RoundoffNoiseOptions no;
        no.parameter_weighting = w;
        if (full) no.channels = fwl_full_channels();
        for (const auto s : {DynamicRangeScaling::None, DynamicRangeScaling::L2}) {
          no.scaling = s;
          const double en = fwl_gradient_error(RoundoffNoiseOfTransform(loop, no), T);
          EXPECT_LE(en, 1e-6) << "noise gain, full " << full;
          worst = std::max(worst, en);
        }
        worst = std::max(worst, el);
      }
      RoundoffNoiseOptions co;
      co.parameter_weighting = w;
      const double ec = fwl_gradient_error(RoundoffNoiseOfTransform(c.controller, co), T);
      EXPECT_LE(ec, 1e-6) << "controller alone";
      worst = std::max(worst, ec);
    }
  }
  std::printf("max relative gradient error (central differences): %.2e\n", worst);
}

TEST(FwlMeasures, TransformClassesMatchDirectComputationOnTransformedLoops) {
  std::mt19937 rng(2526);
  for (const std::string name : {"siso3_current_similar", "mimo3x2_predictor_similar",
                                 "mimo2x2_random_order2", "siso1_current"}) {
    SCOPED_TRACE(name);
    const FwlCase c = fwl_case_named(name);
    const ClosedLoop loop = form_closed_loop(c.plant, c.controller);
    const Index nc = loop.controller_order;
    for (const bool full : {false, true}) {
      L2SensitivityOptions lo;  // All: SkipTrivial's mask is fixed at T = I by design
      RoundoffNoiseOptions no;
      if (full) lo.channels = no.channels = fwl_full_channels();
      const L2SensitivityOfTransform l2(loop, lo);
      const RoundoffNoiseOfTransform noise(loop, no);
      for (int trial = 0; trial < 3; ++trial) {
        const MatrixXd T = fwl_random_T(rng, nc);
        const ClosedLoop lt = form_closed_loop(c.plant, fwl_transformed(c.controller, T));
        EXPECT_LE(fwl_rel(l2.value(T), l2_sensitivity(lt, lo)), 1e-10);
        EXPECT_LE(fwl_rel(noise.value(T), roundoff_noise(lt, no).gain), 1e-10);
        // l2-scaled noise gain: invariant under a diagonal scaling of the states.
        Eigen::VectorXd d(nc);
        for (Index i = 0; i < nc; ++i) d[i] = (i % 2 ? -1.0 : 1.0) * std::pow(3.0, i - 1.0);
        EXPECT_LE(fwl_rel(noise.value(T * d.asDiagonal()), noise.value(T)), 1e-11);
        // ... and so is the roundoff_noise of the explicitly l2-scaled realization.
        const RoundoffNoise rn = roundoff_noise(lt, no);
        const MatrixXd S = rn.state_scaling.asDiagonal();
        const ClosedLoop ls =
            form_closed_loop(c.plant, fwl_transformed(fwl_transformed(c.controller, T), S));
        RoundoffNoiseOptions none = no;
        none.scaling = DynamicRangeScaling::None;
        EXPECT_LE(fwl_rel(roundoff_noise(ls, none).gain, rn.gain), 1e-10);
        RoundoffNoise rs = roundoff_noise(ls, no);
        EXPECT_LE((rs.state_scaling - Eigen::VectorXd::Ones(nc)).cwiseAbs().maxCoeff(), 1e-10);
      }
    }
  }
}

TEST(FwlMeasures, UnscaledNoiseGainIsNotScaleInvariantButL2ScaledIs) {
  const FwlCase c = fwl_case_named("mimo2x2_current_similar");
  const ClosedLoop loop = form_closed_loop(c.plant, c.controller);
  const Index nc = loop.controller_order;
  MatrixXd D = MatrixXd::Identity(nc, nc);
  D(0, 0) = 10.0;
  RoundoffNoiseOptions o;
  o.scaling = DynamicRangeScaling::None;
  const RoundoffNoiseOfTransform raw(loop, o);
  EXPECT_GT(fwl_rel(raw.value(D), raw.value(MatrixXd::Identity(nc, nc))), 1e-3);
  o.scaling = DynamicRangeScaling::L2;
  const RoundoffNoiseOfTransform scaled(loop, o);
  EXPECT_LE(fwl_rel(scaled.value(D), scaled.value(MatrixXd::Identity(nc, nc))), 1e-12);
}

// Worst-case scaling against an independent computation: the peak gains from r to each
// controller state by a long-double sum of |C A^k B| over 20,000 steps, the loop transformed by
// T = diag(s) and its unscaled gain; and invariance under a diagonal scaling of the realization.
TEST(FwlMeasures, WorstCaseScalingIsThePeakGainScaledGain) {
  int checked = 0;
  for (const std::string name : {"mimo2x2_current_similar", "siso4_current_companion"}) {
    const FwlCase c = fwl_case_named(name);
    const ClosedLoop loop = form_closed_loop(c.plant, c.controller);
    const Index nc = loop.controller_order, n = loop.plant_order + nc;
    const Index m = c.plant.inputs();
    // x(k+1) = A_cl x + [B_p; 0] w (the default channel: disturbance at the plant input).
    const MatrixXd A = loop.A_cl();
    MatrixXd B = MatrixXd::Zero(n, m);
    B.topRows(loop.plant_order) = c.plant.B();
    Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic> P = B.cast<long double>();
    const auto Al = A.cast<long double>();
    Eigen::Matrix<long double, Eigen::Dynamic, 1> peak =
        Eigen::Matrix<long double, Eigen::Dynamic, 1>::Zero(nc);
    for (int k = 0; k < 20000; ++k) {
      peak += P.bottomRows(nc).cwiseAbs().rowwise().sum();
      P = Al * P;
    }
    RoundoffNoiseOptions wc;
    wc.scaling = DynamicRangeScaling::WorstCase;
    const RoundoffNoise r = roundoff_noise(loop, wc);
    for (Index i = 0; i < nc; ++i) {
      EXPECT_LE(fwl_rel(r.state_scaling[i], static_cast<double>(peak[i])), 1e-5) << name;
      EXPECT_GE(r.state_scaling[i], static_cast<double>(peak[i]) * (1 - 1e-12)) << name;
    }
    const MatrixXd T = r.state_scaling.asDiagonal();
    RoundoffNoiseOptions none;
    none.scaling = DynamicRangeScaling::None;
    const RoundoffNoise direct =
        roundoff_noise(form_closed_loop(c.plant, fwl_transformed(c.controller, T)), none);
    EXPECT_LE(fwl_rel(r.gain, direct.gain), 1e-9) << name;
    // A diagonal rescaling of the realization changes nothing after worst-case scaling.
    MatrixXd D = MatrixXd::Identity(nc, nc);
    D(0, 0) = 7.0;
    const RoundoffNoise rescaled =
        roundoff_noise(form_closed_loop(c.plant, fwl_transformed(c.controller, D)), wc);
    EXPECT_LE(fwl_rel(rescaled.gain, r.gain), 1e-6) << name;
    ++checked;
  }
  EXPECT_EQ(checked, 2);
}

TEST(FwlMeasures, SkipTrivialDropsExactEntriesAndRows) {
  // Companion-form controller: X has exact 0 / 1 entries, and the state rows 1..n-1 of
  // [B_c A_c] are shifts (0 / 1 only), computed exactly.
  const FwlCase c = fwl_case_named("siso4_current_companion");
  const ClosedLoop loop = form_closed_loop(c.plant, c.controller);
  L2SensitivityOptions all, skip;
  skip.parameter_weighting = ParameterWeighting::SkipTrivial;
  EXPECT_LT(l2_sensitivity(loop, skip), l2_sensitivity(loop, all));
  RoundoffNoiseOptions na, ns;
  ns.parameter_weighting = ParameterWeighting::SkipTrivial;
  const RoundoffNoise ra = roundoff_noise(loop, na), rs = roundoff_noise(loop, ns);
  EXPECT_EQ(ra.noisy_rows.sum(), 5.0);
  EXPECT_EQ(rs.noisy_rows.sum(), 2.0);  // u and the last state row
  EXPECT_LT(rs.gain, ra.gain);
}

TEST(FwlMeasures, StaticControllerHasNoStateRows) {
  // n_c = 0: X = D_c only, T is 0 x 0. SISO first-order plant x+ = a x + b (u + w), y = c x,
  // u = d y: A_cl = a + b d c, H_L (u-injection -> y) = H_R (w -> y) = c b / (z - A_cl).
  const double a = 0.8, b = 0.5, cp = 2.0, d = -0.3, h = 0.1;
  const StateSpace plant(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                         MatrixXd::Constant(1, 1, cp), MatrixXd::Zero(1, 1), h);
  const StateSpace ctrl = StateSpace::gain(MatrixXd::Constant(1, 1, d), h);
  const ClosedLoop loop = form_closed_loop(plant, ctrl);
  const double A = a + b * d * cp, g = cp * b;
  // (c b)^2 / (z - A)^2 has impulse response g^2 (k - 1) A^(k - 2), k >= 2; sum of squares
  // g^4 sum_j (j + 1)^2 A^(2j) = g^4 (1 + A^2) / (1 - A^2)^3.
  const double expected = std::pow(g, 4) * (1.0 + A * A) / std::pow(1.0 - A * A, 3);
  EXPECT_LE(fwl_rel(l2_sensitivity(loop), expected), 1e-12);
  const L2SensitivityOfTransform l2(loop);
  MatrixXd G;
  EXPECT_LE(fwl_rel(l2.value_and_gradient(MatrixXd(0, 0), G), expected), 1e-12);
  EXPECT_EQ(G.size(), 0);
  // Noise: one rounded row (u), gain at y = sum_k (c A^k b)^2 = g^2 / (1 - A^2).
  RoundoffNoiseOptions o;
  const RoundoffNoise n = roundoff_noise(loop, o);
  EXPECT_LE(fwl_rel(n.gain_y, g * g / (1.0 - A * A)), 1e-12);
  EXPECT_LE(fwl_rel(RoundoffNoiseOfTransform(loop, o).value(MatrixXd(0, 0)), n.gain_y), 1e-12);
}

TEST(FwlMeasures, BadInputAndUndefinedCases) {
  const FwlCase c = fwl_case_named("mimo2x2_predictor");
  const ClosedLoop loop = form_closed_loop(c.plant, c.controller);
  L2SensitivityOptions lo;
  lo.channels.output_y = false;
  EXPECT_THROW(l2_sensitivity(loop, lo), InvalidArgument);
  lo = {};
  lo.channels.input_disturbance = false;
  EXPECT_THROW(L2SensitivityOfTransform(loop, lo), InvalidArgument);
  RoundoffNoiseOptions no;
  no.scaling = DynamicRangeScaling::WorstCase;
  try {
    RoundoffNoiseOfTransform t(loop, no);
    ADD_FAILURE() << "WorstCase accepted by the transform class";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("scaling"), std::string::npos) << e.what();
  }
  no = {};
  no.quantization_step = 0.0;
  EXPECT_THROW(roundoff_noise(loop, no), InvalidArgument);
  no = {};
  no.channels.input_disturbance = false;  // nothing to scale by
  EXPECT_THROW(roundoff_noise(loop, no), InvalidArgument);
  no.scaling = DynamicRangeScaling::None;  // fine without scaling
  EXPECT_TRUE(std::isfinite(roundoff_noise(loop, no).gain));
  // Continuous loop.
  const StateSpace pc(-MatrixXd::Identity(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                      MatrixXd::Zero(1, 1));
  const StateSpace cc(-MatrixXd::Identity(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                      MatrixXd::Zero(1, 1));
  const ClosedLoop cont = form_closed_loop(pc, cc);
  try {
    l2_sensitivity(cont);
    ADD_FAILURE() << "continuous loop accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("continuous loop"), std::string::npos) << e.what();
  }
  EXPECT_THROW(roundoff_noise(cont), InvalidArgument);
  EXPECT_THROW(mullis_roberts_gain(cc), InvalidArgument);
  RoundoffNoiseOptions alone;
  alone.channels.output_u = true;  // the controller alone has no channel choice
  EXPECT_THROW(RoundoffNoiseOfTransform(c.controller, alone), InvalidArgument);
  // Unstable discrete loop: +inf from the plain functions, NumericalError from the classes.
  const StateSpace pu(2.0 * MatrixXd::Identity(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                      MatrixXd::Zero(1, 1), 0.1);
  const StateSpace cu(0.5 * MatrixXd::Identity(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1),
                      MatrixXd::Zero(1, 1), 0.1);
  const ClosedLoop unstable = form_closed_loop(pu, cu);
  EXPECT_TRUE(std::isinf(l2_sensitivity(unstable)));
  EXPECT_TRUE(std::isinf(roundoff_noise(unstable).gain));
  EXPECT_THROW(L2SensitivityOfTransform{unstable}, NumericalError);
  EXPECT_THROW(RoundoffNoiseOfTransform{unstable}, NumericalError);
  EXPECT_THROW(mullis_roberts_gain(StateSpace(1.5 * MatrixXd::Identity(1, 1), MatrixXd::Ones(1, 1),
                                              MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1), 0.1)),
               NumericalError);
  // Wrong or singular T.
  const L2SensitivityOfTransform l2(loop);
  EXPECT_THROW(l2.value(MatrixXd::Identity(2, 2)), InvalidArgument);
  EXPECT_THROW(l2.value(MatrixXd::Zero(loop.controller_order, loop.controller_order)),
               NumericalError);
}

}  // namespace
}  // namespace keel
