// The Pareto study (studies/fwl_pareto.hpp) on the UH-60 loop at h = 0.01 s with a coarse grid:
// every point is a realization of the same controller, the single-measure points are the minima
// of their measure among the swept points, the front flags are exactly the non-dominated points,
// the rank correlations are in [-1, 1] over the accepted points, and bad options are refused by
// name.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "base/error.hpp"
#include "models/uh60.hpp"
#include "require_solvers.hpp"
#include "studies/fwl_pareto.hpp"

namespace keel::studies {
namespace {

TEST(FwlPareto, Uh60CoarseFrontIsConsistent) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs");
  FwlParetoOptions o;
  o.grid_steps = 2;  // 6 searches
  int messages = 0;
  o.progress = [&](const std::string&) { ++messages; };
  const FwlParetoResult r = uh60_fwl_pareto(models::Uh60Variant::RadianConsistent, 0.01, o);
  ASSERT_EQ(r.points.size(), 6u + 4u + 1u);  // the sweep, the four standard forms, min delta Psi
  EXPECT_EQ(r.delta, 1.0 / 128.0);           // the power of two nearest 0.01 s
  EXPECT_GE(messages, 6);
  const FwlParetoPoint& ref = r.points.front();  // the w = (0, 0, 1) point
  // Every point realizes the same controller: frequency responses agree.
  int references = 0;
  for (const FwlParetoPoint& p : r.points) {
    // A reference whose measures cannot be computed says why (the unscaled modal form's loop
    // matrix is so badly scaled that its Stein equations are refused as nearly singular).
    if (!p.swept && !p.accepted) {
      EXPECT_FALSE(p.message.empty()) << p.label;
      continue;
    }
    references += p.swept ? 0 : 1;
    ASSERT_TRUE(p.accepted) << p.label << ": " << p.message;
    for (double w : {0.01, 0.3, 3.0, 100.0}) {
      const Eigen::MatrixXcd a = p.controller->frequency_response(w),
                             b = ref.controller->frequency_response(w);
      EXPECT_LE((a - b).norm(), 1e-8 * b.norm()) << p.label << " at " << w;
    }
    EXPECT_TRUE(p.shift.error.empty()) << p.label << ": " << p.shift.error;
    EXPECT_TRUE(p.delta.error.empty()) << p.label << ": " << p.delta.error;
  }
  // The vertex w = (1,0,0) minimizes Psi among the swept points (each other point minimizes a
  // weighted sum that includes other measures), likewise (0,1,0) for M_L2 and (0,0,1) for G.
  auto vertex = [&](double wp, double wl, double wn) -> const FwlParetoPoint& {
    for (const FwlParetoPoint& p : r.points) {
      if (p.swept && p.w_psi == wp && p.w_l2 == wl && p.w_noise == wn) return p;
    }
    throw std::runtime_error("vertex not found");
  };
  const FwlParetoPoint &vp = vertex(1, 0, 0), &vl = vertex(0, 1, 0), &vn = vertex(0, 0, 1);
  for (const FwlParetoPoint& p : r.points) {
    if (!p.swept) continue;
    EXPECT_GE(p.psi, vp.psi * (1 - 1e-6)) << p.label;
    EXPECT_GE(p.l2, vl.l2 * (1 - 1e-6)) << p.label;
    EXPECT_GE(p.noise, vn.noise * (1 - 1e-6)) << p.label;
  }
  // Front flags: a point is on the front iff no other point is at least as good in all three
  // measures and better in one.
  int on_front = 0;
  for (const FwlParetoPoint& p : r.points) {
    if (!p.accepted) continue;
    bool dominated = false;
    for (const FwlParetoPoint& q : r.points) {
      if (&q == &p || !q.accepted) continue;
      dominated = dominated || (q.psi <= p.psi && q.l2 <= p.l2 && q.noise <= p.noise &&
                                (q.psi < p.psi || q.l2 < p.l2 || q.noise < p.noise));
    }
    EXPECT_EQ(p.on_front, !dominated) << p.label;
    on_front += p.on_front ? 1 : 0;
  }
  EXPECT_GE(on_front, 3);  // the three vertices at least (distinct minima)
  EXPECT_GE(references, 2);
  // 3 measures x 4 outcomes, each over the accepted points (a min word length of -1 would be
  // left out) and within [-1, 1].
  ASSERT_EQ(r.correlations.size(), 24u);  // over the front and over all points
  for (const FwlRankCorrelation& c : r.correlations) {
    EXPECT_GE(c.points, 3) << c.measure << " / " << c.outcome;
    if (std::isfinite(c.rho)) {
      EXPECT_LE(std::abs(c.rho), 1.0 + 1e-12);
    }
  }
  EXPECT_FALSE(r.best_overall.empty());
  // The delta structure's own search: its optimum's delta-form Psi is below that of the
  // companion form it started from (a start of the search) by orders of magnitude, and below the
  // balanced form's.
  const FwlParetoPoint* dmin = nullptr;
  const FwlParetoPoint *tf = nullptr, *balanced = nullptr;
  for (const FwlParetoPoint& p : r.points) {
    if (p.label.rfind("min delta-form Psi", 0) == 0) dmin = &p;
    if (p.label.rfind("transfer-function", 0) == 0) tf = &p;
    if (p.label.rfind("balanced", 0) == 0) balanced = &p;
  }
  ASSERT_TRUE(dmin && tf && balanced);
  ASSERT_TRUE(dmin->accepted) << dmin->message;
  EXPECT_LT(dmin->delta.psi, 1e-3 * tf->delta.psi);
  EXPECT_LT(dmin->delta.psi, balanced->delta.psi);
  // The report files: the table has a row per point.
  const auto files = fwl_pareto_files(r);
  for (const char* name : {"pareto.md", "pareto.json", "pareto.csv", "front.png"}) {
    EXPECT_TRUE(files.count(name)) << name;
  }
  EXPECT_NE(files.at("pareto.md").find("Best predictor"), std::string::npos);
}

TEST(FwlPareto, RefusesBadOptionsByName) {
  FwlParetoOptions o;
  o.grid_steps = 0;
  try {
    uh60_fwl_pareto(models::Uh60Variant::RadianConsistent, 0.01, o);
    ADD_FAILURE() << "grid_steps 0 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("grid_steps"), std::string::npos);
  }
  o = {};
  o.word_length = 40;
  EXPECT_THROW(uh60_fwl_pareto(models::Uh60Variant::RadianConsistent, 0.01, o), InvalidArgument);
  o = {};
  EXPECT_THROW(uh60_fwl_pareto(models::Uh60Variant::RadianConsistent, 0.0, o), InvalidArgument);
  o.solver = "no-such-solver";
  EXPECT_THROW(uh60_fwl_pareto(models::Uh60Variant::RadianConsistent, 0.01, o), InvalidArgument);
}

}  // namespace
}  // namespace keel::studies
