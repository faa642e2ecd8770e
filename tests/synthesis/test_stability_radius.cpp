// Real stability radius: the destabilizing perturbation certifies the radius from above, random
// perturbations inside the radius never destabilize, and SISO cases match a brute-force search.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "models/uh60.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/nyquist.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;

double boundary_distance(const MatrixXd& A, double h) {
  const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(A).eigenvalues();
  double d = std::numeric_limits<double>::infinity();
  for (Index k = 0; k < ev.size(); ++k)
    d = std::min(d, h > 0 ? std::abs(std::abs(ev[k]) - 1.0) : std::abs(ev[k].real()));
  return d;
}

bool stable(const MatrixXd& A, double h) {
  const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(A).eigenvalues();
  for (Index k = 0; k < ev.size(); ++k)
    if (!is_stable_eigenvalue(ev[k], h)) return false;
  return true;
}

ClosedLoop random_loop(std::mt19937& rng, Index np, Index m, Index p, Index nc, double h) {
  const test::PlantController pc = test::random_stable_pair(rng, np, m, p, nc, h);
  return form_closed_loop(pc.plant, pc.controller);
}

TEST(RealStabilityRadius, DestabilizingPerturbationHasNormRadiusAndHitsBoundary) {
  std::mt19937 rng(60);
  for (int trial = 0; trial < 12; ++trial) {
    const double h = trial % 2 ? 0.1 : 0.0;
    const ClosedLoop cl =
        random_loop(rng, 2 + trial % 3, 1 + trial % 2, 1 + (trial / 2) % 2, 1 + trial % 3, h);
    const RealStabilityRadius r = real_stability_radius(cl);
    ASSERT_TRUE(std::isfinite(r.radius) && r.radius > 0) << trial;
    const MatrixXd& D = r.destabilizing_perturbation;
    const double norm = Eigen::JacobiSVD<MatrixXd>(D).singularValues()(0);
    EXPECT_NEAR(norm, r.radius, 1e-8 * r.radius) << "trial " << trial;
    const MatrixXd Ap = cl.A_cl() + cl.M1 * D * cl.M2;
    EXPECT_LT(boundary_distance(Ap, h), 1e-8 * std::max(1.0, cl.A_cl().norm()))
        << "trial " << trial;
  }
}

TEST(RealStabilityRadius, RandomPerturbationsInsideTheRadiusNeverDestabilize) {
  std::mt19937 rng(61);
  for (double h : {0.0, 0.1}) {
    const ClosedLoop cl = random_loop(rng, 3, 2, 2, 2, h);
    const double r = real_stability_radius(cl).radius;
    const MatrixXd A = cl.A_cl();
    int unstable = 0;
    for (int i = 0; i < 5000; ++i) {
      MatrixXd D = test::random_matrix(rng, cl.X.rows(), cl.X.cols());
      // Half of the samples rank one (the worst directions of the real radius are low rank).
      if (i % 2) D = D.col(0) * D.row(0);
      D *= 0.999 * r / Eigen::JacobiSVD<MatrixXd>(D).singularValues()(0);
      if (!stable(A + cl.M1 * D * cl.M2, h)) ++unstable;
    }
    EXPECT_EQ(unstable, 0) << "h = " << h;
  }
}

// Brute force: two-stage grids in w and in gamma (no Brent, no refinement of the library).
double brute_force_radius(const ClosedLoop& cl, double w_lo, double w_hi) {
  auto mu = [&](double w) {
    const Eigen::MatrixXcd G = loop_frequency_response(cl, w);
    const MatrixXd R = G.real(), I = G.imag();
    auto s2 = [&](double t) {
      const double g = std::exp(t);
      MatrixXd M(2 * R.rows(), 2 * R.cols());
      M << R, -g * I, I / g, R;
      return Eigen::JacobiSVD<MatrixXd>(M).singularValues()(1);
    };
    const double t0 = std::log(1e-8);
    double best = 1e300, bt = 0.0;
    for (int i = 0; i <= 200; ++i) {
      const double t = t0 * i / 200.0, v = s2(t);
      if (v < best) best = v, bt = t;
    }
    const double step = -t0 / 200.0;
    for (int i = -100; i <= 100; ++i) {
      const double t = std::min(0.0, std::max(t0, bt + step * i / 100.0));
      best = std::min(best, s2(t));
    }
    return best;
  };
  double best = 0.0, bw = 0.0;
  const int n = 600;
  for (int i = 0; i <= n; ++i) {
    const double w = w_lo * std::pow(w_hi / w_lo, static_cast<double>(i) / n);
    const double v = mu(w);
    if (v > best) best = v, bw = w;
  }
  const double ratio = std::pow(w_hi / w_lo, 1.0 / n);
  for (int i = -300; i <= 300; ++i) best = std::max(best, mu(bw * std::pow(ratio, i / 300.0)));
  best = std::max(best, mu(0.0));
  return 1.0 / best;
}

TEST(RealStabilityRadius, SisoAgreesWithBruteForce) {
  std::mt19937 rng(62);
  for (int trial = 0; trial < 3; ++trial) {
    const ClosedLoop cl = random_loop(rng, 2 + trial, 1, 1, 1 + trial % 2, 0.0);
    const double r = real_stability_radius(cl).radius;
    const double rb = brute_force_radius(cl, 1e-3, 1e3);
    EXPECT_NEAR(r, rb, 1e-4 * rb) << "trial " << trial;
    EXPECT_LE(r, rb * (1 + 1e-9));  // grid searches can only overestimate the radius
  }
}

TEST(RealStabilityRadius, UnstableLoopHasRadiusZeroAndRealMuOfRealMatrix) {
  const StateSpace plant(MatrixXd::Constant(1, 1, 1.0), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                         MatrixXd::Zero(1, 1));
  EXPECT_EQ(
      real_stability_radius(form_closed_loop(plant, StateSpace::gain(MatrixXd::Zero(1, 1)))).radius,
      0.0);
  // Real M: mu_R = sigma_1; scalar loop 1/(s + a) with u = k y: r_R = a - k (eigenvalue k - a).
  const StateSpace p2(MatrixXd::Constant(1, 1, -2.0), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                      MatrixXd::Zero(1, 1));
  const RealStabilityRadius r =
      real_stability_radius(form_closed_loop(p2, StateSpace::gain(MatrixXd::Constant(1, 1, 0.5))));
  EXPECT_NEAR(r.radius, 1.5, 1e-12);
  EXPECT_EQ(r.frequency, 0.0);
}

TEST(HinfNorm, PeakAboveTheFeedthroughIsFound) {
  // G = D + C (sI - A)^-1 B with D = I (a sensitivity-like system): the level set must not stop
  // at gamma = sigma_max(D). Reference: a dense log sweep (20001 points) bounds the norm from
  // below, and the norm must be attained: sigma_max(G(j w_peak)) = norm.
  std::mt19937 rng(41);
  // G = 1 + k s / ((s + 1)(s + 10)): |G(j w)| peaks above 1 between the poles, and neither the
  // real poles nor w = 0 or infinity show it.
  {
    const double k = 20.0;
    Eigen::MatrixXd A(2, 2), B(2, 1), C(1, 2), D(1, 1);
    A << 0.0, 1.0, -10.0, -11.0;
    B << 0.0, 1.0;
    C << 0.0, k;
    D << 1.0;
    const StateSpace g(A, B, C, D);
    // |1 + k jw / ((jw + 1)(jw + 10))| is largest at w = sqrt(10): 1 + k / 11.
    const HinfNorm hn = hinf_norm(g);
    EXPECT_NEAR(hn.norm, 1.0 + k / 11.0, 1e-8);
    EXPECT_NEAR(hn.frequency, std::sqrt(10.0), 1e-3);
  }
  {
    // The UH-60 input sensitivity (D = 1): the case that once returned 1 at 4.6e4 rad/s.
    const StateSpace S = input_sensitivity(models::uh60_plant(),
                                           controllable_companion(models::uh60_pitch_controller()));
    const HinfNorm hn = hinf_norm(S);
    double sweep = 0.0;
    for (int i = 0; i <= 20000; ++i) {
      const double w = std::pow(10.0, -3.0 + 7.0 * i / 20000.0);
      sweep = std::max(sweep, std::abs(S.frequency_response(w)(0, 0)));
    }
    EXPECT_GT(sweep, 1.3);
    EXPECT_GE(hn.norm, sweep * (1.0 - 1e-9));
    EXPECT_NEAR(std::abs(S.frequency_response(hn.frequency)(0, 0)), hn.norm, 1e-9 * hn.norm);
  }
  for (int trial = 0; trial < 10; ++trial) {
    const StateSpace r = test::random_system(rng, 2 + trial % 4, 2, 2);
    const StateSpace g(r.A(), r.B(), r.C(), Eigen::MatrixXd::Identity(2, 2));
    double sweep = 0.0;
    for (int i = 0; i <= 20000; ++i) {
      const double w = std::pow(10.0, -3.0 + 6.0 * i / 20000.0);
      sweep = std::max(
          sweep, Eigen::JacobiSVD<Eigen::MatrixXcd>(g.frequency_response(w)).singularValues()(0));
    }
    const HinfNorm hn = hinf_norm(g);
    EXPECT_GE(hn.norm, sweep * (1.0 - 1e-9)) << trial;
    // Attained at the reported frequency (a sharp peak may lie between the sweep points, so
    // the sweep is only a lower bound).
    EXPECT_NEAR(
        Eigen::JacobiSVD<Eigen::MatrixXcd>(g.frequency_response(hn.frequency)).singularValues()(0),
        hn.norm, 1e-9 * hn.norm)
        << trial;
  }
}

TEST(HinfNorm, ClosedForms) {
  // 1/(s + a): peak 1/a at w = 0.
  const StateSpace first(MatrixXd::Constant(1, 1, -4.0), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                         MatrixXd::Zero(1, 1));
  EXPECT_NEAR(hinf_norm(first).norm, 0.25, 1e-12);
  // w0^2 / (s^2 + 2 z w0 s + w0^2): peak 1 / (2 z sqrt(1 - z^2)) at w0 sqrt(1 - 2 z^2).
  const double w0 = 3.0, z = 0.05;
  const StateSpace second((MatrixXd(2, 2) << 0, 1, -w0 * w0, -2 * z * w0).finished(),
                          (MatrixXd(2, 1) << 0, 1).finished(),
                          (MatrixXd(1, 2) << w0 * w0, 0).finished(), MatrixXd::Zero(1, 1));
  const HinfNorm h = hinf_norm(second);
  EXPECT_NEAR(h.norm, 1.0 / (2 * z * std::sqrt(1 - z * z)), 1e-9 * h.norm);
  EXPECT_NEAR(h.frequency, w0 * std::sqrt(1 - 2 * z * z), 1e-4);
  // Discrete x+ = a x + u, y = x: peak 1/(1 - a) at z = 1 (a > 0) or 1/(1 + a) at z = -1.
  for (double a : {0.7, -0.7}) {
    const StateSpace d(MatrixXd::Constant(1, 1, a), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                       MatrixXd::Zero(1, 1), 0.1);
    EXPECT_NEAR(hinf_norm(d).norm, 1.0 / (1.0 - std::abs(a)), 1e-10) << a;
  }
  EXPECT_THROW(hinf_norm(StateSpace(MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                                    MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1))),
               InvalidArgument);
}

TEST(ComplexStabilityRadius, AgreesWithBruteForceSweep) {
  std::mt19937 rng(63);
  for (int trial = 0; trial < 8; ++trial) {
    const double h = trial % 2 ? 0.1 : 0.0;
    const ClosedLoop cl = random_loop(rng, 2 + trial % 3, 1 + trial % 2, 1, 1 + trial % 3, h);
    const ComplexStabilityRadius rc = complex_stability_radius(cl);
    // Brute force: 20001 frequencies (log-spaced, or linear up to Nyquist), then a fine local
    // grid around the best; sigma_max by SVD of G at each point.
    auto sv = [&](double w) {
      return Eigen::JacobiSVD<Eigen::MatrixXcd>(loop_frequency_response(cl, w)).singularValues()(0);
    };
    const int n = 20000;
    double best = sv(0.0), bw = 0.0, step = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double w = h > 0 ? std::acos(-1.0) / h * i / n : 1e-3 * std::pow(1e6, 1.0 * i / n);
      const double v = sv(w);
      if (v > best) best = v, bw = w;
    }
    step = h > 0 ? std::acos(-1.0) / h / n : bw * (std::pow(1e6, 1.0 / n) - 1.0);
    for (int i = -200; i <= 200; ++i)
      best = std::max(best, sv(std::max(0.0, bw + step * i / 200.0)));
    EXPECT_NEAR(1.0 / rc.radius, best, 1e-6 * best) << "trial " << trial;
    // The level set returns an attained value at most 2 * tolerance (2e-10) below the supremum.
    EXPECT_GE(1.0 / rc.radius, best * (1 - 3e-10)) << "trial " << trial;
    // The complex radius can never exceed the real one.
    EXPECT_LE(rc.radius, real_stability_radius(cl).radius * (1 + 1e-9));
  }
}

// Pruning by the upper bounds ||G||_F >= sigma_1 >= sigma_2(P(gamma)) >= mu_R skips grid points
// but must not change the answer: compare with mu_R evaluated at every grid point.
TEST(RealStabilityRadius, PruningGivesTheSameRadiusAsTheFullScan) {
  std::mt19937 rng(64);
  StabilityRadiusOptions full;
  full.use_bounds = false;
  for (int trial = 0; trial < 24; ++trial) {
    const double h = trial % 2 ? 0.05 : 0.0;
    const ClosedLoop cl =
        random_loop(rng, 2 + trial % 4, 1 + trial % 3, 1 + (trial / 3) % 3, 1 + trial % 4, h);
    const RealStabilityRadius a = real_stability_radius(cl);
    const RealStabilityRadius b = real_stability_radius(cl, full);
    EXPECT_NEAR(a.radius, b.radius, 1e-9 * b.radius) << "trial " << trial;
  }
}

// The UH-60 loops (every standard realization, continuous and discrete at h = 0.01 s): the
// pruned scan equals the full scan and a brute-force 20000-point grid (no refinement) never
// finds a larger mu_R. Regression: with a linear discrete grid (spacing 0.79 rad/s) and a
// pruned neighbour disqualifying the best point, the discrete normalized modal form's r_R came
// out 12.6% too large.
// The certified r_R of the UH-60 loops (four realizations) against the scan without the cheap
// bounds and a fine grid of 20,000 points (8,000 under the sanitizers, where the 20,000 took
// 150-180 s); one test per loop (continuous, discrete h = 0.01 s).
void uh60_loops_agree(double h) {
  const StateSpace tf = controllable_companion(models::uh60_pitch_controller());
  std::vector<StateSpace> forms{tf, normalized_modal_form(tf).system,
                                balanced_realization(tf).system, modal_form(tf).system};
  StabilityRadiusOptions full, fine;
  full.use_bounds = false;
  fine.use_bounds = false;
  fine.grid_points = test::kInstrumented ? 8000 : 20000;
  fine.refine_fraction = 1.0;  // refine only the best grid point
  for (const StateSpace& k : forms) {
    const ClosedLoop cl = h > 0 ? form_closed_loop(discretize(models::uh60_plant(), h),
                                                   discretize(k, h, Discretization::Tustin))
                                : form_closed_loop(models::uh60_plant(), k);
    const double a = real_stability_radius(cl).radius;
    const double b = real_stability_radius(cl, full).radius;
    const double c = real_stability_radius(cl, fine).radius;
    EXPECT_NEAR(a, b, 1e-9 * b) << "h = " << h;
    EXPECT_LE(a, c * (1 + 1e-9)) << "h = " << h;
    EXPECT_NEAR(a, c, 1e-6 * c) << "h = " << h;
  }
}

TEST(RealStabilityRadius, Uh60LoopsAgreeWithFullScanAndFineGridContinuous) {
  uh60_loops_agree(0.0);
}
TEST(RealStabilityRadius, Uh60LoopsAgreeWithFullScanAndFineGridDiscrete) {
  uh60_loops_agree(0.01);
}

TEST(LoopFrequencyResponse, ModalEvaluationMatchesLuAndDefectiveLoopsFallBack) {
  std::mt19937 rng(65);
  for (int trial = 0; trial < 10; ++trial) {
    const double h = trial % 2 ? 0.1 : 0.0;
    const ClosedLoop cl = random_loop(rng, 3, 2, 1 + trial % 2, 2, h);
    const LoopFrequencyResponse G(cl);
    EXPECT_TRUE(G.modal());
    for (double w : {0.0, 0.3, 2.0, 17.0}) {
      const Eigen::MatrixXcd ref = loop_frequency_response(cl, w);
      EXPECT_LT((G(w) - ref).norm(), 1e-10 * ref.norm()) << trial << " " << w;
    }
  }
  // A Jordan block in A_cl: plant 1/(s + 1)^2 as a chain, zero controller gain.
  const StateSpace plant((MatrixXd(2, 2) << -1, 1, 0, -1).finished(),
                         (MatrixXd(2, 1) << 0, 1).finished(), (MatrixXd(1, 2) << 1, 0).finished(),
                         MatrixXd::Zero(1, 1));
  const ClosedLoop cl = form_closed_loop(plant, StateSpace::gain(MatrixXd::Zero(1, 1)));
  const LoopFrequencyResponse G(cl);
  EXPECT_FALSE(G.modal());
  const Eigen::MatrixXcd g = G(2.0);
  // 1 / (2j + 1)^2 in closed form.
  EXPECT_LT(std::abs(g(0, 0) - 1.0 / ((std::complex<double>(1, 2)) * std::complex<double>(1, 2))),
            1e-14);
}

// r_R(T) and r_C(T) from the one grid of G equal the radii of the transformed loop computed from
// scratch; the destabilizing perturbation of X_T certifies r_R(T) on the transformed loop.
TEST(StabilityRadiiOfTransform, MatchesTheTransformedLoop) {
  std::mt19937 rng(66);
  for (int trial = 0; trial < 12; ++trial) {
    const double h = trial % 2 ? 0.1 : 0.0;
    const Index nc = 1 + trial % 3;
    const test::PlantController pc =
        test::random_stable_pair(rng, 2 + trial % 3, 1 + trial % 2, 1 + (trial / 2) % 2, nc, h);
    const StabilityRadiiOfTransform radii(form_closed_loop(pc.plant, pc.controller));
    ASSERT_TRUE(radii.stable());
    for (int k = 0; k < 3; ++k) {
      const MatrixXd T = k == 0 ? MatrixXd::Identity(nc, nc) : test::random_transform(rng, nc);
      const ClosedLoop cl = form_closed_loop(pc.plant, similarity_transform(pc.controller, T));
      const RealStabilityRadius direct = real_stability_radius(cl);
      const RealStabilityRadius viaT = radii.real(T);
      EXPECT_NEAR(viaT.radius, direct.radius, 1e-9 * direct.radius) << trial << " " << k;
      const MatrixXd& D = viaT.destabilizing_perturbation;
      EXPECT_NEAR(Eigen::JacobiSVD<MatrixXd>(D).singularValues()(0), viaT.radius,
                  1e-8 * viaT.radius);
      EXPECT_LT(boundary_distance(cl.A_cl() + cl.M1 * D * cl.M2, h),
                1e-8 * std::max(1.0, cl.A_cl().norm()))
          << trial << " " << k;
      const double rc = complex_stability_radius(cl).radius;
      EXPECT_NEAR(radii.complex(T).radius, rc, 1e-8 * rc) << trial << " " << k;
      EXPECT_GE(radii.complex(T).radius, rc * (1 - 1e-9));  // a grid can only overestimate r_C
    }
  }
  const test::PlantController pc = test::random_stable_pair(rng, 2, 1, 1, 2, 0.0);
  const StabilityRadiiOfTransform radii(form_closed_loop(pc.plant, pc.controller));
  EXPECT_THROW(radii.real(MatrixXd::Identity(3, 3)), InvalidArgument);
  EXPECT_THROW(radii.real(MatrixXd::Zero(2, 2)), NumericalError);
}

}  // namespace
}  // namespace keel

namespace keel {
namespace {

// Central difference of mu_R(M + t E) at t = 0 against Re tr(Z^H E).
double mu_directional_fd(const Eigen::MatrixXcd& M, const Eigen::MatrixXcd& E, double h) {
  return (real_mu(M + h * E).mu - real_mu(M - h * E).mu) / (2.0 * h);
}

double mu_directional_analytic(const RealMuGradient& g, const Eigen::MatrixXcd& E) {
  return (g.Z.conjugate().cwiseProduct(E)).sum().real();
}

Eigen::MatrixXcd random_complex(std::mt19937& rng, Index r, Index c) {
  Eigen::MatrixXcd M(r, c);
  M.real() = test::random_matrix(rng, r, c);
  M.imag() = test::random_matrix(rng, r, c);
  return M;
}

TEST(RealMuGradient, MatchesFiniteDifferencesOnGeneralMatrices) {
  std::mt19937 rng(31);
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Index r = 1 + trial % 4, c = 1 + (trial / 4) % 3;
    const Eigen::MatrixXcd M = random_complex(rng, r, c);
    const RealMuGradient g = real_mu_gradient(M);
    EXPECT_NEAR(g.mu, real_mu(M).mu, 1e-12 * g.mu);
    const Eigen::MatrixXcd E = random_complex(rng, r, c);
    const double fd = mu_directional_fd(M, E, 1e-6);
    // A crossing of sigma_2 and sigma_3 of two interacting branches is a genuine kink (the
    // gradient is then one element of the generalized gradient); skip those.
    if (std::abs(mu_directional_fd(M, E, 1e-5) - fd) > 1e-4 * (1.0 + std::abs(fd))) continue;
    EXPECT_NEAR(mu_directional_analytic(g, E), fd, 1e-5 * (1.0 + std::abs(fd)))
        << "trial " << trial << " (" << r << "x" << c << ") gamma " << g.gamma;
    ++checked;
  }
  EXPECT_GE(checked, 30);
}

TEST(RealMuGradient, CrossingOfBlockBranchesGivesTheDerivative) {
  // mu_R of a block-diagonal matrix often has its minimizing gamma where a singular value of
  // one block crosses one of the other (sigma_2 = sigma_3 there). For block-diagonal
  // perturbations mu_R is still differentiable, and the gradient must be the gamma-weighted
  // combination of the two branches (a single branch is off by O(1)).
  std::mt19937 rng(32);
  int ties = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Index r1 = 2, c1 = 1, r2 = 2 + trial % 2, c2 = 1;
    Eigen::MatrixXcd M = Eigen::MatrixXcd::Zero(r1 + r2, c1 + c2);
    M.topLeftCorner(r1, c1) = random_complex(rng, r1, c1);
    M.bottomRightCorner(r2, c2) = random_complex(rng, r2, c2);
    const RealMuGradient g = real_mu_gradient(M);
    if (g.gamma >= 1.0 || g.gamma <= 1e-8) continue;
    const Eigen::MatrixXd P = [&] {
      Eigen::MatrixXd Pm(2 * M.rows(), 2 * M.cols());
      Pm << M.real(), -g.gamma * M.imag(), M.imag() / g.gamma, M.real();
      return Pm;
    }();
    const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(P).singularValues();
    if (s(1) - s(2) > 1e-6 * s(1)) continue;
    ++ties;
    for (int dir = 0; dir < 3; ++dir) {
      Eigen::MatrixXcd E = Eigen::MatrixXcd::Zero(M.rows(), M.cols());
      E.topLeftCorner(r1, c1) = random_complex(rng, r1, c1);
      E.bottomRightCorner(r2, c2) = random_complex(rng, r2, c2);
      // mu_R comes from a minimization over gamma located to ~1e-10; h = 1e-5 keeps that noise
      // and the O(h^2) truncation both below 1e-8.
      const double fd = mu_directional_fd(M, E, 1e-5);
      EXPECT_NEAR(mu_directional_analytic(g, E), fd, 1e-5 * (1.0 + std::abs(fd)))
          << "trial " << trial << " direction " << dir;
    }
  }
  EXPECT_GE(ties, 30);
}

}  // namespace
}  // namespace keel
