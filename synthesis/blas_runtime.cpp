#include "synthesis/blas_runtime.hpp"

#include <dlfcn.h>

#include <string>

#include "base/error.hpp"

namespace keel {

namespace {

using OpenBlasSetThreads = void (*)(int);
using OpenBlasGetThreads = int (*)();
using OpenBlasGetConfig = const char* (*)();

template <class F>
F blas_symbol(const char* name) {
  return reinterpret_cast<F>(dlsym(RTLD_DEFAULT, name));
}

}  // namespace

std::string BlasRuntime::description() const {
  std::string d = name;
  if (!version.empty()) d += " " + version;
  return d + " (" + std::to_string(threads) + (threads == 1 ? " thread)" : " threads)");
}

BlasRuntime blas_runtime() {
  BlasRuntime r;
  void* dgemm = dlsym(RTLD_DEFAULT, "dgemm_");
  Dl_info info{};
  if (dgemm != nullptr && dladdr(dgemm, &info) != 0 && info.dli_fname != nullptr) {
    r.library = info.dli_fname;
  }
  if (const auto config = blas_symbol<OpenBlasGetConfig>("openblas_get_config")) {
    r.name = "OpenBLAS";
    // "OpenBLAS 0.3.21 NO_AFFINITY ..." -> "0.3.21"
    std::string c = config();
    if (c.rfind("OpenBLAS ", 0) == 0) c = c.substr(9);
    r.version = c.substr(0, c.find(' '));
    if (const auto get = blas_symbol<OpenBlasGetThreads>("openblas_get_num_threads")) {
      r.threads = get();
    }
    r.adjustable = blas_symbol<OpenBlasSetThreads>("openblas_set_num_threads") != nullptr;
  } else if (dlsym(RTLD_DEFAULT, "ATL_buildinfo") != nullptr ||
             r.library.find("atlas") != std::string::npos) {
    r.name = "ATLAS";
  } else if (r.library.find("/blas/") != std::string::npos) {
    r.name = "reference BLAS";
  } else {
    const std::size_t slash = r.library.rfind('/');
    r.name = r.library.empty() ? "unknown BLAS" : r.library.substr(slash + 1);
  }
  return r;
}

int set_blas_threads(int threads) {
  if (threads < 1) {
    throw InvalidArgument("BLAS threads: " + std::to_string(threads) + ", expected >= 1");
  }
  const BlasRuntime r = blas_runtime();
  if (!r.adjustable) {
    if (threads > 1) {
      throw InvalidArgument("BLAS threads: " + std::to_string(threads) + " requested, but " +
                            r.name + " runs one thread");
    }
    return 1;
  }
  const int previous = r.threads;
  blas_symbol<OpenBlasSetThreads>("openblas_set_num_threads")(threads);
  return previous;
}

ScopedBlasThreads::ScopedBlasThreads(int threads) {
  if (threads == 0 || !blas_runtime().adjustable) return;
  previous_ = set_blas_threads(threads);
}

ScopedBlasThreads::~ScopedBlasThreads() {
  if (previous_ > 0) set_blas_threads(previous_);
}

}  // namespace keel
