// KEEL_REQUIRE_SOLVERS: a test that needs particular solvers skips, saying which, in a build
// without their backend (KEEL_WITH_IPOPT, KEEL_WITH_NLOPT, KEEL_WITH_CERES).
#pragma once

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "solvers/registry.hpp"

namespace keel::test {

/// The first of `names` that this build does not have, or empty when it has them all.
inline std::string missing_solver(const std::vector<std::string>& names) {
  for (const std::string& n : names) {
    if (registered_solvers({n}).empty()) return n;
  }
  return "";
}

}  // namespace keel::test

/// Skips the current test (GTEST_SKIP) unless every named solver is in this build.
#define KEEL_REQUIRE_SOLVERS(...)                                                         \
  do {                                                                                    \
    const std::string keel_missing_solver_ = ::keel::test::missing_solver({__VA_ARGS__}); \
    if (!keel_missing_solver_.empty()) {                                                  \
      GTEST_SKIP() << "solver " << keel_missing_solver_ << " is not in this build";       \
    }                                                                                     \
  } while (false)
