#!/usr/bin/env bash
# The build without the optional solver backends (docs/add-a-solver.md, "Builds without a
# backend"): keel_solvers and its tests configured with -DKEEL_WITH_IPOPT=OFF
# -DKEEL_WITH_NLOPT=OFF -DKEEL_WITH_CERES=OFF, built and run. solver_names() must then be empty
# and every test that needs a solver must skip, not fail. Called by .ci/run after scripts/test.sh
# (the units other than registry.cpp and the solver tests come from the compiler cache).
# Usage: scripts/check-backends.sh   (env: KEEL_NOBACKENDS_BUILD_DIR, KEEL_JOBS)
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh
BUILD_DIR=${KEEL_NOBACKENDS_BUILD_DIR:-build-nobackends}
JOBS=${KEEL_JOBS:-$(nproc)}

source scripts/build-env.sh "$BUILD_DIR"
cmake -S . -B "$BUILD_DIR" "${KEEL_CMAKE_ARGS[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DKEEL_WITH_IPOPT=OFF -DKEEL_WITH_NLOPT=OFF -DKEEL_WITH_CERES=OFF -DKEEL_BUILD_BENCHMARKS=OFF \
  -DCMAKE_POSITION_INDEPENDENT_CODE=ON  # as scripts/test.sh's build (the Python module needs it)
cmake --build "$BUILD_DIR" -j "$JOBS" --target keel_solvers_tests
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" -R '^(solvers|WalkthroughBackend)'
