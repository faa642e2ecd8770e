// The Mullis-Roberts closed form reached by a search: the controller-alone roundoff noise gain
// (synthesis/fwl_measures.hpp, RoundoffNoiseOfTransform of a StateSpace) minimized over the
// similarity T with NLopt's L-BFGS through keel's solver registry, from T = I, against
// (1/n)(sum of the Hankel singular values)^2 from keel's hankel_singular_values and from Octave
// (tests/fixtures/fwl.json, hsvd).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "fixture_io.hpp"
#include "require_solvers.hpp"
#include "solvers/problem.hpp"
#include "solvers/registry.hpp"
#include "synthesis/fwl_measures.hpp"

namespace keel {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// min over vec(T) of the Mullis-Roberts measure of the controller realization T.
class FwlMullisRobertsProblem final : public Problem {
 public:
  explicit FwlMullisRobertsProblem(const StateSpace& controller)
      : n_(controller.order()), gain_(controller) {}
  std::string name() const override { return "mullis-roberts"; }
  Index dimension() const override { return n_ * n_; }
  std::vector<StartingPoint> starting_points() const override {
    const MatrixXd I = MatrixXd::Identity(n_, n_);
    return {{"identity", Eigen::Map<const VectorXd>(I.data(), n_ * n_)}};
  }
  double objective(const Eigen::Ref<const VectorXd>& x) const override {
    return gain_.value(Eigen::Map<const MatrixXd>(x.data(), n_, n_));
  }
  VectorXd gradient(const Eigen::Ref<const VectorXd>& x) const override {
    MatrixXd G;
    gain_.value_and_gradient(Eigen::Map<const MatrixXd>(x.data(), n_, n_), G);
    return Eigen::Map<const VectorXd>(G.data(), n_ * n_);
  }
  ProblemCapabilities capabilities() const override {
    ProblemCapabilities c;
    c.gradient = true;
    return c;
  }

 private:
  Index n_;
  RoundoffNoiseOfTransform gain_;
};

TEST(FwlSearch, MullisRobertsMinimumIsReachedFromTheIdentity) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs");
  const test::Json fixture = test::load_fixture("fwl.json");
  const test::Json& cases = fixture.at("cases");
  int searched = 0;
  double worst = 0.0;
  for (const std::string name :
       {"siso3_current_similar", "mimo2x2_current_similar", "mimo3x2_predictor_similar"}) {
    SCOPED_TRACE(name);
    const test::Json* c = nullptr;
    for (const auto& e : cases)
      if (e.at("name").get<std::string>() == name) c = &e;
    ASSERT_NE(c, nullptr);
    const double h = c->at("h").get<double>();
    const StateSpace ctrl(test::to_matrix(c->at("Ac")), test::to_matrix(c->at("Bc")),
                          test::to_matrix(c->at("Cc")), test::to_matrix(c->at("Dc")), h);
    const double closed_form = mullis_roberts_minimum(ctrl);
    const double octave = c->at("mullis_roberts_min").get<double>();
    EXPECT_LE(std::abs(closed_form - octave), 1e-8 * octave);
    const FwlMullisRobertsProblem problem(ctrl);
    ASSERT_TRUE(check_derivatives(problem, problem.starting_points()[0].x).passed);
    SolverOptions o;
    o.tolerance = 1e-14;
    o.max_iterations = 20000;
    const SolverResult r =
        make_solver("nlopt:lbfgs")->solve(problem, problem.starting_points()[0].x, o);
    ASSERT_TRUE(std::isfinite(r.objective)) << r.message;
    const double start = problem.objective(problem.starting_points()[0].x);
    const double rel = (r.objective - closed_form) / closed_form;
    std::printf("%s: start %.10g, reached %.12g, closed form %.12g (rel %.2e, %d evaluations)\n",
                name.c_str(), start, r.objective, closed_form, rel, r.iterations);
    EXPECT_GT(start, closed_form * (1.0 + 1e-3));  // the search had work to do
    EXPECT_GE(rel, -1e-12);                        // nothing below the minimum
    EXPECT_LE(rel, 1e-6);
    worst = std::max(worst, rel);
    ++searched;
  }
  EXPECT_EQ(searched, 3);
  std::printf("worst relative gap to (1/n)(sum sigma)^2: %.2e\n", worst);
}

}  // namespace
}  // namespace keel
