// C99 code generation for quantized controller realizations (docs/finite-precision.md): a
// self-contained C file with a state struct, a reset and a step function, whose arithmetic is
// exactly that of FixedPointController (fixed point) or FloatingPointController with 23 mantissa
// bits (IEEE single precision).
#pragma once

#include <string>

#include "synthesis/finite_precision.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

enum class FixedPointCodeVariant {
  /// int16_t coefficients, states and signals, int32_t accumulators: every coefficient and
  /// signal word length <= 16 and SignalFormats::accumulator_bits == 32.
  Int16,
  /// int32_t coefficients, states and signals, int64_t accumulators: word lengths <= 32 and
  /// accumulator_bits == 64.
  Int32,
};

/// C99 source for `controller` (its quantized realization, signal formats and resolved
/// arithmetic). The file defines, for prefix P (a C identifier):
///   typedef struct { <int>_t x[n]; } P_state;
///   void P_reset(P_state* s);
///   void P_step(P_state* s, const <int>_t y[p], <int>_t u[m]);
/// with y, u, x integers in the documented formats (listed in the file's header comment).
/// Portable C99: right shifts of negative values and left shifts are written as floor
/// divisions and multiplications, so no implementation-defined or undefined behaviour is used.
/// Throws InvalidArgument if the variant does not fit the formats or the prefix is not an
/// identifier.
std::string generate_fixed_point_c(const FixedPointController& controller,
                                   FixedPointCodeVariant variant, const std::string& prefix);

/// C99 source in single precision for `controller` (discrete): coefficients rounded to float;
///   typedef struct { float x[n]; } P_state;  void P_reset(P_state*);
///   void P_step(P_state* s, const float y[p], float u[m]);
/// Evaluation order as FloatingPointController (zero coefficients skipped). Its results equal
/// FloatingPointController(controller, 23) when compiled without FMA contraction
/// (-ffp-contract=off, the default of -std=c99) on a target with FLT_EVAL_METHOD == 0.
std::string generate_float_c(const StateSpace& controller, const std::string& prefix);

}  // namespace keel
