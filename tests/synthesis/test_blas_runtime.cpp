// The BLAS keel runs on is the one the system's generic libblas.so.3 names (or LD_LIBRARY_PATH
// chose), not one a dependency linked in by its own name, and its thread count can be pinned.
#include "synthesis/blas_runtime.hpp"

#include <gtest/gtest.h>
#include <limits.h>
#include <stdlib.h>

#include <cstdlib>
#include <string>

#include "base/error.hpp"

namespace keel {
namespace {

std::string real_path(const std::string& p) {
  char buffer[PATH_MAX];
  return realpath(p.c_str(), buffer) != nullptr ? std::string(buffer) : std::string();
}

TEST(BlasRuntime, DgemmComesFromTheGenericLibblas) {
  const BlasRuntime r = blas_runtime();
  ASSERT_FALSE(r.library.empty());
  // Without LD_LIBRARY_PATH the dynamic linker resolves libblas.so.3 through the alternatives
  // link; the library that defines dgemm_ must be that file (ATLAS's libf77blas, which Debian's
  // Ceres names, must not have been linked in front of it: cmake/blas.cmake).
  const char* override_path = std::getenv("LD_LIBRARY_PATH");
  if (override_path == nullptr || std::string(override_path).empty()) {
    const std::string generic = real_path("/usr/lib/x86_64-linux-gnu/libblas.so.3");
    ASSERT_FALSE(generic.empty());
    EXPECT_EQ(real_path(r.library), generic) << r.description();
  }
  EXPECT_GE(r.threads, 1);
  EXPECT_EQ(r.adjustable, r.name == "OpenBLAS") << r.description();
  EXPECT_NE(r.description().find(r.name), std::string::npos);
}

TEST(BlasRuntime, ThreadsArePinnedAndRestored) {
  EXPECT_THROW(set_blas_threads(0), InvalidArgument);
  const int before = blas_runtime().threads;
  if (blas_runtime().adjustable) {
    {
      const ScopedBlasThreads pin(2);
      EXPECT_EQ(blas_runtime().threads, 2);
      {
        const ScopedBlasThreads inner(1);
        EXPECT_EQ(blas_runtime().threads, 1);
      }
      EXPECT_EQ(blas_runtime().threads, 2);
    }
    EXPECT_EQ(blas_runtime().threads, before);
  } else {
    // A serial BLAS: one thread is what it runs; asking for more is an error naming the BLAS.
    EXPECT_EQ(set_blas_threads(1), 1);
    try {
      set_blas_threads(2);
      ADD_FAILURE() << "set_blas_threads(2) accepted by " << blas_runtime().description();
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(blas_runtime().name), std::string::npos) << e.what();
    }
    const ScopedBlasThreads pin(1);
    EXPECT_EQ(blas_runtime().threads, 1);
  }
}

}  // namespace
}  // namespace keel
