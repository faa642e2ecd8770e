// ZOH and Tustin discretization, delta-operator form.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>

#include "base/error.hpp"
#include "synthesis/discretize.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using cd = std::complex<double>;
using Eigen::MatrixXd;

TEST(Discretize, ZohScalarClosedForm) {
  const double a = -2.0, b = 3.0, h = 0.1;
  const StateSpace c(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b), MatrixXd::Ones(1, 1),
                     MatrixXd::Zero(1, 1));
  const StateSpace d = discretize(c, h);
  EXPECT_NEAR(d.A()(0, 0), std::exp(a * h), 1e-15);
  EXPECT_NEAR(d.B()(0, 0), b * (std::exp(a * h) - 1.0) / a, 1e-15);
  EXPECT_EQ(d.sample_time(), h);
}

TEST(Discretize, ZohDoubleIntegratorClosedForm) {
  const double h = 0.25;
  const StateSpace c((MatrixXd(2, 2) << 0, 1, 0, 0).finished(), (MatrixXd(2, 1) << 0, 1).finished(),
                     (MatrixXd(1, 2) << 1, 0).finished(), MatrixXd::Zero(1, 1));
  const StateSpace d = discretize(c, h);
  EXPECT_LT((d.A() - (MatrixXd(2, 2) << 1, h, 0, 1).finished()).norm(), 1e-15);
  EXPECT_LT((d.B() - (MatrixXd(2, 1) << h * h / 2, h).finished()).norm(), 1e-15);
}

TEST(Discretize, ZohMapsEigenvaluesThroughExp) {
  std::mt19937 rng(20);
  const StateSpace c = test::random_system(rng, 5, 2, 2);
  const double h = 0.05;
  const StateSpace d = discretize(c, h);
  Eigen::VectorXcd expected = c.poles();
  for (Eigen::Index k = 0; k < expected.size(); ++k) expected[k] = std::exp(expected[k] * h);
  EXPECT_LT(test::spectrum_distance(d.poles(), expected), 1e-12);
  // DC gain is preserved by ZOH: C (I - Ad)^-1 Bd + D = -C A^-1 B + D.
  EXPECT_LT(test::rel_diff(d.evaluate(1.0), c.evaluate(0.0)), 1e-10);
}

TEST(Discretize, TustinIsTheBilinearSubstitution) {
  std::mt19937 rng(21);
  const StateSpace c = test::random_system(rng, 4, 1, 2, true, true);
  const double h = 0.1, k = 2.0 / h;
  const StateSpace d = discretize(c, h, Discretization::Tustin);
  for (cd z : {cd(0.3, 0.8), cd(-0.5, 0.1), cd(1.2, -0.4)}) {
    const cd s = k * (z - 1.0) / (z + 1.0);
    EXPECT_LT(test::rel_diff(d.evaluate(z), c.evaluate(s)), 1e-12);
  }
  Eigen::VectorXcd expected = c.poles();
  for (Eigen::Index i = 0; i < expected.size(); ++i)
    expected[i] = (1.0 + expected[i] / k) / (1.0 - expected[i] / k);
  EXPECT_LT(test::spectrum_distance(d.poles(), expected), 1e-12);
}

TEST(Discretize, TustinPrewarpMatchesResponseAtTheWarpFrequency) {
  // Lightly damped resonance at 8 rad/s sampled at h = 0.2 s (Nyquist 15.7 rad/s).
  const double w0 = 8.0, h = 0.2;
  const StateSpace c((MatrixXd(2, 2) << 0, 1, -w0 * w0, -0.4).finished(),
                     (MatrixXd(2, 1) << 0, 1).finished(), (MatrixXd(1, 2) << w0 * w0, 0).finished(),
                     MatrixXd::Zero(1, 1));
  const StateSpace warped = discretize(c, h, Discretization::Tustin, w0);
  const StateSpace plain = discretize(c, h, Discretization::Tustin);
  const cd exact = c.frequency_response(w0)(0, 0);
  EXPECT_LT(std::abs(warped.frequency_response(w0)(0, 0) - exact), 1e-10 * std::abs(exact));
  EXPECT_GT(std::abs(plain.frequency_response(w0)(0, 0) - exact), 1e-2 * std::abs(exact));
}

TEST(Discretize, RejectsBadArguments) {
  std::mt19937 rng(22);
  const StateSpace c = test::random_system(rng, 2, 1, 1);
  EXPECT_THROW(discretize(c, 0.0), InvalidArgument);
  EXPECT_THROW(discretize(c, -1.0), InvalidArgument);
  EXPECT_THROW(discretize(c, 0.1, Discretization::Tustin, 40.0), InvalidArgument);
  EXPECT_THROW(discretize(c, 0.1, Discretization::ZeroOrderHold, 1.0), InvalidArgument);
  EXPECT_THROW(discretize(discretize(c, 0.1), 0.1), InvalidArgument);
  // Tustin is undefined for a continuous pole at s = 2/h.
  const StateSpace pole_at_k(MatrixXd::Constant(1, 1, 20.0), MatrixXd::Ones(1, 1),
                             MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1));
  EXPECT_THROW(discretize(pole_at_k, 0.1, Discretization::Tustin), NumericalError);
}

TEST(DeltaForm, RoundTripAndContinuousLimit) {
  std::mt19937 rng(23);
  const StateSpace c = test::random_system(rng, 3, 2, 1);
  const double h = 1e-3;
  const StateSpace d = discretize(c, h);
  const DeltaRealization delta = to_delta_form(d);
  // A_delta = (e^{Ah} - I)/h = A + A^2 h/2 + O(h^2).
  const MatrixXd expected = c.A() + c.A() * c.A() * h / 2.0;
  EXPECT_LT((delta.A - expected).norm(), 10.0 * h * h * std::pow(c.A().norm(), 3));
  const StateSpace back = from_delta_form(delta);
  EXPECT_LT(test::rel_diff(back.A(), d.A()), 1e-14);
  EXPECT_LT(test::rel_diff(back.B(), d.B()), 1e-14);
  EXPECT_THROW(to_delta_form(c), InvalidArgument);
}

}  // namespace
}  // namespace keel
