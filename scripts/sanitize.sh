#!/usr/bin/env bash
# Hardening run (docs/hardening.md): the whole project built with clang under AddressSanitizer +
# UndefinedBehaviorSanitizer (any report aborts), every ctest test run on that build, then each
# libFuzzer target run for a fixed time on a scratch copy of its committed seed corpus (and the
# case-file target once more on large inputs, up to 1 MB).
# Exits non-zero on any sanitizer report, test failure or fuzzer finding; a finding's input is
# saved under BUILD_DIR/fuzz-findings/ (add it to fuzz/regressions/<target>/ once fixed).
# Usage: scripts/sanitize.sh   (env: KEEL_ASAN_BUILD_DIR, KEEL_JOBS, KEEL_FUZZ_SECONDS per target)
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh
BUILD_DIR=${KEEL_ASAN_BUILD_DIR:-build-asan}
JOBS=${KEEL_JOBS:-$(nproc)}
FUZZ_SECONDS=${KEEL_FUZZ_SECONDS:-30}

source scripts/build-env.sh "$BUILD_DIR"
CC=clang CXX=clang++ cmake -S . -B "$BUILD_DIR" "${KEEL_CMAKE_ARGS[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DKEEL_SANITIZE=address -DKEEL_SANITIZE_PRODUCT=undefined -DKEEL_BUILD_FUZZERS=ON -DKEEL_BUILD_BENCHMARKS=OFF
cmake --build "$BUILD_DIR" -j "$JOBS"

export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/scripts/lsan.supp:print_suppressions=0}
keel_seed_test_costs "$BUILD_DIR" tests/ctest-costs-instrumented.txt
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS"

findings="$BUILD_DIR/fuzz-findings"
mkdir -p "$findings"
# Large case files (up to 1 MB: deep nesting, long arrays) in a run of their own, so that a cost
# that grows faster than the input is a finding: every input must parse within 5 s and 1 GB.
large_seeds=$(mktemp -d)
printf '%.0s[' $(seq 1 5000) > "$large_seeds/deep.json"
printf '%.0s]' $(seq 1 5000) >> "$large_seeds/deep.json"
{
  printf '{"name": "wide", "plant": {"type": "state_space", "A": [['
  printf '%.0s0, ' $(seq 1 50000)
  printf '0]], "B": [[1]], "C": [[1]]}, "interconnection": {"feedback_sign": -1}}'
} > "$large_seeds/wide.json"
for run in case_file fragility case_file_large; do
  target=${run%_large}
  corpus=$(mktemp -d)
  seeds=(fuzz/corpus/$target fuzz/regressions/$target)
  extra=(-timeout=20 -rss_limit_mb=4096)
  if [ "$run" = case_file ]; then
    seeds+=(problems/cases tests/cases/bad)
    extra+=(-dict=fuzz/case_file.dict -max_len=4096)
  elif [ "$run" = case_file_large ]; then
    seeds=("$large_seeds" problems/cases)
    extra=(-timeout=5 -rss_limit_mb=1024 -dict=fuzz/case_file.dict -max_len=1048576)
  fi
  log="$BUILD_DIR/fuzz-$run.log"
  # New inputs go to the scratch directory (the first one); the committed seeds are read only.
  if ! "$BUILD_DIR/fuzz/keel_fuzz_$target" -max_total_time="$FUZZ_SECONDS" -print_final_stats=1 \
      -artifact_prefix="$findings/$run-" "${extra[@]}" \
      "$corpus" "${seeds[@]}" > "$log" 2>&1; then
    tail -n 60 "$log"
    echo "sanitize: fuzz_$run: FINDING (input saved in $findings)"
    exit 1
  fi
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1)
  echo "sanitize: fuzz_$run: ${execs} executions in ${FUZZ_SECONDS} s (${rate}/s), ${cov}, $(ls "$corpus" | wc -l) new corpus inputs, no findings"
  rm -rf "$corpus"
done
rm -rf "$large_seeds"
echo "sanitize: clean (ASan + UBSan tests, fuzzers)"
