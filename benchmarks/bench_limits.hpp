// Limits on the size of a benchmark run, checked before any work by every part of `keel bench`
// (the suites, the large-plant scaling table, CAREX/DAREX and the reference comparison) and by
// the Python module's bench.
#pragma once

#include <string>

#include "base/error.hpp"

namespace keel::bench {

/// The most repetitions (timed solves per suite entry, per CAREX/DAREX equation, per large-suite
/// measurement, per side of a reference row) a benchmark takes.
inline constexpr int kMaxRepetitions = 1000;

/// InvalidArgument "--repetitions: N, expected 1 to 1000" unless 1 <= repetitions <=
/// kMaxRepetitions.
inline void check_repetitions(int repetitions) {
  if (repetitions < 1 || repetitions > kMaxRepetitions) {
    throw InvalidArgument("--repetitions: " + std::to_string(repetitions) + ", expected 1 to " +
                          std::to_string(kMaxRepetitions));
  }
}

}  // namespace keel::bench
