// Exact stability verification of a matrix or of an implemented closed loop
// (docs/exact-stability.md). Every double is taken as the exact rational it is; the
// characteristic polynomial det(zI - A) is computed in rational arithmetic (GMP) by an exact
// Hessenberg reduction, and its roots are located by the Schur-Cohn/Jury recursion (discrete) or
// the Routh array (continuous), with no tolerance anywhere. Beside the exact verdict, a rigorous
// floating-point enclosure (Bauer-Fike with an exactly computed residual) bounds how far the
// exact eigenvalues can be from the computed (Eigen) ones, and says whether floating point alone
// would have decided.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "synthesis/eigen.hpp"

#include "synthesis/closed_loop.hpp"

namespace keel {

/// Verdict of the exact test and the rigorous floating-point margin.
/// Signed distance to the stability boundary: d(lambda) = -Re(lambda) (continuous) or
/// 1 - |lambda| (discrete); d > 0 on the stable side.
struct StabilityCertificate {
  /// EXACT: every root of det(zI - A) strictly inside the unit circle (discrete, sample_time > 0)
  /// or strictly in the open left half plane (continuous); a root on the boundary counts as not
  /// stable. Degree 0 (empty A) is stable.
  bool stable = false;
  /// "Schur-Cohn/Jury" (discrete) or "Routh-Hurwitz" (continuous).
  std::string method;
  /// N = rows of A.
  int degree = 0;
  /// c_N = 1, c_{N-1}, ..., c_0 of det(zI - A) (highest power first), each exact coefficient
  /// rounded to the nearest double (ties to even), for display.
  std::vector<double> characteristic_polynomial;
  /// Largest bit size (numerator + denominator, reduced) of an exact coefficient: shows how big
  /// the exact numbers got.
  int max_coefficient_bits = 0;
  /// min over the computed (Eigen::EigenSolver) eigenvalues of d(lambda), in double arithmetic;
  /// +inf for N = 0, NaN when the eigensolver fails.
  double fp_distance = 0.0;
  /// Rigorous r: every exact eigenvalue of A lies within r of some computed eigenvalue (0 for
  /// N = 0; +inf when it cannot be bounded: eigensolver failure, eigenvector matrix numerically
  /// singular).
  double eigenvalue_error_bound = std::numeric_limits<double>::infinity();
  /// Certified lower bound on min over the exact eigenvalues of d: min_k dlow(lambda_k) - r
  /// rounded down, with dlow a certified lower bound of d at the computed eigenvalue (exact for
  /// continuous loops). > 0 proves stability independently of the exact test; -inf when r is.
  double margin_lower_bound = -std::numeric_limits<double>::infinity();
  /// The rigorous bound alone decides: margin_lower_bound > 0 (stable), or some connected
  /// component of the union of the discs |z - lambda_k| <= r lies entirely on the unstable side
  /// (each of its discs has d(lambda_k) + r < 0, checked exactly), which proves an exact
  /// eigenvalue unstable.
  bool floating_point_decides = false;
  /// Wall time of this certificate in seconds (steady_clock).
  double seconds = 0.0;
};

/// Certificate for the matrix A, each entry taken as the exact rational it is. sample_time > 0:
/// discrete (Schur-Cohn/Jury); 0: continuous (Routh-Hurwitz). InvalidArgument for a non-square or
/// non-finite A or a negative or non-finite sample_time. NumericalError only if the exact verdict
/// and the rigorous floating-point bound contradict each other (an internal error).
StabilityCertificate certify_stability(const Eigen::MatrixXd& A, double sample_time);

/// Certificate of the closed loop with A_cl = M0 + M1 X M2 formed EXACTLY in rational arithmetic
/// from the loop's double matrices (not from the rounded loop.A_cl(), which only supplies the
/// computed eigenpairs for the floating-point bound; the residual uses the exact A_cl);
/// sample_time from the loop. InvalidArgument for inconsistent shapes or non-finite entries.
StabilityCertificate certify_closed_loop(const ClosedLoop& loop);

/// The exact verdict alone (no floating-point enclosure, about 20x cheaper than the
/// certificates above for small loops): every root of the exact det(zI - A) strictly inside the
/// unit circle (sample_time > 0) or in the open left half plane (0). InvalidArgument as for
/// certify_stability / certify_closed_loop.
bool exactly_stable(const Eigen::MatrixXd& A, double sample_time);
bool exactly_stable(const ClosedLoop& loop);

/// The exact coefficients of det(zI - A), highest power first (c_N = "1"), as reduced "p/q"
/// strings ("p" when q = 1). InvalidArgument as for certify_stability.
std::vector<std::string> exact_characteristic_polynomial(const Eigen::MatrixXd& A);

/// Exact Routh-Hurwitz test of the polynomial c[0] s^n + ... + c[n] (highest power first, each
/// double taken exactly): true iff every root has Re < 0. InvalidArgument if empty, c[0] == 0 or
/// an entry is not finite.
bool routh_hurwitz_stable(const std::vector<double>& coefficients);

/// Exact Schur-Cohn/Jury test of c[0] z^n + ... + c[n] (highest power first, exact): true iff
/// every root has |z| < 1. InvalidArgument as for routh_hurwitz_stable.
bool schur_cohn_stable(const std::vector<double>& coefficients);

}  // namespace keel
