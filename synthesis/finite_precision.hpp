// Finite-precision implementations of a discrete controller realization (seed sections 4.1-4.2;
// docs/finite-precision.md): fixed-point coefficient and signal formats, quantization, a
// bit-exact integer simulator, reduced-mantissa floating point, state scaling, and the
// closed-loop stability of the quantized loop with the smallest stable word length.
//
// The controller is x[k+1] = A x[k] + B y[k], u[k] = C x[k] + D y[k] (sample time h > 0), y the
// measured plant output, u the control (keel's sign convention: u is added to the plant input).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "synthesis/eigen.hpp"

#include "synthesis/fragility.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

using MatrixXi64 = Eigen::Matrix<std::int64_t, Eigen::Dynamic, Eigen::Dynamic>;
using VectorXi64 = Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1>;

/// How a value is brought to fewer fractional bits (or mantissa bits, for coefficients).
enum class Rounding {
  /// Round to nearest, ties toward +infinity: q = floor(v 2^F + 1/2) (one add and an arithmetic
  /// shift in integer arithmetic). |q 2^-F - v| <= 2^-(F+1).
  Nearest,
  /// Two's-complement truncation (floor, toward -infinity): 0 <= v - q 2^-F < 2^-F.
  Truncate,
};

/// A two's-complement fixed-point format: an integer q in [-2^(W-1), 2^(W-1) - 1] stands for
/// q 2^-F. F may be negative or larger than W - 1 (coefficients much larger or smaller than 1).
/// Overflow always saturates to the nearest end of the range.
struct FixedPointFormat {
  int word_length = 16;      ///< W, bits including the sign, 2..32
  int fractional_bits = 15;  ///< F
  std::int64_t max_integer() const { return (std::int64_t{1} << (word_length - 1)) - 1; }
  std::int64_t min_integer() const { return -(std::int64_t{1} << (word_length - 1)); }
  double resolution() const;  ///< 2^-F
  double max_value() const;   ///< max_integer() 2^-F
};

/// Throws InvalidArgument unless 2 <= W <= 32 and |F| <= 62.
void validate_format(const FixedPointFormat& format, const std::string& what);

/// Saturating conversion of a real value to the format (rounding as given).
std::int64_t quantize_value(double v, const FixedPointFormat& format, Rounding rounding);

/// The rule that picks F for a group of coefficients with word length W: the largest F such that
/// the largest magnitude in the group still fits after rounding (no coefficient saturates), i.e.
/// F = W - 1 - ceil(log2 max|c|) (one less if rounding up would overflow). An all-zero group gets
/// F = W - 1.
FixedPointFormat coefficient_format(const Eigen::Ref<const Eigen::MatrixXd>& group,
                                    int word_length);

/// Coefficient groups, in the order used by the arrays below.
enum CoefficientGroup { kGroupA = 0, kGroupB = 1, kGroupC = 2, kGroupD = 3 };

/// One format per group A_c, B_c, C_c, D_c.
using CoefficientFormats = std::array<FixedPointFormat, 4>;

/// coefficient_format applied to each of A, B, C, D of `controller` with the same W.
CoefficientFormats coefficient_formats(const StateSpace& controller, int word_length);

/// A discrete controller with fixed-point coefficients: integers (A_int(i, j) 2^-F_A = A(i, j))
/// and the same values as doubles in `values` (same sample time).
struct QuantizedRealization {
  CoefficientFormats formats;
  Rounding rounding = Rounding::Nearest;
  MatrixXi64 A, B, C, D;
  StateSpace values;
  /// Number of coefficients that saturated (0 with coefficient_formats()).
  int saturated = 0;
};

/// Quantizes a discrete realization (InvalidArgument if it is continuous or a format is bad).
QuantizedRealization quantize_realization(const StateSpace& controller,
                                          const CoefficientFormats& formats,
                                          Rounding rounding = Rounding::Nearest);

/// Signal formats of the fixed-point implementation and its arithmetic options.
struct SignalFormats {
  FixedPointFormat y{16, 12};  ///< controller input (plant measurement)
  FixedPointFormat x{16, 12};  ///< every controller state
  FixedPointFormat u{16, 12};  ///< controller output
  /// Rounding of the input, of products brought to the accumulator format and of the
  /// accumulator brought to the state/output format.
  Rounding rounding = Rounding::Nearest;
  /// Fractional bits of the accumulators; kAutomatic: the largest product fractional bits
  /// (products exact, one rounding per sum) reduced until the worst-case sum fits in
  /// accumulator_bits (checked at construction).
  static constexpr int kAutomatic = -1000;
  int accumulator_fractional_bits = kAutomatic;
  int accumulator_bits = 64;  ///< 64 (int64) or 32 (int32, the int16 C variant)
  /// Optional per-signal formats: when non-empty, x_each[i] is the format of state i (n
  /// entries) and u_each[i] that of output i (m entries), and `x` / `u` are not used for them
  /// (certified_signal_formats in synthesis/wcpg.hpp fills these).
  std::vector<FixedPointFormat> x_each, u_each;
  /// Format of state i / output i (x_each[i] or x; u_each[i] or u).
  const FixedPointFormat& x_format(Eigen::Index i) const {
    return x_each.empty() ? x : x_each[static_cast<std::size_t>(i)];
  }
  const FixedPointFormat& u_format(Eigen::Index i) const {
    return u_each.empty() ? u : u_each[static_cast<std::size_t>(i)];
  }
};

/// The integer arithmetic every fixed-point step performs, resolved for one realization:
/// for each row i of x[k+1] = A x + B y (and of u = C x + D y)
///   p = a_ij * s_j                         (exact, a_ij with F_group, s_j with F_x or F_y)
///   acc += shift(p, F_group + F_s -> F_acc) (exact left shift, or right shift with rounding)
///   result_i = saturate(shift(acc, F_acc -> F_x or F_u))
/// where a right shift by r rounds by floor((p + 2^(r-1)) / 2^r) (Nearest) or floor(p / 2^r)
/// (Truncate). The row order is j = 0..n-1 over x, then j = 0..p-1 over y.
/// With per-signal formats (SignalFormats::x_each, u_each) F_x and F_u depend on the state or
/// output, so the shifts are per column (column_shift) and per row (state_shifts,
/// output_shifts); one F_acc per equation in either case.
struct FixedPointArithmetic {
  int acc_fractional_bits_state = 0;   ///< F_acc of the state update
  int acc_fractional_bits_output = 0;  ///< F_acc of the output equation
  /// Shift (F_product - F_acc; > 0 right with rounding, < 0 left) per group A, B, C, D, for
  /// column 0 (the shift of every column when the signal formats are uniform).
  std::array<int, 4> product_shift{};
  int state_shift = 0;   ///< F_acc_state - F_x of row 0 (>= 0 right shift); uniform case: all rows
  int output_shift = 0;  ///< F_acc_output - F_u of row 0
  /// column_shift[g][j]: the shift of the products of column j of group g (A, B, C, D).
  std::array<std::vector<int>, 4> column_shift;
  std::vector<int> state_shifts;   ///< F_acc_state - F_x_i per state row i (>= 0)
  std::vector<int> output_shifts;  ///< F_acc_output - F_u_i per output row i (>= 0)
  /// log2 of the worst-case accumulator magnitude (all signals and coefficients at their extremes)
  double worst_case_bits = 0.0;
};

/// Resolves the arithmetic (InvalidArgument if the worst-case sum cannot fit the accumulator even
/// at F_acc = min(F_x, F_u) - 0, or formats are invalid).
FixedPointArithmetic resolve_arithmetic(const QuantizedRealization& q,
                                        const SignalFormats& signals);

/// Bit-exact fixed-point implementation of a quantized realization (integer arithmetic only;
/// see FixedPointArithmetic). The state starts at 0.
class FixedPointController {
 public:
  FixedPointController(QuantizedRealization realization, SignalFormats signals);

  void reset();
  /// Integer level: y as integers in the y format; returns u in the u format; updates the state.
  VectorXi64 step_integer(const VectorXi64& y);
  /// Real interface: y quantized (saturating, signals.rounding) on input; u returned as a double.
  Eigen::VectorXd step(const Eigen::VectorXd& y);

  const VectorXi64& state() const { return x_; }
  const QuantizedRealization& realization() const { return q_; }
  const SignalFormats& signals() const { return s_; }
  const FixedPointArithmetic& arithmetic() const { return ar_; }
  /// Saturation events (state or output) since the last reset: a result that left its
  /// format's range and was clamped (counted once per signal and step).
  long saturations() const { return saturations_; }
  /// The same per state i / output i.
  const std::vector<long>& state_saturations() const { return state_saturations_; }
  const std::vector<long>& output_saturations() const { return output_saturations_; }

 private:
  QuantizedRealization q_;
  SignalFormats s_;
  FixedPointArithmetic ar_;
  VectorXi64 x_;
  long saturations_ = 0;
  std::vector<long> state_saturations_, output_saturations_;
};

/// Shift helpers used by the simulator (and mirrored by the generated C code): v 2^-r with
/// rounding for r > 0, v 2^(-r) exactly for r <= 0.
std::int64_t shift_round(std::int64_t v, int r, Rounding rounding);
/// Clamp to the format's integer range.
std::int64_t saturate(std::int64_t v, const FixedPointFormat& format);

/// Rounds v to p mantissa (stored fraction) bits, round to nearest, ties to even; p = 52 is the
/// identity on doubles, p = 23 gives float's significand precision. The exponent range is that of
/// double (no extra overflow or underflow). Requires 1 <= p <= 52.
double round_mantissa(double v, int p);

/// Floating-point implementation with p mantissa bits: every coefficient, the input, every
/// product and every sum is rounded to p bits (correctly rounded: the exact product or sum is
/// recovered by FMA/TwoSum, so there is no double rounding). Evaluation order per row as in
/// FixedPointArithmetic (j over x, then over y, left to right, starting from the first product).
/// With p = 23 this equals IEEE single precision without FMA contraction (barring overflow and
/// subnormals).
class FloatingPointController {
 public:
  FloatingPointController(const StateSpace& controller, int mantissa_bits);
  void reset();
  Eigen::VectorXd step(const Eigen::VectorXd& y);
  const StateSpace& values() const { return values_; }  ///< coefficients after rounding
  const Eigen::VectorXd& state() const { return x_; }
  int mantissa_bits() const { return p_; }

 private:
  double add(double a, double b) const;
  double mul(double a, double b) const;
  StateSpace values_;
  int p_;
  Eigen::VectorXd x_;
};

/// The controller with every coefficient rounded to p mantissa bits.
StateSpace round_realization_mantissa(const StateSpace& controller, int mantissa_bits);

/// State scaling rules: a diagonal similarity T = diag(s) (new state x_i / s_i) such that each
/// scaled state has a unit bound per unit input.
enum class StateScaling {
  None,
  /// l2: s_i = sqrt(W_ii), W = sum_{k<N} A^k B B^T A^kT the controllability Gramian (the
  /// infinite sum when A is stable and it converges within N; the horizon-N sum otherwise, e.g.
  /// an integrator): unit-variance white input -> unit state variance.
  L2,
  /// l-infinity: s_i = sum_{k<N} sum_j |(A^k B)_ij|, the l1 norm of the impulse response from y
  /// to x_i over N steps: |y| <= 1 implies |x_i| <= 1 over the horizon (exactly for a stable A
  /// with a converged tail).
  LInfinity,
};

struct ScalingOptions {
  StateScaling rule = StateScaling::LInfinity;
  int horizon = 2000;  ///< N steps (20 s at h = 0.01 s)
};

/// Per-state bounds s (see StateScaling) of a discrete realization.
Eigen::VectorXd state_bounds(const StateSpace& controller, const ScalingOptions& options);
/// The realization scaled by T = diag(state_bounds) (the rule None returns it unchanged); states
/// with a zero bound are left unscaled.
StateSpace scale_states(const StateSpace& controller, const ScalingOptions& options);

/// Signal formats for word length W: y with F_y = W - 1 - ceil(log2 y_max), x and u from the
/// l-infinity bounds of the realization as it is (state_bounds with LInfinity, times y_max, and
/// the l1 norm of the impulse response y -> u), each with guard_bits extra integer bits.
SignalFormats signal_formats(const StateSpace& controller, int word_length, double y_max,
                             int guard_bits = 1, int horizon = 2000);

/// Closed loop of a discrete plant with a (quantized) controller: its computed eigenvalues and
/// keel's stability verdict of it (stability_verdict: floating point with rounding bounds, then
/// the exact rational test of the loop with exactly these coefficients). `stable` is true only
/// when the verdict is Stable: a loop within rounding of the unit circle is never stable here.
struct QuantizedLoop {
  Eigen::VectorXcd eigenvalues;
  double spectral_radius = 0.0;
  bool stable = false;
  StabilityAssessment stability;
};
QuantizedLoop quantized_loop(const StateSpace& plant, const StateSpace& controller_values);

/// Word-length search. Monotonicity caveat: a longer word does not always give a stable loop when
/// a shorter one did (quantization error is not monotone in W), so every W from min to max is
/// checked and `min_stable` is the smallest W from which every larger W up to `max` is stable
/// (-1 if `max` itself is unstable); `stable` lists the result for each W.
struct WordLengthSearch {
  int min = 0, max = 0;
  std::vector<bool> stable;  ///< stable[W - min]
  int min_stable = -1;
  int first_stable = -1;  ///< smallest W that is stable at all (may be below min_stable)
  bool at(int W) const { return W >= min && W <= max && stable[W - min]; }
};

/// Fixed point: per-group formats from coefficient_formats(controller, W), Nearest rounding,
/// W = min..max (defaults 2..32).
WordLengthSearch fixed_point_word_length(const StateSpace& plant, const StateSpace& controller,
                                         int min = 2, int max = 32,
                                         Rounding rounding = Rounding::Nearest);
/// Floating point: mantissa bits p = min..max (defaults 1..52).
WordLengthSearch mantissa_length(const StateSpace& plant, const StateSpace& controller, int min = 1,
                                 int max = 52);
/// One common fractional-bit count F for all of X (the model of fwl_stability_measure's additive
/// estimate), no saturation: F = min..max; min_stable as above.
WordLengthSearch common_fractional_bits(const StateSpace& plant, const StateSpace& controller,
                                        int min = 0, int max = 48);

}  // namespace keel
