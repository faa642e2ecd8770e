#!/usr/bin/env bash
# Hostile inputs for bounded work (issue 37, "crashes, hangs, unbounded memory or time"): every
# keel invocation runs under `timeout 10` and `ulimit -v 500000` (500 MB; sanitizer builds,
# KEEL_TEST_INSTRUMENTED=1, need a huge address space: no ulimit there and a 120 s timeout).
# Each one is refused (exit 2, one line naming the option, the bound and how to change it,
# nothing written: refused.sh) or finishes (exit 0) with the result the contract gives.
# PART: tend, tend-files (nyquist/circle --t-end down to 1e-320 on the built-in loops, on the
# quadrotor and case files: results, no SIGSEGV), length (simulation length t_end / h refused
# before the work), sweeps (--repetitions, --starts, the sparse cap), pi-1, pi-2 (discrete
# Nyquist of PI loops with an integrator at z = 1 against their characteristic polynomial) or
# all.
set -euo pipefail
real_keel=$1
src=$2
part=${3:-all}
case "$part" in tend | tend-files | length | sweeps | pi-1 | pi-2 | all) ;; *)
  echo "hostile_bounds.sh: PART must be tend, tend-files, length, sweeps, pi-1, pi-2 or all," \
    "got '$part'" >&2
  exit 2
  ;;
esac
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# shellcheck source=refused.sh
source "$(dirname "$0")/refused.sh"
# The capped keel: what refused() and the runs below call.
if [ "${KEEL_TEST_INSTRUMENTED:-0}" = 1 ]; then
  limits="exec timeout 120"
else
  limits="ulimit -v 500000; exec timeout 10"
fi
keel="$tmp/keel-capped"
printf '#!/usr/bin/env bash\n%s %q "$@"\n' "$limits" "$real_keel" > "$keel"
chmod +x "$keel"
count=0
# finishes OUT ARGS...: `keel ARGS --out OUT` exits 0 within the caps; stdout in $tmp/run.out.
finishes() {
  local out=$1
  shift
  set +e
  "$keel" "$@" --out "$out" > "$tmp/run.out" 2> "$tmp/run.err"
  local rc=$?
  set -e
  count=$((count + 1))
  test "$rc" -eq 0 || { echo "keel $*: expected exit 0, got $rc: $(cat "$tmp/run.err")"; exit 1; }
}
refuse() {
  count=$((count + 1))
  refused "$@"
}
# A discrete loop at h = 1e-6 s (inside the documented range of sample_time), stable: plant
# 1e-6 / (z - 0.999999), PI controller 1 + 1e-6 / (z - 1) in negative feedback.
cat > "$tmp/fast.json" << 'EOF'
{"name": "fast", "sample_time": 1e-6,
 "plant": {"type": "state_space", "sample_time": 1e-6, "A": [[0.999999]], "B": [[1]], "C": [[1e-6]]},
 "controller": {"type": "state_space", "sample_time": 1e-6, "A": [[1]], "B": [[1]], "C": [[1e-6]], "D": [[1]]},
 "interconnection": {"feedback_sign": -1}}
EOF
example="$src/problems/cases/example_lead_lag.json"
mimo="$src/problems/cases/discrete_mimo.json"

if [ "$part" = tend ] || [ "$part" = all ]; then
  # Before: SIGSEGV for every --t-end from 1e-14 down to 1e-320 (odeint's integrate_times
  # compared the output times with an absolute epsilon). Now the simulations run in t / t_end:
  # each reports its t_end, and a run that short leaves the state where it started.
  for t in 1e-14 1e-100 1e-320; do
    finishes "$tmp/ny-$t" nyquist uh60 --t-end "$t" --h 0 --json
    python3 - "$tmp/run.out" "$t" << 'EOF'
import json, sys
a = json.load(open(sys.argv[1]))
t_end = float(sys.argv[2])
sims = [s for loop in a["loops"] for s in loop["simulations"]]
assert sims, "no simulation"
for s in sims:
    assert s["t_end"] == t_end, (s["t_end"], t_end)
    assert not s["diverged"] and abs(s["final_ratio"] - 1.0) < 1e-9, s
EOF
  done
  # Outside (0, 1e5] s: refused, naming --t-end.
  for t in 0 -1 nan inf 1e6; do
    refuse "^keel: --t-end" "$tmp/bad-t-$t" nyquist uh60 --t-end "$t"
  done
  refuse "^keel: --t-end" "$tmp/bad-ct" circle uh60 --t-end -1e-320
fi

if [ "$part" = tend-files ] || [ "$part" = all ]; then
  finishes "$tmp/ci-14" circle uh60 --t-end 1e-14 --h 0
  finishes "$tmp/ci-320" circle quadrotor --t-end 1e-320 --h 0
  finishes "$tmp/nq-14" nyquist quadrotor --t-end 1e-14 --h 0
  finishes "$tmp/nf-14" nyquist "$example" --t-end 1e-14 --h 0
  finishes "$tmp/cm-14" circle "$mimo" --t-end 1e-14
fi

if [ "$part" = length ] || [ "$part" = all ]; then
  # Simulation length steps = t_end / h refused before the work (each took GBs or minutes, or
  # every fwl cell said std::bad_alloc), with the count, the bound and the option to change.
  bound="above the bound of 500000 points per run"
  for h in 1e-5 1e-6 1e-12 1e-300; do
    refuse "samples \(duration / h\), $bound; use a sample time \(--h, or the case file's sample_time\) of at least" \
      "$tmp/sim-$h" simulate uh60 --h "$h"
  done
  refuse "^keel: the open-loop chirp of 10 s at h = 1e-06 s is 10000001 samples" "$tmp/sim-f" simulate "$tmp/fast.json"
  refuse "^keel: the open-loop chirp of 10 s at h = 1e-06 s is 10000001 samples" "$tmp/sim-e" simulate "$example" --h 1e-6
  for h in 1e-12 1e-6; do
    refuse "$bound; use a sample time \(--h" "$tmp/fwl-$h" fwl uh60 --h "$h"
  done
  refuse "$bound" "$tmp/fwl-f" fwl "$tmp/fast.json"
  for h in 1e-6 1e-9; do
    refuse "^keel: the step run of 20 s at h = 1e-0${h#1e-} s is [0-9]+ samples" "$tmp/delay-$h" delay uh60 --h "$h"
  done
  refuse "^keel: the step run of 20 s at h = 1e-06 s is 20000001 samples" "$tmp/delay-f" delay "$tmp/fast.json"
  # nyquist / circle: the simulations of the sampled loop, 600 s by default.
  refuse "^keel: --t-end: the simulation of 600 s at h = 1e-09 s is 600000000001 samples.*give --t-end of at most 0.000499 s" \
    "$tmp/ny-h9" nyquist uh60 --h 1e-9
  refuse "^keel: --t-end: .*$bound; give --t-end of at most 0.499 s" "$tmp/ny-h6" nyquist uh60 --h 1e-6
  refuse "^keel: --t-end: .*$bound" "$tmp/ci-h9" circle uh60 --h 1e-9
  refuse "^keel: --t-end: .*$bound" "$tmp/ny-q8" nyquist quadrotor --h 1e-8
  refuse "^keel: --t-end: .*$bound" "$tmp/ny-f" nyquist "$tmp/fast.json"
  refuse "^keel: --t-end: .*$bound" "$tmp/ci-f" circle "$tmp/fast.json"
  # --t-end 1e5 at h = 0.01 s took 55 s; now refused with the longest that fits.
  refuse "^keel: --t-end: the simulation of 1e\+05 s at h = 0.01 s is 10000001 samples.*at most 4.99e\+03 s" \
    "$tmp/ny-long" nyquist uh60 --t-end 1e5
  # Within the bound the same loops finish: h = 1e-9 s with a 1e-4 s simulation, and the
  # discrete file with a 0.4 s one (4e5 steps).
  finishes "$tmp/ny-ok" nyquist uh60 --h 1e-9 --t-end 1e-4
  finishes "$tmp/ny-fok" nyquist "$tmp/fast.json" --t-end 0.4 --json
  grep -q '"loop": "discrete"' "$tmp/run.out"
fi

if [ "$part" = sweeps ] || [ "$part" = all ]; then
  for r in 2000000000 1001 0 -1; do
    refuse "^keel: --repetitions: $r, expected 1 to 1000$" "$tmp/rep-$r" bench default --repetitions "$r"
  done
  refuse "^keel: --repetitions: 2000000000, expected 1 to 1000$" "$tmp/rep-riccati" bench riccati --repetitions 2000000000
  refuse "^keel: --starts: 10000000, expected 0 to 100000 random starts$" "$tmp/st-r" realize uh60 --starts 10000000
  refuse "^keel: --starts: 10000000, expected 0 to 100000 random starts$" "$tmp/st-t" quadrotor tune --starts 10000000
  refuse "^keel: --grid-steps: 1000000, expected 1..20$" "$tmp/gs" realize uh60 --objective pareto --grid-steps 1000000
  # keel quadrotor simulate: at least one output step (0.01 s), at most 1e4 s; below 0.01 s it
  # said "QuadrotorSimulationOptions: need t_end > 0 ...".
  for t in 1e-300:1e-300 0.001:0.001 1e9:1e\\+09; do
    refuse "^keel: --t-end: ${t#*:} s, expected 0.01 <= t_end <= 1e4$" "$tmp/qs" quadrotor simulate --t-end "${t%%:*}"
  done
  # The sparse cap (10^6 states by default; the 10^7-state file announced 4.7 GB and 90 s and
  # had no result after 300 s): refused up front with the size, the cap, the measured costs and
  # how to raise it; here with the cap lowered below the 1000-state chain.
  chain="$src/problems/cases/chain-1000.json"
  for cmd in analyze realize; do
    count=$((count + 1))
    KEEL_MAX_SPARSE_STATES=999 refused "^keel: .*chain-1000.json: plant.states: 1000 states, above the cap of 999 states of a sparse plant .*; KEEL_MAX_SPARSE_STATES=N raises the cap$" \
      "$tmp/cap-$cmd" "$cmd" "$chain"
  done
  # A 2 * 10^6-state plant followed by 110 MB of entries: refused when the parser reads
  # plant.states, before the entries are built in memory (after the whole parse it took 10.8 s
  # and 1.8 GB); the 500 MB cap of `refused` would not hold the document.
  python3 -c '
import sys
with open(sys.argv[1], "w") as f:
    f.write("{\"name\": \"big\", \"plant\": {\"type\": \"sparse_state_space\", \"states\": 2000000, \"inputs\": 1, \"outputs\": 1, \"A\": [")
    f.write("[1, 2, 0.5], " * 9000000)
    f.write("[0, 0, -1]]}}")' "$tmp/big.json"
  count=$((count + 1))
  refused "^keel: .*big.json: plant.states: 2000000 states, above the cap of 1000000 states" \
    "$tmp/cap-big" analyze "$tmp/big.json"
  rm -f "$tmp/big.json"
  for v in abc 0 -5 1e3; do
    count=$((count + 1))
    KEEL_MAX_SPARSE_STATES=$v refused "^keel: KEEL_MAX_SPARSE_STATES: '$v', expected a whole number of states >= 1$" \
      "$tmp/capv" analyze "$chain"
  done
fi

if [ "$part" = pi-1 ] || [ "$part" = pi-2 ] || [ "$part" = all ]; then
  # Discrete PI loops (integrator at z = 1): plant b / (z - p) (or with a pole at z = 1 too),
  # controller kp + ki / (z - 1), negative feedback. Before: exit 1 "s = (1, 0) is numerically a
  # pole". The characteristic polynomial (z - 1)(z - p) + b (kp (z - 1) + ki) = z^2 + a1 z + a0
  # is stable iff (Jury) |a0| < 1 and 1 +- a1 + a0 > 0; the unstable ones have 2 roots outside.
  pi_case() {  # NAME H PLANT_NUM PLANT_DEN CONTROLLER_NUM
    cat > "$tmp/$1.json" << EOF
{"name": "$1", "sample_time": $2,
 "plant": {"type": "transfer_function", "num": $3, "den": $4, "sample_time": $2},
 "controller": {"type": "transfer_function", "num": $5, "den": [1, -1], "sample_time": $2},
 "interconnection": {"feedback_sign": -1}}
EOF
  }
  # b = 0.01, p = 0.99, kp = 2, ki = 0.1: z^2 - 1.97 z + 0.971 (1 + a1 + a0 = 0.001): stable.
  pi_case pi-a 0.01 '[0.01]' '[1, -0.99]' '[2, -1.9]'
  # b = 0.001, p = 0.999, kp = 2, ki = 0.01: z^2 - 1.997 z + 0.99701: stable.
  pi_case pi-b 0.001 '[0.001]' '[1, -0.999]' '[2, -1.99]'
  # b = 0.1, p = 0.9, kp = 1, ki = 3: z^2 - 1.8 z + 1.1 (|a0| > 1): 2 roots outside.
  pi_case pi-c 0.1 '[0.1]' '[1, -0.9]' '[1, 2]'
  # Plant (z + 0.5) / ((z - 1)(z - 0.5)) (a second pole at z = 1), controller (0.3 z - 0.2) /
  # (z - 1): (z - 1)^2 (z - 0.5) + (z + 0.5)(0.3 z - 0.2) = z^3 - 2.2 z^2 + 1.95 z - 0.6. Jury
  # for z^3 + a2 z^2 + a1 z + a0: P(1) = 0.15 > 0, -P(-1) = 5.75 > 0, |a0| = 0.6 < 1,
  # |a0^2 - 1| = 0.64 > |a0 a2 - a1| = 0.63: stable.
  pi_case pi-d 0.1 '[1, 0.5]' '[1, -1.5, 0.5]' '[0.3, -0.2]'
  loops="pi-a:0 pi-b:0 pi-c:2 pi-d:0"
  if [ "$part" = pi-1 ]; then loops="pi-a:0 pi-c:2"; fi
  if [ "$part" = pi-2 ]; then loops="pi-b:0 pi-d:0"; fi
  for f in $loops; do
    name=${f%%:*}
    want=${f##*:}
    for cmd in nyquist circle; do
      finishes "$tmp/o-$name-$cmd" "$cmd" "$tmp/$name.json" --t-end 5 --json
      python3 - "$tmp/run.out" "$want" << 'EOF'
import json, sys
a = json.load(open(sys.argv[1]))
(loop,) = a["loops"]
assert loop["loop"] == "discrete" and loop["open_loop_boundary"] >= 1, loop
assert loop["reliable"], loop
# The Nyquist count is the Jury test's, and the closed-loop eigenvalues say the same.
assert loop["closed_loop_unstable_nyquist"] == loop["closed_loop_unstable_eigenvalues"], loop
assert loop["closed_loop_unstable_nyquist"] == int(sys.argv[2]), loop
EOF
    done
  done
fi
echo "hostile_bounds.sh $part: $count keel invocations, all as expected"
