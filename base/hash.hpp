// 64-bit FNV-1a: the hash keel uses where it needs a stable short name for some bytes (results-
// cache fingerprints, the check that MPI ranks built the same entries, report lock files). Not
// cryptographic.
#pragma once

#include <cstddef>
#include <cstdint>

namespace keel {

/// The FNV-1a offset basis: the hash of no bytes.
inline constexpr std::uint64_t kFnv1aOffset = 0xcbf29ce484222325ULL;

/// The hash h continued over the n bytes at p (start with kFnv1aOffset).
inline std::uint64_t fnv1a(const void* p, std::size_t n, std::uint64_t h = kFnv1aOffset) {
  const auto* c = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 0x100000001b3ULL;
  return h;
}

}  // namespace keel
