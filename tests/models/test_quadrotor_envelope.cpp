// Envelope sweep and gain schedule of the quadrotor attitude LQR: every expected value below
// comes from the model equations (docs/references.md section 2), LQR theory or the definition of
// the schedule rule, never from the code's own output.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "base/error.hpp"
#include "models/quadrotor_envelope.hpp"
#include "test_util.hpp"

namespace keel::models {
namespace {

// One sweep shared by the tests (a coarse margin grid keeps it fast; the margin tests below use
// their own dense grids). Every test of this file runs it once in its own process, so in
// sanitizer builds, where it takes 10 s, the margin grid has 100 points: the margin checks are
// bounds that hold on any grid (>= 1, the w -> inf limit at hover).
const EnvelopeSweep& test_sweep() {
  static const EnvelopeSweep sweep = [] {
    EnvelopeOptions o;
    o.frequencies = test::kInstrumented ? 100 : 400;
    return sweep_quadrotor_envelope(QuadrotorParameters{}, o);
  }();
  return sweep;
}

TEST(QuadrotorEnvelope, GridIsTheDocumentedOne) {
  const EnvelopeSweep& s = test_sweep();
  for (int axis = 0; axis < 6; ++axis) {
    const auto& pts = s.axes[static_cast<std::size_t>(axis)];
    ASSERT_EQ(pts.size(), 13u);
    const double limit = is_rate_axis(axis) ? 2.0 : 0.6;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      EXPECT_NEAR(pts[k].value, -limit + 2.0 * limit * static_cast<double>(k) / 12.0, 1e-15);
      // Only the swept state is off hover.
      for (int i = 0; i < 12; ++i) {
        const double expected =
            i == kRotationalStates[static_cast<std::size_t>(axis)] ? pts[k].value : 0.0;
        EXPECT_EQ(pts[k].X_e[i], expected);
      }
    }
    EXPECT_EQ(pts[6].value, 0.0);
  }
  EXPECT_THROW(envelope_grid(1.0, 4), InvalidArgument);
  EXPECT_THROW(envelope_grid(0.0, 5), InvalidArgument);
}

// docs/references.md section 2: d(phidd)/d(thetad) = psid_e (Jy-Jz)/Jx, d(phidd)/d(psid) =
// thetad_e (Jy-Jz)/Jx, d(thetadd)/d(phid) = psid_e (Jz-Jx)/Jy, d(thetadd)/d(psid) =
// phid_e (Jz-Jx)/Jy, d(psidd)/d(phid) = thetad_e (Jx-Jy)/Jz, d(psidd)/d(thetad) =
// phid_e (Jx-Jy)/Jz; the angles do not enter the rotational equations at all.
TEST(QuadrotorEnvelope, CouplingTermsEqualTheClosedForms) {
  const QuadrotorParameters p;
  for (const auto& axis : test_sweep().axes) {
    for (const EnvelopePoint& pt : axis) {
      const double phid = pt.X_e[kPhid], thetad = pt.X_e[kThetad], psid = pt.X_e[kPsid];
      const std::array<double, 6> expected{
          psid * (p.Jy - p.Jz) / p.Jx, thetad * (p.Jy - p.Jz) / p.Jx, psid * (p.Jz - p.Jx) / p.Jy,
          phid * (p.Jz - p.Jx) / p.Jy, thetad * (p.Jx - p.Jy) / p.Jz, phid * (p.Jx - p.Jy) / p.Jz};
      for (std::size_t k = 0; k < 6; ++k) {
        EXPECT_NEAR(pt.coupling[k], expected[k], 1e-14) << kCouplingNames[k] << " " << pt.value;
        EXPECT_EQ(pt.coupling[k], pt.A(kCouplingEntries[k][0], kCouplingEntries[k][1]));
      }
      // The rest of A is the hover chain of three double integrators; B = diag(l/Jx, l/Jy,
      // 1/Jz) on the rate rows.
      Eigen::MatrixXd A0 = pt.A;
      for (const auto& e : kCouplingEntries) A0(e[0], e[1]) = 0.0;
      Eigen::MatrixXd A_hover = Eigen::MatrixXd::Zero(6, 6);
      A_hover(0, 1) = A_hover(2, 3) = A_hover(4, 5) = 1.0;
      EXPECT_LT((A0 - A_hover).norm(), 1e-14);
      Eigen::MatrixXd B = Eigen::MatrixXd::Zero(6, 3);
      B(1, 0) = p.l / p.Jx;
      B(3, 1) = p.l / p.Jy;
      B(5, 2) = 1.0 / p.Jz;
      EXPECT_LT((pt.B - B).norm(), 1e-12);
    }
  }
}

TEST(QuadrotorEnvelope, HoverPointIsTheHoverLqr) {
  const RiccatiSolution hover = hover_attitude_lqr(QuadrotorParameters{});
  EXPECT_LT((test_sweep().hover.K - hover.K).norm(), 1e-12 * hover.K.norm());
  for (const auto& axis : test_sweep().axes) {
    const EnvelopePoint& mid = axis[6];
    ASSERT_EQ(mid.value, 0.0);
    EXPECT_LT((mid.lqr.K - hover.K).norm(), 1e-12 * hover.K.norm());
    EXPECT_LT((mid.lqr.P - hover.P).norm(), 1e-12 * hover.P.norm());
  }
}

// Each design: A - B K stable, K = R^-1 B^T P, and the CARE residual (recomputed here) small.
TEST(QuadrotorEnvelope, EveryLqrIsStabilizingWithASmallCareResidual) {
  const EnvelopeSweep& s = test_sweep();
  const Eigen::MatrixXd& Q = s.options.Q;
  const Eigen::MatrixXd& R = s.options.R;
  for (const auto& axis : s.axes) {
    for (const EnvelopePoint& pt : axis) {
      const Eigen::MatrixXd& P = pt.lqr.P;
      const Eigen::MatrixXd res =
          pt.A.transpose() * P + P * pt.A - P * pt.B * R.inverse() * pt.B.transpose() * P + Q;
      const double scale = 2 * (pt.A.transpose() * P).norm() +
                           (P * pt.B * R.inverse() * pt.B.transpose() * P).norm() + Q.norm();
      EXPECT_LT(res.norm() / scale, 1e-12) << pt.axis << " " << pt.value;
      EXPECT_LT((pt.lqr.K - R.inverse() * pt.B.transpose() * P).norm(), 1e-10 * pt.lqr.K.norm());
      const Eigen::VectorXcd ev = (pt.A - pt.B * pt.lqr.K).eigenvalues();
      for (Eigen::Index k = 0; k < ev.size(); ++k) EXPECT_LT(ev[k].real(), 0.0);
      EXPECT_NEAR(pt.spectral_abscissa, ev.real().maxCoeff(), 1e-9);
      EXPECT_LT(pt.spectral_abscissa, 0.0);
      EXPECT_GT(pt.min_damping, 0.0);
      EXPECT_LE(pt.min_damping, 1.0);
    }
  }
}

// The hover gain on each point's linearization: its abscissa is that of A - B K_hover, equal to
// the designed one at hover and along the angle axes (same A there).
TEST(QuadrotorEnvelope, HoverGainAcrossTheEnvelope) {
  const EnvelopeSweep& s = test_sweep();
  for (const auto& axis : s.axes) {
    for (const EnvelopePoint& pt : axis) {
      const Eigen::VectorXcd ev = (pt.A - pt.B * s.hover.K).eigenvalues();
      EXPECT_NEAR(pt.hover_gain_abscissa, ev.real().maxCoeff(), 1e-12);
      if (!is_rate_axis(pt.axis) || pt.value == 0.0) {
        EXPECT_NEAR(pt.hover_gain_abscissa, pt.spectral_abscissa, 1e-9);
        EXPECT_NEAR(pt.hover_gain_margins.alpha, pt.margins.alpha, 1e-12);
      }
    }
  }
}

// phid about the intermediate axis (Jy < Jx < Jz): the thetad-psid block [0 a; b 0] has
// a b = phid^2 (Jz-Jx)(Jx-Jy)/(Jy Jz) > 0, so the open loop has the real eigenvalue
// +|phid| sqrt((Jz-Jx)(Jx-Jy)/(Jy Jz)) (tennis-racket instability); spins about x only
// (phid) are the unstable ones.
TEST(QuadrotorEnvelope, OpenLoopAbscissaIsTheIntermediateAxisInstability) {
  const QuadrotorParameters p;
  const double c = std::sqrt((p.Jz - p.Jx) * (p.Jx - p.Jy) / (p.Jy * p.Jz));
  for (const auto& axis : test_sweep().axes) {
    for (const EnvelopePoint& pt : axis) {
      const double expected = pt.axis == 1 ? std::abs(pt.value) * c : 0.0;
      EXPECT_NEAR(pt.open_loop_abscissa, expected, 1e-7) << pt.axis << " " << pt.value;
    }
  }
}

// The angles do not enter the rotational equations, so every angle point has the hover design.
TEST(QuadrotorEnvelope, AngleAxesHaveTheHoverGain) {
  const EnvelopeSweep& s = test_sweep();
  for (int axis : {0, 2, 4}) {
    for (const EnvelopePoint& pt : s.axes[static_cast<std::size_t>(axis)]) {
      EXPECT_LT((pt.lqr.K - s.hover.K).norm(), 1e-12 * s.hover.K.norm());
    }
  }
}

// Return-difference inequality of the LQR (S = 0): (I + L)^H R (I + L) - R =
// B^H (-jw - A^T)^-1 Q (jw - A)^-1 B >= 0 at every frequency, checked here directly on a grid
// that includes frequencies off the margin grid, and the weighted margin reported >= 1.
TEST(QuadrotorEnvelope, ReturnDifferenceInequalityHoldsAtEveryGridPoint) {
  const EnvelopeSweep& s = test_sweep();
  const Eigen::MatrixXd& R = s.options.R;
  std::vector<double> w = log_frequency_grid(1e-4, 1e4, 97);
  for (const auto& axis : s.axes) {
    for (const EnvelopePoint& pt : axis) {
      for (double wk : w) {
        const Eigen::MatrixXcd M = std::complex<double>(0, wk) * Eigen::MatrixXcd::Identity(6, 6) -
                                   pt.A.cast<std::complex<double>>();
        const Eigen::MatrixXcd F = Eigen::MatrixXcd::Identity(3, 3) +
                                   pt.lqr.K.cast<std::complex<double>>() *
                                       M.partialPivLu().solve(pt.B.cast<std::complex<double>>());
        const Eigen::MatrixXcd D =
            F.adjoint() * R.cast<std::complex<double>>() * F - R.cast<std::complex<double>>();
        const Eigen::VectorXd ev =
            Eigen::SelfAdjointEigenSolver<Eigen::MatrixXcd>(0.5 * (D + D.adjoint())).eigenvalues();
        EXPECT_GE(ev.minCoeff(), -1e-10 * R.norm()) << pt.axis << " " << pt.value << " " << wk;
      }
      EXPECT_GE(pt.margins.alpha_weighted, 1.0 - 1e-10);
      EXPECT_LE(pt.margins.alpha_weighted, 1.0 + 1e-12);  // L -> 0 as w -> inf
      // Single-loop LQR guarantee: |1 + l_i| >= 1 (a diagonal perturbation of one channel),
      // i.e. phase margin >= 60 deg.
      for (const ChannelMargins& c : pt.margins.channels) {
        EXPECT_GE(c.alpha, 1.0 - 1e-9);
        EXPECT_GE(c.phase_margin_deg, 60.0 - 1e-6);
      }
    }
  }
}

// At hover the loop is three decoupled double integrators, L(s) is diagonal, so the unweighted
// and the weighted return differences have the same singular values: alpha = 1 (at w -> inf).
TEST(QuadrotorEnvelope, HoverLoopHasUnitReturnDifferenceMargin) {
  const EnvelopePoint& pt = test_sweep().axes[0][6];
  EXPECT_NEAR(pt.margins.alpha, 1.0, 1e-12);
  EXPECT_NEAR(pt.margins.phase_margin_deg, 60.0, 1e-9);
  EXPECT_NEAR(pt.margins.gain_margin_low, 0.5, 1e-12);
}

// Scalar loop x' = -x + u, u = -k x with k = -1/2: 1 + L(jw) = (jw + 1/2)/(jw + 1), whose modulus
// is smallest at w = 0: 1/2. Closed loop -1 + g/2 under a gain g is stable iff g < 2 =
// 1/(1 - alpha): the return-difference bound is tight here.
TEST(QuadrotorEnvelope, MarginsOfAScalarLoop) {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Constant(1, 1, -1.0), B = Eigen::MatrixXd::Ones(1, 1);
  const Eigen::MatrixXd K = Eigen::MatrixXd::Constant(1, 1, -0.5), R = Eigen::MatrixXd::Ones(1, 1);
  const LoopMargins m = state_feedback_margins(A, B, K, R, log_frequency_grid(1e-5, 1e3, 2000));
  EXPECT_NEAR(m.alpha, 0.5, 1e-9);
  EXPECT_NEAR(m.gain_margin_high, 2.0, 1e-8);
  EXPECT_NEAR(m.gain_margin_low, 1.0 / 1.5, 1e-9);
  EXPECT_NEAR(m.phase_margin_deg, 2.0 * std::asin(0.25) * 180.0 / std::numbers::pi, 1e-7);
  ASSERT_EQ(m.channels.size(), 1u);
  EXPECT_NEAR(m.channels[0].alpha, 0.5, 1e-9);
  EXPECT_TRUE(std::isinf(m.channels[0].phase_margin_deg));  // |L| <= 1/2 never crosses 1
}

// Two integrators with u_i = -k_i x_i: each single loop is l_i = k_i / s, crossing |l_i| = 1 at
// w = k_i with phase -90 deg: phase margin 90 deg.
TEST(QuadrotorEnvelope, ClassicalPhaseMarginOfIntegratorLoops) {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2, 2), B = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd K = Eigen::Vector2d(2.0, 5.0).asDiagonal();
  const LoopMargins m = state_feedback_margins(A, B, K, Eigen::MatrixXd::Identity(2, 2),
                                               log_frequency_grid(1e-3, 1e3, 3000));
  ASSERT_EQ(m.channels.size(), 2u);
  EXPECT_NEAR(m.channels[0].phase_margin_deg, 90.0, 1e-9);
  EXPECT_NEAR(m.channels[0].crossover_frequency, 2.0, 1e-9);
  EXPECT_NEAR(m.channels[1].crossover_frequency, 5.0, 1e-9);
  // |1 + k/(jw)| > 1 for every finite w: alpha = 1, attained only as w -> inf.
  EXPECT_DOUBLE_EQ(m.alpha, 1.0);
  EXPECT_TRUE(std::isinf(m.alpha_frequency));
  EXPECT_THROW(state_feedback_margins(A, B, K, Eigen::MatrixXd::Ones(2, 2), {1.0}),
               InvalidArgument);
}

TEST(QuadrotorEnvelope, ScheduleReproducesTheGridAndInterpolatesLinearly) {
  const EnvelopeSweep& s = test_sweep();
  const GainSchedule sched = make_gain_schedule(s);
  for (int axis = 0; axis < 6; ++axis) {
    const auto& pts = s.axes[static_cast<std::size_t>(axis)];
    const int idx = kRotationalStates[static_cast<std::size_t>(axis)];
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const Eigen::MatrixXd& Kk = pts[k].lqr.K;
      EXPECT_EQ(sched.axis_gain(axis, pts[k].value), Kk);  // exact at the nodes
      // K_hover + (K_k - K_hover): equal to K_k up to rounding.
      EXPECT_LT((sched.gain(pts[k].X_e) - Kk).norm(), 1e-14 * Kk.norm());
      if (k + 1 < pts.size()) {
        const double t = 0.3;
        QuadrotorState X = QuadrotorState::Zero();
        X[idx] = (1 - t) * pts[k].value + t * pts[k + 1].value;
        const Eigen::MatrixXd expected = (1 - t) * Kk + t * pts[k + 1].lqr.K;
        EXPECT_LT((sched.gain(X) - expected).norm(), 1e-12 * Kk.norm());
      }
    }
    // Clamped beyond the grid.
    QuadrotorState X = QuadrotorState::Zero();
    X[idx] = 10.0;
    EXPECT_LT((sched.gain(X) - pts.back().lqr.K).norm(), 1e-14 * pts.back().lqr.K.norm());
    X[idx] = -10.0;
    EXPECT_LT((sched.gain(X) - pts.front().lqr.K).norm(), 1e-14 * pts.front().lqr.K.norm());
  }
  // Superposition: several states off hover at once.
  QuadrotorState X = QuadrotorState::Zero();
  X[kPhid] = 0.5;
  X[kPsid] = -1.2;
  X[kTheta] = 0.25;
  const Eigen::MatrixXd expected = sched.axis_gain(1, 0.5) + sched.axis_gain(5, -1.2) +
                                   sched.axis_gain(2, 0.25) - 2.0 * s.hover.K;
  EXPECT_LT((sched.gain(X) - expected).norm(), 1e-13 * s.hover.K.norm());
  // Positions and velocities are not scheduled on.
  QuadrotorState Y = X;
  Y[kX] = 3.0;
  Y[kZd] = -2.0;
  EXPECT_EQ(sched.gain(Y), sched.gain(X));
}

TEST(QuadrotorEnvelope, ScheduleRejectsInconsistentData) {
  GainSchedule s;
  s.K_hover = Eigen::MatrixXd::Zero(3, 6);
  s.axes[1].values = {0.0, 1.0};
  s.axes[1].K = {Eigen::MatrixXd::Zero(3, 6)};
  EXPECT_THROW(s.gain(QuadrotorState::Zero()), InvalidArgument);
  s.axes[1].K.push_back(Eigen::MatrixXd::Zero(3, 6));
  s.axes[1].values = {1.0, 0.0};
  EXPECT_THROW(s.gain(QuadrotorState::Zero()), InvalidArgument);
  s.axes[1].values = {0.0, 1.0};
  EXPECT_NO_THROW(s.gain(QuadrotorState::Zero()));
  s.K_hover = Eigen::MatrixXd::Zero(3, 5);
  EXPECT_THROW(s.gain(QuadrotorState::Zero()), InvalidArgument);
}

// A schedule whose every node is K_hover is the constant gain up to the rounding of
// (1 - t) K + t K (1e-16 relative), so the scheduled simulation must reproduce the fixed-K one
// to within the integrator's error control (abs/rel tolerance 1e-9: the rounding changes the
// adaptive step sequence; 1e-6 allows for the accumulation over 4 s); a gain function returning
// K itself must reproduce it bit for bit.
TEST(QuadrotorEnvelope, ConstantScheduleSimulatesLikeTheFixedGain) {
  const QuadrotorParameters p;
  const RiccatiSolution hover = hover_attitude_lqr(p);
  GainSchedule s;
  s.K_hover = hover.K;
  for (auto& axis : s.axes) {
    axis.values = {-1.0, 0.0, 1.0};
    axis.K = {hover.K, hover.K, hover.K};
  }
  QuadrotorSimulationOptions o;
  o.t_end = 4.0;
  for (const double sat : {0.0, 1.2e5}) {
    o.max_omega_squared = sat;
    const QuadrotorState X0 = attitude_initial_condition(1.0, 1.5);
    const QuadrotorTrajectory fixed = simulate_quadrotor(X0, hover.K, p, o);
    const QuadrotorTrajectory same = simulate_quadrotor_scheduled(
        X0, [&hover](const QuadrotorState&) { return hover.K; }, p, o);
    const QuadrotorTrajectory sched = simulate_quadrotor_scheduled(
        X0, [&s](const QuadrotorState& X) { return s.gain(X); }, p, o);
    ASSERT_EQ(fixed.t.size(), same.t.size());
    ASSERT_EQ(fixed.t.size(), sched.t.size());
    for (std::size_t k = 0; k < fixed.t.size(); ++k) {
      EXPECT_EQ(fixed.t[k], same.t[k]);
      EXPECT_EQ(fixed.X[k], same.X[k]) << k;
      EXPECT_EQ(fixed.u[k], same.u[k]) << k;
      EXPECT_EQ(fixed.omega[k], same.omega[k]) << k;
      EXPECT_EQ(fixed.t[k], sched.t[k]);
      EXPECT_LT((fixed.X[k] - sched.X[k]).norm(), 1e-6) << k;
      EXPECT_LT((fixed.u[k] - sched.u[k]).norm(), 1e-6) << k;
    }
    EXPECT_EQ(fixed.settling_time_1mrad, same.settling_time_1mrad);
    EXPECT_NEAR(fixed.settling_time_1mrad, sched.settling_time_1mrad, o.output_step + 1e-12);
  }
  EXPECT_THROW(
      simulate_quadrotor_scheduled(
          QuadrotorState::Zero(),
          [](const QuadrotorState&) { return Eigen::MatrixXd(Eigen::MatrixXd::Zero(3, 5)); }, p, o),
      InvalidArgument);
  EXPECT_THROW(simulate_quadrotor_scheduled(QuadrotorState::Zero(), QuadrotorGainFunction(), p, o),
               InvalidArgument);
}

// Metrics of a trajectory built by hand: x_r = e^-t on phi only, v = 0, so the cost integral
// is Q(0,0) int_0^T e^-2t dt (trapezoid on a fine grid), peak |attitude| 1 at t = 0.
TEST(QuadrotorEnvelope, TrajectoryMetricsOfAKnownTrajectory) {
  const QuadrotorParameters p;
  QuadrotorTrajectory tr;
  const double h = 1e-3, T = 5.0;
  for (int k = 0; k <= 5000; ++k) {
    const double t = k * h;
    QuadrotorState X = QuadrotorState::Zero();
    X[kPhi] = std::exp(-t);
    tr.t.push_back(t);
    tr.X.push_back(X);
    tr.u.push_back(hover_input(p));
    tr.omega.push_back(Eigen::Vector4d::Constant(std::sqrt(p.m * p.g / (4 * p.b))));
  }
  tr.settling_time_1mrad = 6.9;
  const TrajectoryMetrics m = trajectory_metrics(tr, default_attitude_q(), default_attitude_r(), p);
  EXPECT_NEAR(m.lqr_cost, 10.0 * (1 - std::exp(-2 * T)) / 2, 1e-5);
  EXPECT_EQ(m.control_effort, 0.0);
  EXPECT_EQ(m.peak_attitude, 1.0);
  EXPECT_EQ(m.peak_rate, 0.0);
  EXPECT_NEAR(m.min_omega_squared, p.m * p.g / (4 * p.b), 1e-6);
  EXPECT_NEAR(m.peak_rotor_speed, std::sqrt(p.m * p.g / (4 * p.b)), 1e-12);
  EXPECT_EQ(m.settling_time_1mrad, 6.9);
}

}  // namespace
}  // namespace keel::models
