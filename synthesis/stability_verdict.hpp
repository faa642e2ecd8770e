// The one stability verdict of keel: "is this loop (or matrix) asymptotically stable", used by
// every study that says "stable" (analyze, simulate, fwl, finite precision, the word-length
// searches, certify's forms, the Pareto study, Nyquist margins, Python). It errs only on the
// safe side and escalates instead of guessing (docs/exact-stability.md, "The verdict ladder"):
//   1. floating point: the eigenvalues with their first-order rounding bounds
//      (eigenvalue_rounding_bounds). Every eigenvalue farther on the stable side than
//      `clearance_factor` times its bound: stable; one that far on the unstable side: unstable.
//   2. otherwise, up to `exact_limit` states: the exact rational test of the matrix as stored
//      (certify_stability / certify_closed_loop: Schur-Cohn/Jury or Routh-Hurwitz on the exact
//      characteristic polynomial), which always decides;
//   3. otherwise "not established", with the reason.
// An eigenvalue exactly on the boundary (a plant mode at z = 1 that no controller moves, computed
// at 1 - 6e-14) is therefore never called stable.
#pragma once

#include "synthesis/eigen.hpp"

#include "synthesis/closed_loop.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel {

struct StabilityVerdictOptions {
  /// Largest order N whose undecided floating-point verdict goes to the exact rational test. Its
  /// cost grows fast with N for full-precision entries (0.04 s at N = 12, 0.7 s at N = 20 on one
  /// core; docs/exact-stability.md). 0: never escalate.
  Eigen::Index exact_limit = 16;
  /// Floating point decides only when every eigenvalue is at least this many times its
  /// first-order rounding bound from the boundary (the bound drops higher-order terms: at 1, one
  /// loop with an exact eigenvalue at z = 1 was called stable; docs/exact-stability.md); nearer
  /// loops go to the exact test. >= 1.
  double clearance_factor = 8.0;
};

/// The verdict for the dense matrix A (discrete for sample_time > 0, continuous for 0), each
/// entry taken as the exact double it is. Never throws for a finite square A: an eigensolver or
/// exact-test failure gives NotEstablished with the reason. InvalidArgument for a non-square A or
/// a negative or non-finite sample_time.
StabilityAssessment stability_verdict(const Eigen::MatrixXd& A, double sample_time,
                                      const StabilityVerdictOptions& options = {});

/// The verdict for the closed loop A_cl = M0 + M1 X M2 of `loop` (its sample time); the exact
/// rung forms A_cl exactly in rational arithmetic from the loop's doubles (certify_closed_loop),
/// so a quantized controller is judged with exactly its quantized coefficients.
StabilityAssessment stability_verdict(const ClosedLoop& loop,
                                      const StabilityVerdictOptions& options = {});

}  // namespace keel
