// Numeric constants shared by keel's units.
#pragma once

#include <limits>
#include <numbers>

namespace keel {

/// +infinity (double): unbounded variables and constraints, undefined maxima.
inline constexpr double kInf = std::numeric_limits<double>::infinity();
/// pi, the double nearest to it (std::numbers::pi).
inline constexpr double kPi = std::numbers::pi;

}  // namespace keel
