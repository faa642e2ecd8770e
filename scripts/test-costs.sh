#!/usr/bin/env bash
# Writes the seconds each test of BUILD_DIR took in its last ctest runs (ctest's own
# Testing/Temporary/CTestCostData.txt, restricted to the tests the build has now, longest first)
# to FILE: tests/ctest-costs.txt for the plain build, tests/ctest-costs-instrumented.txt for the
# sanitizer build. scripts/test.sh and scripts/sanitize.sh give a build folder without its own
# cost data these (keel_seed_test_costs in scripts/build-env.sh), so that the first `ctest -j` of
# a fresh clone starts the longest tests first instead of ending on one of them.
# Usage: scripts/test-costs.sh BUILD_DIR FILE
set -euo pipefail
build=$1
out=$2
names=$(mktemp)
trap 'rm -f "$names"' EXIT
ctest --test-dir "$build" -N | sed -n 's/^ *Test *#[0-9]*: //p' > "$names"
# Tests under 0.5 s are left out: their order does not matter (and some parameterized tests'
# names hold addresses). Sorted on a copy of the cost put first, as names may hold spaces.
awk 'NR == FNR { want[$0] = 1; next }
     /^---/ { exit }
     NF >= 3 && $(NF - 1) ~ /^[0-9]+$/ && $NF >= 0.5 {
       name = substr($0, 1, length($0) - length($(NF - 1)) - length($NF) - 2)
       if (name in want) printf "%.2f\t%s 1 %.2f\n", $NF, name, $NF
     }' "$names" "$build/Testing/Temporary/CTestCostData.txt" |
  sort -t$'\t' -k1,1 -g -r | cut -f2- > "$out"
echo "$(wc -l < "$out") of the $(wc -l < "$names") tests (those of 0.5 s or more) in $out"
