#!/usr/bin/env bash
# Installs dependencies, builds keel (Release) and runs the keel command on its built-in default
# (the UH-60 pitch-hold case). The report is written to out/uh60/report.md (+ report.json).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh
BUILD_DIR=${KEEL_RELEASE_DIR:-build-release}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DKEEL_BUILD_TESTS=OFF -DKEEL_BUILD_BENCHMARKS=OFF
cmake --build "$BUILD_DIR" -j "$(nproc)" --target keel
"$BUILD_DIR"/cli/keel --out out "$@"
