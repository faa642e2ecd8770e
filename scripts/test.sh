#!/usr/bin/env bash
# Installs dependencies, configures (with the MPI bench, KEEL_WITH_MPI, and the Python module,
# KEEL_WITH_PYTHON; later args override them; Ninja, clang and ccache as scripts/build-env.sh
# says), builds, runs every test with ctest, then the Python module's tests with pytest
# (python/tests, docs/python.md). Exits non-zero on any failure.
# Usage: scripts/test.sh [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh
BUILD_DIR=${KEEL_BUILD_DIR:-build}
JOBS=${KEEL_JOBS:-$(nproc)}
source scripts/build-env.sh "$BUILD_DIR"
cmake -S . -B "$BUILD_DIR" "${KEEL_CMAKE_ARGS[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DKEEL_WITH_MPI=ON -DKEEL_WITH_PYTHON=ON "$@"
cmake --build "$BUILD_DIR" -j "$JOBS"
keel_seed_test_costs "$BUILD_DIR" tests/ctest-costs.txt
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS"
if grep -q '^KEEL_WITH_PYTHON:BOOL=ON' "$BUILD_DIR/CMakeCache.txt"; then
  build_abs=$(cd "$BUILD_DIR" && pwd)
  python=$(sed -n 's/^KEEL_PYTHON:FILEPATH=//p' "$BUILD_DIR/CMakeCache.txt")
  PYTHONPATH="$build_abs/python" KEEL_BINARY="$build_abs/cli/keel" PYTHONDONTWRITEBYTECODE=1 \
    "$python" -m pytest -q -p no:cacheprovider python/tests
fi
