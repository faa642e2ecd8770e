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

# A problem kind registered outside keel by one file (tests/toy/toy_kind.cpp: the task
# "toy_quadratic", min ||x - target||^2 over one variable per plant state) runs through a case
# file and `keel bench`: every record converges to the closed-form optimum x = target, value 0.
# The parser checks the kind's keys and the kind's own rule (one target entry per plant state)
# with the case file's one-line errors; the plain keel does not know the task.
kind_case="$tmp/toy-kind.json"
cat > "$kind_case" << 'EOF_CASE'
{"name": "toy-kind", "plant": {"type": "state_space", "A": [[-1, 0], [0, -2]], "B": [[1], [1]],
 "C": [[1, 1]]},
 "run": [{"task": "toy_quadratic", "target": [1.5, -2], "solvers": ["nlopt:lbfgs", "toy:bobyqa"]}]}
EOF_CASE
"$toy" bench "$kind_case" --quiet --out "$tmp/kind" > "$tmp/kind.txt"
grep -q "^bench toy-kind: 4 entries, 4 converged and validated" "$tmp/kind.txt" ||
  { cat "$tmp/kind.txt"; exit 1; }
/usr/bin/python3 - "$tmp/kind/bench-toy-kind/results.json" << 'EOF_PY'
import json, sys
r = json.load(open(sys.argv[1]))
recs = r["records"]
assert len(recs) == 4, len(recs)
assert {x["solver"] for x in recs} == {"nlopt:lbfgs", "toy:bobyqa"}
assert {x["start"] for x in recs} == {"origin", "ones"}
for x in recs:
    assert x["problem"] == "toy-quadratic" and x["status"] == "converged" and x["accepted"], x
    assert x["objective"] < 1e-10, x["objective"]          # the optimum value is 0
    start = {"origin": 1.5**2 + 2**2, "ones": 0.5**2 + 3**2}[x["start"]]
    assert abs(x["objective_start"] - start) < 1e-12, x     # f at the start, by hand
    assert x["psi_total"] is None and x["real_radius"] is None
assert r["cases"][0]["controller"] == "none" and "bounds" not in r["cases"][0]
EOF_PY
grep -q "^### toy-quadratic$" "$tmp/kind/bench-toy-kind/report.md"
grep -q "plant order 2, no controller" "$tmp/kind/bench-toy-kind/report.md"
kind_refused() {  # kind_refused KEEL FILE PATTERN
  set +e
  "$1" bench "$2" --out "$tmp/refused" > /dev/null 2> "$tmp/refused.txt"
  local rc=$?
  set -e
  test "$rc" -eq 2 || { echo "bench $2: expected exit 2, got $rc"; exit 1; }
  test "$(wc -l < "$tmp/refused.txt")" -eq 1 || { cat "$tmp/refused.txt"; exit 1; }
  grep -q -- "$3" "$tmp/refused.txt" || { cat "$tmp/refused.txt"; exit 1; }
  test ! -e "$tmp/refused" || { echo "bench $2 wrote output"; exit 1; }
}
kind_refused "$keel" "$kind_case" 'run\[0\].task: unknown task "toy_quadratic" (expected one of: analyze, realize, lqr_tuning)'
sed 's/"target": \[1.5, -2\]/"target": [1.5]/' "$kind_case" > "$tmp/short.json"
kind_refused "$toy" "$tmp/short.json" 'short.json: run\[0\].target: expected an array of 2 numbers (one per plant state)'
sed 's/"target"/"goal"/' "$kind_case" > "$tmp/key.json"
kind_refused "$toy" "$tmp/key.json" 'key.json: run\[0\].goal: unknown key (expected one of: task, target, solvers)'
sed 's/"nlopt:lbfgs", //' "$kind_case" | sed 's/toy:bobyqa/nlopt:nope/' > "$tmp/solver.json"
kind_refused "$toy" "$tmp/solver.json" 'solver.json: run\[0\].solvers\[0\]: unknown solver "nlopt:nope"'
echo "toy_solver: the registered solver ran through realize and bench; plain keel refused it;" \
  "the registered problem kind ran through a case file and bench to its optimum"
