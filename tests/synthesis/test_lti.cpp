// StateSpace, Polynomial, TransferFunction and the tf <-> ss conversions.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>

#include "base/error.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/polynomial.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/state_space.hpp"
#include "synthesis/transfer_function.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using cd = std::complex<double>;
using Eigen::MatrixXd;

// Relative error of two polynomials' coefficient vectors (same degree required).
double poly_rel_diff(const Polynomial& a, const Polynomial& b) {
  if (a.degree() != b.degree()) return std::numeric_limits<double>::infinity();
  double num = 0.0, den = 0.0;
  for (int i = 0; i <= a.degree(); ++i) {
    num += std::pow(a.coefficients()[i] - b.coefficients()[i], 2);
    den += std::pow(b.coefficients()[i], 2);
  }
  return std::sqrt(num / den);
}

TEST(Polynomial, StripsLeadingZerosAndKeepsZeroPolynomial) {
  const Polynomial p({0.0, 0.0, 2.0, 3.0});
  EXPECT_EQ(p.degree(), 1);
  EXPECT_EQ(p.leading(), 2.0);
  const Polynomial z({0.0, 0.0});
  EXPECT_TRUE(z.is_zero());
  EXPECT_EQ(z.degree(), 0);
  EXPECT_THROW(Polynomial({1.0, NAN}), InvalidArgument);
}

TEST(Polynomial, ProductSumAndEvaluationMatchClosedForms) {
  const Polynomial a({1.0, 1.0}), b({1.0, 2.0});  // (s + 1), (s + 2)
  const Polynomial ab = a * b;
  ASSERT_EQ(ab.degree(), 2);
  EXPECT_EQ(ab.coefficients(), (std::vector<double>{1.0, 3.0, 2.0}));
  EXPECT_EQ((a + b).coefficients(), (std::vector<double>{2.0, 3.0}));
  EXPECT_TRUE((a - a).is_zero());
  const cd s(0.3, -1.7);
  EXPECT_NEAR(std::abs(ab(s) - (s + 1.0) * (s + 2.0)), 0.0, 1e-14);
  EXPECT_DOUBLE_EQ(ab(2.0), 12.0);
}

TEST(Polynomial, RootsOfKnownPolynomialIncludingExactZeros) {
  // s (s + 50)^2 (s^2 + 2 s + 5): roots 0, -50, -50, -1 +- 2j
  const Polynomial p =
      Polynomial({1.0, 0.0}) * Polynomial({1.0, 100.0, 2500.0}) * Polynomial({1.0, 2.0, 5.0});
  Eigen::VectorXcd expected(5);
  expected << 0.0, -50.0, -50.0, cd(-1, 2), cd(-1, -2);
  const Eigen::VectorXcd r = p.roots();
  // The double root at -50 is only determined to about sqrt(eps) relative.
  EXPECT_LT(test::spectrum_distance(r, expected), 50.0 * 1e-6);
  EXPECT_EQ(r[4], cd(0.0, 0.0));  // trailing zero coefficient gives an exact zero root
}

TEST(Polynomial, FromRootsRoundTripAndConjugateCheck) {
  Eigen::VectorXcd roots(4);
  roots << cd(-1, 3), cd(-1, -3), -0.5, 4.0;
  const Polynomial p = Polynomial::from_roots(roots, 2.0);
  EXPECT_EQ(p.leading(), 2.0);
  EXPECT_LT(test::spectrum_distance(p.roots(), roots), 1e-12);
  Eigen::VectorXcd bad(1);
  bad << cd(1, 1);
  EXPECT_THROW(Polynomial::from_roots(bad), InvalidArgument);
}

TEST(TransferFunction, PolesZerosGainAndEvaluation) {
  // 3 (s + 2) / ((s + 1)(s + 4))
  const TransferFunction h({3.0, 6.0}, {1.0, 5.0, 4.0});
  Eigen::VectorXcd p(2), z(1);
  p << -1.0, -4.0;
  z << -2.0;
  EXPECT_LT(test::spectrum_distance(h.poles(), p), 1e-13);
  EXPECT_LT(test::spectrum_distance(h.zeros(), z), 1e-13);
  EXPECT_DOUBLE_EQ(h.gain(), 3.0);
  const cd s(0.5, 2.0);
  EXPECT_LT(std::abs(h.evaluate(s) - 3.0 * (s + 2.0) / ((s + 1.0) * (s + 4.0))), 1e-14);
  EXPECT_TRUE(h.is_strictly_proper());
  EXPECT_THROW(TransferFunction({1.0}, {0.0}), InvalidArgument);
  EXPECT_THROW(TransferFunction({1.0}, {1.0, 1.0}, -0.1), InvalidArgument);
}

TEST(TransferFunction, SeriesParallelFeedbackMatchPointwiseAlgebra) {
  const TransferFunction g({1.0, 3.0}, {1.0, 2.0, 10.0});
  const TransferFunction k({5.0}, {1.0, 7.0});
  for (cd s : {cd(0.1, 1.0), cd(-0.3, 4.0), cd(2.0, -1.0)}) {
    const cd G = g.evaluate(s), K = k.evaluate(s);
    EXPECT_LT(std::abs(series(g, k).evaluate(s) - G * K), 1e-13 * std::abs(G * K));
    EXPECT_LT(std::abs(parallel(g, k).evaluate(s) - (G + K)), 1e-13 * std::abs(G + K));
    const cd neg = G / (1.0 + G * K), pos = G / (1.0 - G * K);
    EXPECT_LT(std::abs(feedback(g, k).evaluate(s) - neg), 1e-13 * std::abs(neg));
    EXPECT_LT(std::abs(feedback(g, k, +1).evaluate(s) - pos), 1e-13 * std::abs(pos));
  }
  EXPECT_THROW(series(g, TransferFunction({1.0}, {1.0, 1.0}, 0.1)), InvalidArgument);
}

TEST(StateSpace, ValidationNamesTheField) {
  const MatrixXd A = MatrixXd::Zero(3, 3);
  try {
    StateSpace(A, MatrixXd::Zero(2, 1), MatrixXd::Zero(1, 3), MatrixXd::Zero(1, 1));
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("B is 2x1"), std::string::npos) << e.what();
  }
  try {
    MatrixXd C = MatrixXd::Zero(1, 3);
    C(0, 2) = INFINITY;
    StateSpace(A, MatrixXd::Zero(3, 1), C, MatrixXd::Zero(1, 1));
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("C(0,2) is not finite"), std::string::npos) << e.what();
  }
  EXPECT_THROW(StateSpace(MatrixXd::Zero(2, 3), MatrixXd::Zero(2, 1), MatrixXd::Zero(1, 3),
                          MatrixXd::Zero(1, 1)),
               InvalidArgument);
  EXPECT_THROW(StateSpace(A, MatrixXd::Zero(3, 1), MatrixXd::Zero(1, 3), MatrixXd::Zero(2, 1)),
               InvalidArgument);
  EXPECT_THROW(
      StateSpace(A, MatrixXd::Zero(3, 1), MatrixXd::Zero(1, 3), MatrixXd::Zero(1, 1), -1.0),
      InvalidArgument);
  EXPECT_NO_THROW(StateSpace::gain(MatrixXd::Ones(2, 3)));
}

TEST(StateSpace, EvaluateMatchesResolventAndFlagsPoles) {
  std::mt19937 rng(1);
  const StateSpace sys = test::random_system(rng, 4, 2, 3, true, true);
  const cd s(0.2, 1.3);
  const Eigen::MatrixXcd R = (s * Eigen::MatrixXcd::Identity(4, 4) - sys.A().cast<cd>()).inverse();
  const Eigen::MatrixXcd G = sys.C().cast<cd>() * R * sys.B().cast<cd>() + sys.D().cast<cd>();
  EXPECT_LT(test::rel_diff(sys.evaluate(s), G), 1e-13);
  const StateSpace integrator(MatrixXd::Zero(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                              MatrixXd::Zero(1, 1));
  EXPECT_THROW(integrator.evaluate(0.0), NumericalError);
  // Discrete frequency response uses z = exp(j w h).
  const StateSpace d(MatrixXd::Constant(1, 1, 0.5), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                     MatrixXd::Zero(1, 1), 0.1);
  const cd z = std::exp(cd(0.0, 2.0 * 0.1));
  EXPECT_LT(std::abs(d.frequency_response(2.0)(0, 0) - 1.0 / (z - 0.5)), 1e-14);
  EXPECT_TRUE(d.is_stable());
  EXPECT_FALSE(integrator.is_stable());
}

TEST(StateSpace, InterconnectionsMatchPointwiseTransferMatrices) {
  std::mt19937 rng(2);
  const StateSpace g = test::random_system(rng, 3, 2, 2, true, true);
  const StateSpace k = test::random_system(rng, 2, 2, 2, true, true);
  const cd s(0.4, 0.9);
  const Eigen::MatrixXcd G = g.evaluate(s), K = k.evaluate(s);
  const Eigen::MatrixXcd I = Eigen::MatrixXcd::Identity(2, 2);
  EXPECT_LT(test::rel_diff(series(g, k).evaluate(s), K * G), 1e-12);
  EXPECT_LT(test::rel_diff(parallel(g, k).evaluate(s), G + K), 1e-12);
  EXPECT_LT(test::rel_diff(feedback(g, k).evaluate(s), (I + G * K).inverse() * G), 1e-11);
  EXPECT_LT(test::rel_diff(feedback(g, k, +1).evaluate(s), (I - G * K).inverse() * G), 1e-11);
  EXPECT_THROW(feedback(g, k, 2), InvalidArgument);
}

TEST(Conversions, CompanionFormsRealizeTheTransferFunction) {
  const TransferFunction h({2.0, -1.0, 3.0, 0.5}, {2.0, 3.0, 5.0, 1.0});  // biproper, D = 1
  const StateSpace c = controllable_companion(h), o = observable_companion(h);
  EXPECT_DOUBLE_EQ(c.D()(0, 0), 1.0);
  EXPECT_EQ(c.B()(0, 0), 1.0);
  EXPECT_EQ(c.A()(1, 0), 1.0);
  EXPECT_EQ(o.A(), c.A().transpose());
  for (cd s : {cd(0.0, 1.0), cd(-0.2, 3.0), cd(1.5, 0.0)}) {
    EXPECT_LT(std::abs(c.evaluate(s)(0, 0) - h.evaluate(s)), 1e-13 * std::abs(h.evaluate(s)));
    EXPECT_LT(std::abs(o.evaluate(s)(0, 0) - h.evaluate(s)), 1e-13 * std::abs(h.evaluate(s)));
  }
  EXPECT_THROW(controllable_companion(TransferFunction({1.0, 0.0, 0.0}, {1.0, 1.0})),
               InvalidArgument);
}

// tf -> ss -> tf round trips for systems of several relative degrees and pole patterns.
struct RoundTripCase {
  std::vector<double> num, den;
};

class TfRoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(TfRoundTrip, CoefficientsRecoveredToRelative1e10) {
  const TransferFunction h = TransferFunction(GetParam().num, GetParam().den).normalized();
  for (const StateSpace& ss : {controllable_companion(h), observable_companion(h)}) {
    const TransferFunction back = to_transfer_function(ss).normalized();
    EXPECT_LT(poly_rel_diff(back.den(), h.den()), 1e-10);
    EXPECT_LT(poly_rel_diff(back.num(), h.num()), 1e-10)
        << "num degree " << back.num().degree() << " vs " << h.num().degree();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, TfRoundTrip,
    ::testing::Values(RoundTripCase{{625.0, 2500.0, 2500.0}, {1.0, 100.0, 2500.0, 0.0}},
                      RoundTripCase{{1.0}, {1.0, 2.0, 3.0, 4.0}},
                      RoundTripCase{{2.0, 1.0, -3.0, 0.5}, {1.0, 0.4, 2.0, 1.0}},
                      RoundTripCase{{-1.0, 4.0}, {1.0, 1.4, 1.0}},
                      RoundTripCase{{1.0, 0.0, 1.0}, {1.0, 3.0, 3.0, 1.0, 0.2}},
                      RoundTripCase{{3.0, -0.6, 0.05}, {1.0, -1.2, 0.52}}));

TEST(Conversions, ToTransferFunctionOfRandomSystemsMatchesFrequencyResponse) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Index n = 1 + trial % 7;
    const StateSpace sys = test::random_system(rng, n, 1, 1, trial % 2 == 0, trial % 3 == 0);
    const TransferFunction h = to_transfer_function(sys);
    EXPECT_EQ(h.den().degree(), n);
    for (cd s : {cd(0.1, 2.0), cd(-0.5, 0.7), cd(3.0, 1.0)}) {
      const cd g = sys.evaluate(s)(0, 0);
      EXPECT_LT(std::abs(h.evaluate(s) - g), 1e-9 * std::max(1.0, std::abs(g)))
          << "trial " << trial << " n " << n;
    }
  }
}

TEST(Conversions, TransmissionZerosOfKnownSystem) {
  // (s - 1)(s + 3) / ((s + 1)(s + 2)(s + 5)) realized in a random basis.
  const TransferFunction h(
      Polynomial({1.0, 2.0, -3.0}),
      Polynomial({1.0, 1.0}) * Polynomial({1.0, 2.0}) * Polynomial({1.0, 5.0}));
  std::mt19937 rng(4);
  const StateSpace ss =
      similarity_transform(controllable_companion(h), test::random_transform(rng, 3));
  Eigen::VectorXcd z(2);
  z << 1.0, -3.0;
  EXPECT_LT(test::spectrum_distance(transmission_zeros(ss), z), 1e-10);
  const TransferFunction back = to_transfer_function(ss);
  EXPECT_NEAR(back.gain(), 1.0, 1e-12);
  EXPECT_THROW(to_transfer_function(test::random_system(rng, 2, 2, 1)), InvalidArgument);
}

TEST(Conversions, ZeroTransferAndStaticGain) {
  const StateSpace unobservable(MatrixXd::Constant(1, 1, -1.0), MatrixXd::Ones(1, 1),
                                MatrixXd::Zero(1, 1), MatrixXd::Zero(1, 1));
  EXPECT_TRUE(to_transfer_function(unobservable).num().is_zero());
  const TransferFunction g = to_transfer_function(StateSpace::gain(MatrixXd::Constant(1, 1, 4.0)));
  EXPECT_EQ(g.den().degree(), 0);
  EXPECT_DOUBLE_EQ(g.evaluate(cd(1.0, 1.0)).real(), 4.0);
}

}  // namespace
}  // namespace keel
