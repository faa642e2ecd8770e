// Closed-loop formation in the A_cl = M0 + M1 X M2 form.
#include <gtest/gtest.h>

#include <random>

#include "base/error.hpp"
#include "synthesis/closed_loop.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using Eigen::MatrixXd;

TEST(ClosedLoop, MatchesPositiveFeedbackInterconnection) {
  std::mt19937 rng(30);
  const StateSpace plant = test::random_system(rng, 4, 2, 3, false, false);
  const StateSpace ctrl = test::random_system(rng, 3, 3, 2, true, true);
  const ClosedLoop cl = form_closed_loop(plant, ctrl);
  const MatrixXd A = cl.A_cl();
  // Direct block formula: [Ap + Bp Dc Cp, Bp Cc; Bc Cp, Ac].
  MatrixXd expected(7, 7);
  expected << plant.A() + plant.B() * ctrl.D() * plant.C(), plant.B() * ctrl.C(),
      ctrl.B() * plant.C(), ctrl.A();
  EXPECT_LT((A - expected).norm(), 1e-13 * expected.norm());
  // Independent route: positive feedback of the two systems has the same poles.
  const StateSpace fb = feedback(plant, ctrl, +1);
  EXPECT_LT(test::spectrum_distance(test::sorted(fb.poles()),
                                    test::sorted(Eigen::EigenSolver<MatrixXd>(A).eigenvalues())),
            1e-9 * A.norm());
  EXPECT_EQ(cl.X.rows(), 2 + 3);
  EXPECT_EQ(cl.X.cols(), 3 + 3);
  // A_cl is affine in X.
  const MatrixXd dX = test::random_matrix(rng, 5, 6);
  EXPECT_LT((cl.A_cl(cl.X + dX) - A - cl.M1 * dX * cl.M2).norm(), 1e-12 * A.norm());
}

TEST(ClosedLoop, RejectsMismatchedInterconnections) {
  std::mt19937 rng(31);
  const StateSpace plant = test::random_system(rng, 3, 1, 1);
  EXPECT_THROW(form_closed_loop(plant, test::random_system(rng, 2, 2, 1)), InvalidArgument);
  EXPECT_THROW(form_closed_loop(plant, test::random_system(rng, 2, 1, 2)), InvalidArgument);
  const StateSpace with_d(plant.A(), plant.B(), plant.C(), MatrixXd::Ones(1, 1));
  EXPECT_THROW(form_closed_loop(with_d, test::random_system(rng, 2, 1, 1)), InvalidArgument);
  const StateSpace disc(MatrixXd::Zero(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1),
                        MatrixXd::Zero(1, 1), 0.1);
  EXPECT_THROW(form_closed_loop(plant, disc), InvalidArgument);
  const ClosedLoop cl = form_closed_loop(plant, test::random_system(rng, 2, 1, 1));
  EXPECT_THROW(cl.A_cl(MatrixXd::Zero(2, 2)), InvalidArgument);
}

TEST(ClosedLoop, StaticControllerHasNoControllerStates) {
  std::mt19937 rng(32);
  const StateSpace plant = test::random_system(rng, 3, 2, 2);
  const MatrixXd K = test::random_matrix(rng, 2, 2);
  const ClosedLoop cl = form_closed_loop(plant, StateSpace::gain(K));
  EXPECT_EQ(cl.controller_order, 0);
  EXPECT_LT((cl.A_cl() - (plant.A() + plant.B() * K * plant.C())).norm(), 1e-13);
}

}  // namespace
}  // namespace keel
