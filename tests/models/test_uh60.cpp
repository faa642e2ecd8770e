// The UH-60 hover pitch-hold model against docs/references.md section 1.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "base/error.hpp"
#include "models/uh60.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/realization.hpp"
#include "test_util.hpp"

namespace keel::models {
namespace {

using cd = std::complex<double>;

// Half a unit in the third significant digit of the reference value x.
double three_digit_tolerance(double x) {
  if (x == 0.0) return 0.0;
  return 0.5 * std::pow(10.0, std::floor(std::log10(std::abs(x))) - 2.0);
}

// Agreement to 3 significant digits, per real and imaginary part, matching poles greedily.
void expect_3_digits(const Eigen::VectorXcd& got, const std::vector<cd>& expected) {
  ASSERT_EQ(got.size(), static_cast<Eigen::Index>(expected.size()));
  std::vector<bool> used(expected.size(), false);
  for (Eigen::Index i = 0; i < got.size(); ++i) {
    std::size_t best = 0;
    double bd = 1e300;
    for (std::size_t j = 0; j < expected.size(); ++j) {
      if (!used[j] && std::abs(got[i] - expected[j]) < bd) {
        bd = std::abs(got[i] - expected[j]);
        best = j;
      }
    }
    used[best] = true;
    const cd e = expected[best];
    EXPECT_NEAR(got[i].real(), e.real(), three_digit_tolerance(e.real())) << "pole " << got[i];
    EXPECT_NEAR(got[i].imag(), e.imag(), three_digit_tolerance(e.imag()) + 1e-12)
        << "pole " << got[i];
  }
}

Eigen::VectorXcd closed_loop_poles(Uh60Variant v) {
  const StateSpace ctrl = controllable_companion(uh60_pitch_controller());
  return Eigen::EigenSolver<Eigen::MatrixXd>(form_closed_loop(uh60_plant(v), ctrl).A_cl())
      .eigenvalues();
}

TEST(Uh60, RadianConsistentOpenLoopPoles) {
  expect_3_digits(uh60_plant().poles(), {-3.2293, cd(0.0347, 0.6393), cd(0.0347, -0.6393)});
}

TEST(Uh60, TabulatedOpenLoopPoles) {
  expect_3_digits(uh60_plant(Uh60Variant::Tabulated).poles(),
                  {-5.5706, cd(1.2053, 3.4874), cd(1.2053, -3.4874)});
}

TEST(Uh60, RadianConsistentClosedLoopPoles) {
  expect_3_digits(closed_loop_poles(Uh60Variant::RadianConsistent),
                  {-70.3596, cd(-14.4167, 13.4745), cd(-14.4167, -13.4745), cd(-1.9660, 0.7551),
                   cd(-1.9660, -0.7551), -0.0352});
}

TEST(Uh60, TabulatedClosedLoopPoles) {
  expect_3_digits(closed_loop_poles(Uh60Variant::Tabulated),
                  {-70.3616, cd(-14.5931, 13.3695), cd(-14.5931, -13.3695), cd(-1.7992, 2.8318),
                   cd(-1.7992, -2.8318), -0.0138});
}

TEST(Uh60, PlantTransferFunctionMatchesSeedEquations15And16) {
  // theta/B_lc = M_Blc (s + X_Blc M_u / M_Blc - X_u) / (s^3 - (X_u + M_q) s^2 + M_q X_u s + g M_u)
  for (Uh60Variant v : {Uh60Variant::RadianConsistent, Uh60Variant::Tabulated}) {
    const Uh60Derivatives d = uh60_derivatives(v);
    const StateSpace p = uh60_plant(v);
    for (cd s : {cd(0.1, 1.0), cd(-2.0, 5.0), cd(3.0, 0.0)}) {
      const cd den = s * s * s - (d.X_u + d.M_q) * s * s + d.M_q * d.X_u * s + d.g * d.M_u;
      const cd expected = d.M_Blc * (s + d.X_Blc * d.M_u / d.M_Blc - d.X_u) / den;
      EXPECT_LT(std::abs(p.evaluate(s)(0, 0) - expected), 1e-12 * std::abs(expected));
    }
  }
}

TEST(Uh60, ControllerIsTheRealizedFeedbackMap) {
  // -K F(s)/s with K = -1, b = 2: 625 (s + 2)^2 / (s (s + 50)^2).
  const TransferFunction c = uh60_pitch_controller();
  for (cd s : {cd(0.5, 1.0), cd(-10.0, 3.0)}) {
    const cd expected = 625.0 * (s + 2.0) * (s + 2.0) / (s * (s + 50.0) * (s + 50.0));
    EXPECT_LT(std::abs(c.evaluate(s) - expected), 1e-13 * std::abs(expected));
  }
  EXPECT_THROW(uh60_pitch_controller(2.0, 0.5), InvalidArgument);
  EXPECT_THROW(uh60_pitch_controller(-1.0, -1.0), InvalidArgument);
}

TEST(Uh60, ClosedLoopPolesAreRealizationInvariant) {
  const StateSpace tfform = controllable_companion(uh60_pitch_controller());
  const Eigen::VectorXcd ref = closed_loop_poles(Uh60Variant::RadianConsistent);
  for (const StateSpace& k : {observable_companion(uh60_pitch_controller()),
                              modal_form(tfform).system, balanced_realization(tfform).system}) {
    const Eigen::VectorXcd p =
        Eigen::EigenSolver<Eigen::MatrixXd>(form_closed_loop(uh60_plant(), k).A_cl()).eigenvalues();
    EXPECT_LT(test::spectrum_distance(p, ref), 1e-6 * 70.0);
  }
}

}  // namespace
}  // namespace keel::models
