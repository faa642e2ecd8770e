// Exception types used across keel.
#pragma once

#include <stdexcept>
#include <string>

namespace keel {

/// Thrown when input data violates a documented precondition: a dimension mismatch, a
/// non-finite entry, a negative sample time, a non-square matrix. `what()` is one line that
/// names the offending field and the problem, e.g. "StateSpace: B has 2 rows, expected 3 (rows of
/// A)".
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Thrown when a numerical method cannot return a trustworthy answer: a Riccati equation with
/// no stabilizing solution, a singular similarity transform, a LAPACK failure. `what()` says why.
/// keel never returns a silently wrong result in place of this exception.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace keel
