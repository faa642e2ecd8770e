#!/usr/bin/env bash
# Installs dependencies, configures (with the MPI bench, KEEL_WITH_MPI; later args override it;
# Ninja, clang and ccache as scripts/build-env.sh says), builds and runs every test with ctest.
# Exits non-zero on any failure. Usage: scripts/test.sh [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh
BUILD_DIR=${KEEL_BUILD_DIR:-build}
JOBS=${KEEL_JOBS:-$(nproc)}
source scripts/build-env.sh "$BUILD_DIR"
cmake -S . -B "$BUILD_DIR" "${KEEL_CMAKE_ARGS[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DKEEL_WITH_MPI=ON "$@"
cmake --build "$BUILD_DIR" -j "$JOBS"
keel_seed_test_costs "$BUILD_DIR" tests/ctest-costs.txt
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS"
