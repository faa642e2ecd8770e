// The BLAS this process runs on, and its thread count. keel links BLAS and LAPACK by their
// generic names (cmake/blas.cmake), so the implementation is chosen when the program starts:
// Debian's alternatives (OpenBLAS when installed, else ATLAS or the reference BLAS) or
// LD_LIBRARY_PATH. OpenBLAS's pthread build runs one thread per core by default; where the caller
// already runs work in parallel (`keel bench --jobs N`, ctest -j) that oversubscribes the cores,
// so such callers pin it to one thread with ScopedBlasThreads; the keel command runs one thread
// unless OPENBLAS_NUM_THREADS is set (docs/benchmarks.md, keel on each BLAS).
#pragma once

#include <string>

namespace keel {

/// What provides the BLAS routines (dgemm_) in this process.
struct BlasRuntime {
  std::string name;         ///< "OpenBLAS", "ATLAS", "reference BLAS" or the library's file name
  std::string version;      ///< OpenBLAS's configuration string (openblas_get_config), else empty
  std::string library;      ///< path of the shared object that defines dgemm_ (empty if unknown)
  int threads = 1;          ///< threads it uses for one call (1 for the serial ATLAS and reference)
  bool adjustable = false;  ///< true when set_blas_threads can change `threads` (OpenBLAS)
  /// One line for reports, e.g. "OpenBLAS 0.3.21 (2 threads)" or "reference BLAS (1 thread)".
  std::string description() const;
};

/// Looks up the loaded BLAS (dlsym/dladdr; cheap, no BLAS call).
BlasRuntime blas_runtime();

/// Sets the number of threads of an adjustable BLAS (OpenBLAS) and returns the previous count.
/// InvalidArgument for threads < 1, or for threads > 1 with a serial BLAS (it cannot use them).
int set_blas_threads(int threads);

/// Pins the BLAS to `threads` threads for the lifetime of the object and restores the previous
/// count afterwards; threads == 0 leaves it as it is. A serial BLAS is left alone (it runs one
/// thread already), so ScopedBlasThreads(1) is valid with every BLAS.
class ScopedBlasThreads {
 public:
  explicit ScopedBlasThreads(int threads);
  ~ScopedBlasThreads();
  ScopedBlasThreads(const ScopedBlasThreads&) = delete;
  ScopedBlasThreads& operator=(const ScopedBlasThreads&) = delete;

 private:
  int previous_ = 0;  // 0: nothing to restore
};

}  // namespace keel
