// Worst-case peak gain (WCPG) of a stable discrete system with a guaranteed enclosure, and
// overflow-free fixed-point signal formats certified with it (docs/wcpg.md).
//
// For x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] (x[0] = 0) the WCPG matrix is
//   W = |D| + sum_{k >= 0} |C A^k B|      (entrywise absolute values),
// so that |u_j[k]| <= ubar_j for all k, j implies |y_i[k]| <= (W ubar)_i for all k, and the
// bound is approached by the input u_j[t] = ubar_j sign(h_ij[k - t]) (h the impulse response).
//
// Guarantee: wcpg() returns entrywise intervals [lower, upper] that contain the exact W of the
// system whose coefficients are exactly the given doubles. Every floating-point operation that
// contributes to `lower` or `upper` is either bounded a priori (Higham's gamma_n for the dot
// products, plus an underflow term) or rounded outward with std::nextafter, so the enclosure
// holds whatever the rounding errors are (no fesetround, no assumption beyond IEEE binary64
// round-to-nearest arithmetic).
#pragma once

#include <string>
#include <vector>

#include "synthesis/eigen.hpp"
#include "synthesis/finite_precision.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

/// Options of wcpg().
struct WcpgOptions {
  /// Requested width: every entry ends with upper - lower <= epsilon * lower (relative) or
  /// upper - lower <= epsilon (absolute). In relative mode an entry whose whole enclosure is
  /// below epsilon * max_ij lower_ij (a zero or negligible entry) also counts as converged.
  double epsilon = 1e-8;
  bool relative = true;
  /// Cap on the truncation length N (number of impulse-response terms summed).
  long max_terms = 5'000'000;
};

/// What wcpg() could establish.
enum class WcpgStatus {
  Established,     ///< lower <= W <= upper entrywise and the width meets the request
  NotEstablished,  ///< lower <= W <= upper still hold, but the width goal was not met (reason)
  Undefined,       ///< A is not (numerically) Schur stable: W is infinite or undefined (reason)
};

/// An enclosure of the WCPG matrix (outputs x inputs).
struct WcpgResult {
  WcpgStatus status = WcpgStatus::Undefined;
  std::string reason;     ///< why not Established (empty when Established)
  Eigen::MatrixXd lower;  ///< guaranteed lower bounds (the truncated sum rounded down)
  Eigen::MatrixXd upper;  ///< guaranteed upper bounds (truncated sum + tail, rounded up);
                          ///< +infinity where nothing is guaranteed (status Undefined)
  long terms = 0;         ///< truncation length N: terms k = 0..N-1 summed explicitly
  /// Which basis the iteration ran in: "eigenvectors" (verified complex diagonalization),
  /// "schur" (verified complex Schur vectors, A = U T U^*) or "original" (A itself).
  std::string basis;
  double spectral_radius = 0.0;  ///< max |eigenvalue of A| (floating-point estimate)
  /// The proved contraction factor theta < 1: |A~^j| <= G^j and G w <= theta w for a positive w
  /// (A~ the system matrix in `basis`); the tail bound carries 1 / (1 - theta).
  double contraction = 0.0;
  bool established() const { return status == WcpgStatus::Established; }
};

/// WCPG enclosure of a discrete system (InvalidArgument for a continuous system, epsilon <= 0
/// or not finite, max_terms < 1). Method (docs/wcpg.md): the system is brought to a verified
/// basis (V, X ~ V^-1 with ||I - X V|| < 1/2 checked rigorously, so V^-1 is enclosed: complex
/// eigenvectors, complex Schur vectors or the identity, whichever contracts and promises the
/// narrowest result), the terms C A^k B are enclosed by midpoint-radius complex interval
/// iteration, the lower sum is rounded down and the upper sum rounded up, and the tail
/// sum_{k>=N} is bounded by |C~| G^j |Z_N| <= |C~| w alpha / (1 - theta) with a positive w,
/// G w <= theta w, theta < 1. N grows until the requested width is met, max_terms is reached,
/// or the binary64 rounding part of the width alone exceeds the request (NotEstablished, with
/// the reason). Undefined when the floating-point spectral radius of A is >= 1.
WcpgResult wcpg(const StateSpace& system, const WcpgOptions& options = {});

/// Options of certified_signal_formats().
struct CertifiedFormatOptions {
  int word_length = 16;  ///< W of every state and output (and of y unless y_format is set)
  double y_bound = 1.0;  ///< Y: the controller input satisfies |y_j[k]| <= Y (before quantizing)
  Rounding rounding = Rounding::Nearest;
  int accumulator_bits = 64;  ///< 64 or 32 (see SignalFormats)
  /// F_y; SignalFormats::kAutomatic: W - 1 - ceil(log2 Y) (Y itself representable).
  int y_fractional_bits = SignalFormats::kAutomatic;
  WcpgOptions wcpg{1e-6, true, 5'000'000};
  int max_iterations = 64;  ///< MSB/LSB fixed-point iterations
};

/// Formats of every state and output of a quantized controller in which no state, output or
/// accumulator can overflow for any input with |y| <= Y, rounding errors included.
///
/// Model (exactly FixedPointController's arithmetic): with the implemented coefficients
/// (realization.values) and yq the quantized input (|yq| <= Ybar = Y + the input rounding),
///   x~[k+1] = A x~[k] + B yq[k] + ex[k],   u~[k] = C x~[k] + D yq[k] + eu[k],
/// where ex_i, eu_i are the rounding errors of row i (products brought to the accumulator and
/// the accumulator brought to the row's format), |e| <= ebar: 1/2 (Nearest) or 1 (Truncate)
/// LSB per rounding. As long as nothing saturated, the values are the outputs of the system
/// (A, [B I 0], [I; C], [0 0 0; D 0 I]) driven by (yq, ex, eu), so
///   |x~_i| <= (W_yx Ybar + W_ex ebar_x)_i,  |u~_i| <= (W_yu Ybar + W_eu ebar_x + ebar_u)_i
/// with the upper ends of a wcpg() enclosure; by induction on k nothing ever saturates when
/// each bound is <= the format's max_value. The MSB m_i (values in [-2^m, 2^m)) and LSB
/// m_i - W + 1 of each signal are iterated to the narrowest formats that satisfy this.
struct CertifiedFormats {
  /// Per-signal formats (x_each, u_each) ready for FixedPointController / generate_fixed_point_c.
  SignalFormats signals;
  std::vector<int> state_msb, output_msb;  ///< m_i = W - 1 - F_i
  /// MSB of every intermediate sum of the state / output row i (|partial| < 2^m); every one is
  /// below the accumulator's own MSB (accumulator_bits - 1 - F_acc).
  std::vector<int> state_accumulator_msb, output_accumulator_msb;
  Eigen::VectorXd state_bound, output_bound;  ///< the certified |x~_i|, |u~_i| bounds (units)
  Eigen::VectorXd state_error, output_error;  ///< ebar per row (units)
  double y_bound_quantized = 0.0;             ///< Ybar
  WcpgResult wcpg;                            ///< enclosure of the system above
  int iterations = 0;
};

/// Certified formats (InvalidArgument for Y <= 0 or not finite, a bad word length or
/// accumulator, inconsistent realization sizes, an infinite or undefined WCPG (e.g. a controller
/// with an integrator), or when no format fits within the iterations: the message names the
/// field). The WCPG upper ends are used even when its width goal was missed (they still hold).
CertifiedFormats certified_signal_formats(const QuantizedRealization& realization,
                                          const CertifiedFormatOptions& options);

}  // namespace keel
