#!/usr/bin/env bash
# keel as a package: installs the build of scripts/test.sh (cmake --install) into a scratch
# prefix, then configures, builds and runs examples/consumer, a separate CMake project that finds
# it with find_package(keel). Called by .ci/run after scripts/test.sh.
# Usage: scripts/check-install.sh   (env: KEEL_BUILD_DIR, the build folder to install; default build)
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${KEEL_BUILD_DIR:-build}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
cmake --install "$BUILD_DIR" --prefix "$scratch/prefix" > "$scratch/install.log"
test -f "$scratch/prefix/lib/cmake/keel/keelConfig.cmake"
test -f "$scratch/prefix/include/keel/studies/realize.hpp"

source scripts/build-env.sh "$scratch/consumer"
cmake -S examples/consumer -B "$scratch/consumer" "${KEEL_CMAKE_ARGS[@]}" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_PREFIX_PATH="$scratch/prefix" > "$scratch/configure.log"
cmake --build "$scratch/consumer"
"$scratch/consumer/uh60_search" | tail -1
