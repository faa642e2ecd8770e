// Similarity transforms, canonical forms, staircase decompositions and minimal realizations.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>

#include "base/error.hpp"
#include "synthesis/controllability.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/lyapunov.hpp"
#include "synthesis/realization.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;

// Max relative frequency-response difference on a set of test points.
double tf_distance(const StateSpace& a, const StateSpace& b) {
  double worst = 0.0;
  for (cd s : {cd(0.05, 0.3), cd(-0.7, 2.0), cd(0.2, 9.0), cd(1.0, 0.0), cd(0.0, 55.0)}) {
    if (a.is_discrete()) s = std::exp(s * 0.1);
    worst = std::max(worst, test::rel_diff(a.evaluate(s), b.evaluate(s)));
  }
  return worst;
}

bool is_block_diagonal(const MatrixXd& A, const std::vector<Index>& sizes) {
  Index off = 0;
  MatrixXd M = A;
  for (Index k : sizes) {
    M.block(off, off, k, k).setZero();
    off += k;
  }
  return off == A.rows() && M.isZero(0.0);
}

TEST(Similarity, TransferFunctionAndEigenvaluesInvariantUnderRandomTransforms) {
  std::mt19937 rng(10);
  for (int trial = 0; trial < 10; ++trial) {
    const Index n = 2 + trial;
    const StateSpace sys = test::random_system(rng, n, 2, 3, trial % 2 == 0, true);
    const MatrixXd T = test::random_transform(rng, n);
    const StateSpace t = similarity_transform(sys, T);
    EXPECT_LT(tf_distance(t, sys), 1e-10) << "n = " << n;
    EXPECT_LT(test::spectrum_distance(t.poles(), sys.poles()), 1e-9 * sys.A().norm())
        << "n = " << n;
    // Composition: transforming back with T^-1 recovers the original matrices.
    const StateSpace back = similarity_transform(t, T.inverse());
    EXPECT_LT(test::rel_diff(back.A(), sys.A()), 1e-11);
    EXPECT_LT(test::rel_diff(back.B(), sys.B()), 1e-11);
  }
}

TEST(Similarity, RejectsSingularAndMisSizedTransforms) {
  std::mt19937 rng(11);
  const StateSpace sys = test::random_system(rng, 3, 1, 1);
  MatrixXd T = MatrixXd::Identity(3, 3);
  T(2, 2) = 0.0;
  EXPECT_THROW(similarity_transform(sys, T), NumericalError);
  EXPECT_THROW(similarity_transform(sys, MatrixXd::Identity(2, 2)), InvalidArgument);
}

TEST(ModalForm, DistinctEigenvaluesGiveStandardBlocks) {
  // Poles -1 +- 2j, -3, 0.5 (unstable), -0.2 +- 0.1j, in a random basis.
  MatrixXd J = MatrixXd::Zero(6, 6);
  J.block(0, 0, 2, 2) << -1, 2, -2, -1;
  J(2, 2) = -3;
  J(3, 3) = 0.5;
  J.block(4, 4, 2, 2) << -0.2, 0.1, -0.1, -0.2;
  std::mt19937 rng(12);
  const MatrixXd V = test::random_transform(rng, 6);
  const StateSpace sys(V * J * V.inverse(), test::random_matrix(rng, 6, 2),
                       test::random_matrix(rng, 2, 6), MatrixXd::Zero(2, 2));
  const TransformedRealization m = modal_form(sys);
  const MatrixXd& A = m.system.A();
  // Order: decreasing real part: 0.5 | -0.2+-0.1j | -1+-2j | -3.
  EXPECT_TRUE(is_block_diagonal(A, {1, 2, 2, 1})) << A;
  EXPECT_NEAR(A(0, 0), 0.5, 1e-12);
  EXPECT_NEAR(A(1, 1), -0.2, 1e-12);
  EXPECT_NEAR(A(1, 2), 0.1, 1e-12);
  EXPECT_EQ(A(1, 2), -A(2, 1));
  EXPECT_EQ(A(1, 1), A(2, 2));
  EXPECT_NEAR(A(3, 4), 2.0, 1e-12);
  EXPECT_NEAR(A(5, 5), -3.0, 1e-12);
  EXPECT_LT(tf_distance(m.system, sys), 1e-10);
  EXPECT_LT(m.structure_residual, 1e-12);
  // The returned T is the similarity that produced the system.
  const StateSpace check = similarity_transform(sys, m.T);
  EXPECT_LT(test::rel_diff(check.B(), m.system.B()), 1e-11);
  EXPECT_LT(test::rel_diff(check.C(), m.system.C()), 1e-11);
}

TEST(ModalForm, DefectiveDoublePoleBecomesRealJordanBlock) {
  // The UH-60 controller 625 (s + 2)^2 / (s (s + 50)^2): eigenvalues 0, -50, -50 (one chain).
  const TransferFunction h({625.0, 2500.0, 2500.0}, {1.0, 100.0, 2500.0, 0.0});
  const StateSpace tfform = controllable_companion(h);
  const TransformedRealization m = modal_form(tfform);
  const MatrixXd& A = m.system.A();
  EXPECT_TRUE(is_block_diagonal(A, {1, 2})) << A;
  EXPECT_NEAR(A(0, 0), 0.0, 1e-9);
  EXPECT_NEAR(A(1, 1), -50.0, 1e-6);
  EXPECT_EQ(A(1, 1), A(2, 2));
  EXPECT_EQ(A(1, 2), 1.0);
  EXPECT_EQ(A(2, 1), 0.0);
  // Cleaning the structure moves A by about the eigenvalue splitting of the double pole.
  EXPECT_LT(m.structure_residual, 1e-6);
  EXPECT_LT(tf_distance(m.system, tfform), 1e-5);
}

TEST(ModalForm, NormalizedAndUnitOutputScalings) {
  std::mt19937 rng(13);
  const StateSpace sys = test::random_system(rng, 5, 1, 1);
  const TransformedRealization nm = normalized_modal_form(sys);
  const TransformedRealization plain = modal_form(sys);
  // Block sizes from the unscaled form (zero pattern of A is unchanged by scaling).
  std::vector<Index> sizes;
  for (Index i = 0; i < 5;) {
    const Index k = (i + 1 < 5 && plain.system.A()(i + 1, i) != 0.0) ? 2 : 1;
    sizes.push_back(k);
    i += k;
  }
  EXPECT_TRUE(is_block_diagonal(nm.system.A(), sizes));
  Index off = 0;
  for (Index k : sizes) {
    EXPECT_NEAR(nm.system.B().middleRows(off, k).norm(), nm.system.C().middleCols(off, k).norm(),
                1e-10 * nm.system.B().middleRows(off, k).norm());
    off += k;
  }
  ModalOptions unit;
  unit.scaling = ModalScaling::UnitOutputGain;
  const TransformedRealization u = modal_form(sys, unit);
  off = 0;
  for (Index k : sizes) {
    EXPECT_NEAR(u.system.C().middleCols(off, k).norm(), 1.0, 1e-12);
    if (k == 2) {
      EXPECT_NEAR(u.system.C()(0, off + 1), 0.0, 1e-12);  // rotated onto the first state
      EXPECT_NEAR(u.system.A()(off, off + 1), -u.system.A()(off + 1, off), 1e-12);
    }
    off += k;
  }
  EXPECT_LT(tf_distance(nm.system, sys), 1e-10);
  EXPECT_LT(tf_distance(u.system, sys), 1e-10);
}

TEST(Balanced, GramiansEqualDiagonalHankelSingularValues) {
  std::mt19937 rng(14);
  for (int trial = 0; trial < 5; ++trial) {
    const StateSpace sys = test::random_system(rng, 3 + trial, 2, 2);
    const TransformedRealization b = balanced_realization(sys);
    const MatrixXd Wc = controllability_gramian(b.system), Wo = observability_gramian(b.system);
    const Eigen::VectorXd hsv = hankel_singular_values(sys);
    EXPECT_LT(test::rel_diff(Wc, MatrixXd(hsv.asDiagonal())), 1e-9);
    EXPECT_LT(test::rel_diff(Wo, MatrixXd(hsv.asDiagonal())), 1e-9);
    for (Index i = 1; i < hsv.size(); ++i) EXPECT_GE(hsv[i - 1], hsv[i]);
    EXPECT_LT(tf_distance(b.system, sys), 1e-10);
  }
}

TEST(Balanced, FirstOrderHankelSingularValueClosedForm) {
  // G = b c / (s + a): Wc = b^2 / 2a, Wo = c^2 / 2a, sigma = |b c| / 2a.
  const double a = 3.0, b = 2.0, c = -5.0;
  const StateSpace sys(MatrixXd::Constant(1, 1, -a), MatrixXd::Constant(1, 1, b),
                       MatrixXd::Constant(1, 1, c), MatrixXd::Zero(1, 1));
  EXPECT_NEAR(hankel_singular_values(sys)[0], std::abs(b * c) / (2 * a), 1e-14);
  // Discrete: x+ = a x + b u: Wc = b^2 / (1 - a^2), Wo = c^2 / (1 - a^2).
  const StateSpace d(MatrixXd::Constant(1, 1, 0.6), MatrixXd::Constant(1, 1, b),
                     MatrixXd::Constant(1, 1, c), MatrixXd::Zero(1, 1), 0.05);
  EXPECT_NEAR(hankel_singular_values(d)[0], std::abs(b * c) / (1 - 0.36), 1e-13);
}

TEST(Balanced, IntegratorKeptAsModalPartAndStablePartBalanced) {
  const TransferFunction h({625.0, 2500.0, 2500.0}, {1.0, 100.0, 2500.0, 0.0});
  const StateSpace tfform = controllable_companion(h);
  const TransformedRealization b = balanced_realization(tfform);
  EXPECT_LT(tf_distance(b.system, tfform), 1e-9);
  const MatrixXd& A = b.system.A();
  EXPECT_TRUE(A.topRightCorner(2, 1).isZero(0.0));
  EXPECT_TRUE(A.bottomLeftCorner(1, 2).isZero(0.0));
  EXPECT_NEAR(A(2, 2), 0.0, 1e-9);
  const StateSpace stable(A.topLeftCorner(2, 2), b.system.B().topRows(2), b.system.C().leftCols(2),
                          b.system.D());
  const MatrixXd Wc = controllability_gramian(stable), Wo = observability_gramian(stable);
  EXPECT_LT(test::rel_diff(Wc, Wo), 1e-9);
  EXPECT_NEAR(Wc(0, 1), 0.0, 1e-9 * Wc.norm());
  EXPECT_THROW(hankel_singular_values(tfform), InvalidArgument);
}

TEST(Balanced, NonMinimalStablePartIsRefused) {
  MatrixXd A = MatrixXd::Zero(2, 2);
  A.diagonal() << -1.0, -2.0;
  const StateSpace sys(A, (MatrixXd(2, 1) << 1.0, 0.0).finished(),
                       (MatrixXd(1, 2) << 1.0, 1.0).finished(), MatrixXd::Zero(1, 1));
  EXPECT_THROW(balanced_realization(sys), NumericalError);
}

TEST(SchurForm, OrderedQuasiTriangularAndOrthogonal) {
  std::mt19937 rng(15);
  const StateSpace sys = test::random_system(rng, 6, 1, 2, false);
  const TransformedRealization s = schur_form(sys);
  const MatrixXd& T = s.T;
  EXPECT_LT((T.transpose() * T - MatrixXd::Identity(6, 6)).norm(), 1e-13);
  const MatrixXd& A = s.system.A();
  for (Index j = 0; j < 6; ++j)
    for (Index i = j + 2; i < 6; ++i) EXPECT_EQ(A(i, j), 0.0);
  // Stable eigenvalues first.
  const Eigen::VectorXcd ev = real_schur(sys.A()).eigenvalues;
  Index n_stable = 0;
  for (Index k = 0; k < 6; ++k) n_stable += ev[k].real() < 0 ? 1 : 0;
  for (Index k = 0; k < 6; ++k) {
    const double re = A(k, k);
    EXPECT_EQ(re < 0, k < n_stable) << "position " << k;
  }
  EXPECT_LT(tf_distance(s.system, sys), 1e-10);
}

// Builds a system of order nc + nu_c + nu_o... with known controllable/observable structure:
// block diagonal with (i) a minimal part, (ii) uncontrollable modes, (iii) unobservable modes,
// then hides it with a random similarity.
StateSpace system_with_hidden_modes(std::mt19937& rng, Index n_min, Index n_unc, Index n_unobs,
                                    Index m, Index p) {
  const Index n = n_min + n_unc + n_unobs;
  MatrixXd A = MatrixXd::Zero(n, n);
  A.topLeftCorner(n_min, n_min) =
      test::random_matrix(rng, n_min, n_min) - 3.0 * MatrixXd::Identity(n_min, n_min);
  for (Index k = 0; k < n_unc + n_unobs; ++k) A(n_min + k, n_min + k) = -0.5 - 0.7 * k;
  MatrixXd B = MatrixXd::Zero(n, m), C = MatrixXd::Zero(p, n);
  B.topRows(n_min) = test::random_matrix(rng, n_min, m);
  C.leftCols(n_min) = test::random_matrix(rng, p, n_min);
  // Unobservable modes are driven by the input; uncontrollable ones are seen at the output.
  B.bottomRows(n_unobs) = test::random_matrix(rng, n_unobs, m);
  C.middleCols(n_min, n_unc) = test::random_matrix(rng, p, n_unc);
  const MatrixXd T = test::random_transform(rng, n);
  return similarity_transform(StateSpace(A, B, C, MatrixXd::Zero(p, m)), T);
}

struct HiddenCase {
  Index n_min, n_unc, n_unobs, m, p;
};

class MinimalRealization : public ::testing::TestWithParam<HiddenCase> {};

TEST_P(MinimalRealization, RemovesExactlyTheHiddenModes) {
  const HiddenCase c = GetParam();
  std::mt19937 rng(static_cast<unsigned>(100 + c.n_min * 7 + c.n_unc * 3 + c.n_unobs));
  const StateSpace sys = system_with_hidden_modes(rng, c.n_min, c.n_unc, c.n_unobs, c.m, c.p);
  EXPECT_EQ(controllability_staircase(sys).order, c.n_min + c.n_unobs);
  EXPECT_EQ(observability_staircase(sys).order, c.n_min + c.n_unc);
  const StateSpace mr = minimal_realization(sys);
  EXPECT_EQ(mr.order(), c.n_min);
  EXPECT_LT(tf_distance(mr, sys), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Cases, MinimalRealization,
                         ::testing::Values(HiddenCase{3, 1, 0, 1, 1}, HiddenCase{3, 0, 2, 1, 1},
                                           HiddenCase{4, 2, 1, 2, 1}, HiddenCase{2, 1, 1, 1, 2},
                                           HiddenCase{5, 0, 0, 2, 2}, HiddenCase{1, 3, 2, 1, 1}));

TEST(Staircase, StructureAndOrthogonality) {
  std::mt19937 rng(16);
  const StateSpace sys = system_with_hidden_modes(rng, 3, 2, 0, 1, 1);
  const Staircase s = controllability_staircase(sys);
  ASSERT_EQ(s.order, 3);
  EXPECT_LT((s.Q.transpose() * s.Q - MatrixXd::Identity(5, 5)).norm(), 1e-13);
  EXPECT_TRUE(s.system.A().bottomLeftCorner(2, 3).isZero(0.0));
  EXPECT_TRUE(s.system.B().bottomRows(2).isZero(0.0));
  // Single input: the controllable part is upper Hessenberg with block sizes 1, 1, 1.
  EXPECT_EQ(s.block_sizes, (std::vector<Index>{1, 1, 1}));
  EXPECT_TRUE(s.system.B().block(1, 0, 2, 1).isZero(0.0));
  EXPECT_NEAR(s.system.A()(2, 0), 0.0, 0.0);
  EXPECT_LT(tf_distance(s.system, sys), 1e-10);
}

TEST(Gramians, SolveTheirLyapunovEquationsAndClosedForm) {
  std::mt19937 rng(17);
  const StateSpace sys = test::random_system(rng, 4, 2, 1);
  const MatrixXd Wc = controllability_gramian(sys), Wo = observability_gramian(sys);
  const MatrixXd rc = sys.A() * Wc + Wc * sys.A().transpose() + sys.B() * sys.B().transpose();
  const MatrixXd ro = sys.A().transpose() * Wo + Wo * sys.A() + sys.C().transpose() * sys.C();
  EXPECT_LT(rc.norm() / (sys.B().squaredNorm() + 2 * sys.A().norm() * Wc.norm()), 1e-13);
  EXPECT_LT(ro.norm() / (sys.C().squaredNorm() + 2 * sys.A().norm() * Wo.norm()), 1e-13);
  // Diagonal A: Wc_ij = b_i b_j / -(a_i + a_j).
  MatrixXd A = MatrixXd::Zero(2, 2);
  A.diagonal() << -1.0, -4.0;
  const MatrixXd B = (MatrixXd(2, 1) << 2.0, 3.0).finished();
  const MatrixXd W =
      controllability_gramian(StateSpace(A, B, MatrixXd::Ones(1, 2), MatrixXd::Zero(1, 1)));
  EXPECT_NEAR(W(0, 0), 4.0 / 2.0, 1e-14);
  EXPECT_NEAR(W(0, 1), 6.0 / 5.0, 1e-14);
  EXPECT_NEAR(W(1, 1), 9.0 / 8.0, 1e-14);
  const StateSpace unstable(MatrixXd::Identity(2, 2), MatrixXd::Ones(2, 1), MatrixXd::Ones(1, 2),
                            MatrixXd::Zero(1, 1));
  EXPECT_THROW(controllability_gramian(unstable), InvalidArgument);
}

}  // namespace
}  // namespace keel
