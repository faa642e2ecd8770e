#!/usr/bin/env bash
# A solver registered outside keel by one line (tests/toy/keel_toy.cpp: "toy:bobyqa") works
# everywhere a solver name does: in a case file's realize task, `keel realize FILE --solver`,
# and `keel bench FILE`, whose report lists its runs. The plain keel refuses the same case file
# (exit 2, the unknown name on one line): the registration is what makes the name known.
# Usage: toy_solver.sh TOY_KEEL KEEL SOURCE_DIR
set -euo pipefail
toy=$1
keel=$2
src=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The example case with its realize task on the min-Psi objective and the toy solver only (the
# max-r_R runs would add nothing the seam needs and most of the time under the sanitizers).
case_file="$tmp/toy-case.json"
sed -e 's/"name": "example-lead-lag"/"name": "toy-case"/' \
    -e 's/"objectives": \["psi", "rs"\]/"objectives": ["psi"]/' \
    -e 's/"solvers": \["nlopt:slsqp", "nlopt:bobyqa"\]/"solvers": ["toy:bobyqa"]/' \
    "$src/problems/cases/example_lead_lag.json" > "$case_file"
grep -q '"objectives": \["psi"\], "solvers": \["toy:bobyqa"\]' "$case_file"

set +e
"$keel" realize "$case_file" --out "$tmp/plain" 2> "$tmp/plain.txt"
rc=$?
set -e
test "$rc" -eq 2 || { echo "plain keel on the toy case: expected exit 2, got $rc"; exit 1; }
test "$(wc -l < "$tmp/plain.txt")" -eq 1 || { echo "plain keel: stderr is not one line"; exit 1; }
grep -q 'unknown solver "toy:bobyqa"' "$tmp/plain.txt" || { cat "$tmp/plain.txt"; exit 1; }
test ! -e "$tmp/plain" || { echo "plain keel wrote output"; exit 1; }

# Exit 0: at least one run of the task was accepted (keel realize exits 1 when none is).
"$toy" realize "$case_file" --objective psi --solver toy:bobyqa --json --out "$tmp/re" \
  > "$tmp/realize.json" 2> /dev/null
grep -q '"solver": "toy:bobyqa"' "$tmp/realize.json"
if grep '"solver": "' "$tmp/realize.json" | grep -vq 'toy:bobyqa'; then
  echo "realize ran another solver"; exit 1
fi

"$toy" bench "$case_file" --quiet --out "$tmp/be" > "$tmp/bench.txt"
grep -q "^bench toy-case: " "$tmp/bench.txt"
results="$tmp/be/bench-toy-case/results.json"
grep -q '"solver": "toy:bobyqa"' "$results"
if grep '"solver": "' "$results" | grep -vq 'toy:bobyqa'; then
  echo "bench ran another solver"; exit 1
fi
grep -q '"status": "converged"' "$results" || { echo "no converged toy:bobyqa run"; exit 1; }
grep -q "toy:bobyqa" "$tmp/be/bench-toy-case/report.md"
echo "toy_solver: the registered solver ran through realize and bench; plain keel refused it"
