// The level-set certificate of the mu_R and sigma_max peaks (synthesis/peak_certificate.hpp):
// the crossings it returns bracket every change in the number of singular values of
// P(gamma, w) above the level (checked on a fine grid), it finds a peak the caller missed, it
// agrees with the H-infinity level set for sigma_max, and it says why when it is not run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "base/error.hpp"
#include "loop_util.hpp"
#include "models/uh60.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/peak_certificate.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel {
namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;

BoundaryTriple triple(const ClosedLoop& cl) {
  return {cl.A_cl(), cl.M1, cl.M2, cl.sample_time};
}

int count_above(const MatrixXcd& G, double gamma, double level) {
  MatrixXd P(2 * G.rows(), 2 * G.cols());
  P << G.real(), -gamma * G.imag(), G.imag() / gamma, G.real();
  const Eigen::VectorXd s = Eigen::JacobiSVD<MatrixXd>(P).singularValues();
  return static_cast<int>((s.array() > level).count());
}

TEST(PeakCertificate, CrossingsBracketEveryChangeOfTheSingularValueCount) {
  std::mt19937 rng(71);
  int changes = 0;
  for (int trial = 0; trial < 16; ++trial) {
    const double h = trial % 2 ? 0.05 : 0.0;
    const test::PlantController pc = test::random_stable_pair(
        rng, 2 + trial % 3, 1 + trial % 2, 1 + (trial / 2) % 2, 1 + trial % 3, h);
    const ClosedLoop cl = form_closed_loop(pc.plant, pc.controller);
    const LoopFrequencyResponse G(cl);
    const double gamma = std::pow(10.0, -2.0 * (trial % 4) / 3.0);
    const double w_top = h > 0 ? std::acos(-1.0) / h : 50.0;
    // Level: half the largest sigma_2 of P on a coarse grid, so that crossings exist.
    double top = 0.0;
    for (int i = 0; i <= 50; ++i) {
      MatrixXd P(2 * G(0).rows(), 2 * G(0).cols());
      const MatrixXcd g = G(w_top * i / 50.0);
      P << g.real(), -gamma * g.imag(), g.imag() / gamma, g.real();
      top = std::max(top, Eigen::JacobiSVD<MatrixXd>(P).singularValues()(1));
    }
    const double level = 0.5 * top;
    const std::vector<double> cuts = level_crossing_frequencies(triple(cl), gamma, level);
    // On a fine grid, every pair of neighbours with different counts has a cut between them.
    const int n = 4000;
    int prev = count_above(G(0.0), gamma, level);
    for (int i = 1; i <= n; ++i) {
      const double a = w_top * (i - 1) / n, b = w_top * i / n;
      const int c = count_above(G(b), gamma, level);
      if (c != prev) {
        ++changes;
        const bool bracketed = std::any_of(cuts.begin(), cuts.end(), [&](double w) {
          return w >= a - 1e-9 * (1 + a) && w <= b + 1e-9 * (1 + b);
        });
        EXPECT_TRUE(bracketed) << "trial " << trial << ": count " << prev << " -> " << c
                               << " between " << a << " and " << b << " rad/s, no crossing";
      }
      prev = c;
    }
  }
  EXPECT_GT(changes, 16);  // the check had something to check
}

TEST(PeakCertificate, FindsThePeakAScanMissed) {
  // Start the certificate from w = 0 (a real point, far below the peak): it must climb to the
  // peak of the full scan and certify it.
  std::mt19937 rng(72);
  for (int trial = 0; trial < 8; ++trial) {
    const double h = trial % 2 ? 0.02 : 0.0;
    const test::PlantController pc = test::random_stable_pair(rng, 3, 1 + trial % 2, 1, 2, h);
    const ClosedLoop cl = form_closed_loop(pc.plant, pc.controller);
    const LoopFrequencyResponse G(cl);
    const RealStabilityRadius r = real_stability_radius(cl);
    ASSERT_TRUE(r.certified) << r.not_certified_reason;
    const double mu0 = real_mu(G(0.0)).mu;
    const PeakCertificate c = certify_boundary_peak(
        triple(cl), PeakKind::RealMu, [&](double w) { return G(w); }, mu0, 0.0);
    EXPECT_TRUE(c.certified) << c.reason;
    EXPECT_NEAR(c.mu, 1.0 / r.radius, 1e-8 / r.radius) << "trial " << trial;
  }
}

TEST(PeakCertificate, SigmaMaxPeakIsTheHinfNorm) {
  std::mt19937 rng(73);
  for (int trial = 0; trial < 8; ++trial) {
    const double h = trial % 2 ? 0.1 : 0.0;
    const test::PlantController pc = test::random_stable_pair(rng, 3, 2, 1 + trial % 2, 2, h);
    const ClosedLoop cl = form_closed_loop(pc.plant, pc.controller);
    const LoopFrequencyResponse G(cl);
    const double s0 = Eigen::JacobiSVD<MatrixXcd>(G(0.0)).singularValues()(0);
    const PeakCertificate c = certify_boundary_peak(
        triple(cl), PeakKind::SigmaMax, [&](double w) { return G(w); }, s0, 0.0);
    ASSERT_TRUE(c.certified) << c.reason;
    const double r_c = complex_stability_radius(cl).radius;
    EXPECT_NEAR(c.mu, 1.0 / r_c, 1e-8 / r_c) << "trial " << trial;
  }
}

TEST(PeakCertificate, Uh60LoopsAreCertifiedAndTheScanWasRight) {
  // The seed's loop: every standard realization, continuous and discrete (h = 0.01 s).
  const StateSpace k = controllable_companion(models::uh60_pitch_controller());
  for (double h : {0.0, 0.01}) {
    const StateSpace plant = h > 0 ? discretize(models::uh60_plant(), h) : models::uh60_plant();
    const StateSpace ctrl = h > 0 ? discretize(k, h, Discretization::Tustin) : k;
    const ClosedLoop cl = form_closed_loop(plant, ctrl);
    StabilityRadiusOptions scan;
    scan.certify = false;
    const RealStabilityRadius a = real_stability_radius(cl), b = real_stability_radius(cl, scan);
    EXPECT_TRUE(a.certified) << a.not_certified_reason;
    EXPECT_FALSE(b.certified);
    EXPECT_FALSE(b.not_certified_reason.empty());
    EXPECT_NEAR(a.radius, b.radius, 1e-9 * b.radius) << "h = " << h;
  }
}

TEST(PeakCertificate, NotRunAboveThePencilLimitAndSaysSo) {
  std::mt19937 rng(74);
  const test::PlantController pc = test::random_stable_pair(rng, 3, 1, 1, 2, 0.0);
  const ClosedLoop cl = form_closed_loop(pc.plant, pc.controller);
  StabilityRadiusOptions o;
  o.certificate_max_pencil = 10;
  const RealStabilityRadius r = real_stability_radius(cl, o);
  EXPECT_FALSE(r.certified);
  EXPECT_NE(r.not_certified_reason.find("above the limit 10"), std::string::npos)
      << r.not_certified_reason;
  EXPECT_GT(r.radius, 0.0);
  const StabilityRadiiOfTransform radii(cl, o);
  const MatrixXd I = MatrixXd::Identity(cl.controller_order, cl.controller_order);
  EXPECT_FALSE(radii.real(I).certified);
  EXPECT_FALSE(radii.complex(I).certified);
  o.certificate_max_pencil = 1200;
  const StabilityRadiiOfTransform certified(cl, o);
  EXPECT_TRUE(certified.real(I).certified);
  EXPECT_TRUE(certified.complex(I).certified);
  EXPECT_NEAR(certified.complex(I).radius, complex_stability_radius(cl).radius,
              1e-8 * complex_stability_radius(cl).radius);
}

TEST(PeakCertificate, RejectsBadOptions) {
  std::mt19937 rng(75);
  const test::PlantController pc = test::random_stable_pair(rng, 2, 1, 1, 1, 0.0);
  const ClosedLoop cl = form_closed_loop(pc.plant, pc.controller);
  StabilityRadiusOptions o;
  o.certificate_tolerance = 0.0;
  EXPECT_THROW(real_stability_radius(cl, o), InvalidArgument);
  EXPECT_THROW(level_crossing_frequencies(triple(cl), 1.0, -1.0), InvalidArgument);
}

}  // namespace
}  // namespace keel
