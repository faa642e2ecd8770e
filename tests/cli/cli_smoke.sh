#!/usr/bin/env bash
# End-to-end check of the keel command: the default run writes a report; bad input exits 2
# with a one-line error naming the option and writes nothing.
# Usage: cli_smoke.sh KEEL [PART]; PART: core (the default run, analyze, realize, bench, certify),
# quadrotor (simulate, tune, envelope, realize), studies (finite precision, simulate, Nyquist,
# circle, delay), fwl (realize --objective l2, keel fwl), pareto (realize --objective pareto) or
# all (the default); ctest runs the five parts as five tests.
set -euo pipefail
keel=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
part=${2:-all}
# shellcheck source=refused.sh
source "$(dirname "$0")/refused.sh"
case "$part" in core | quadrotor | studies | fwl | pareto | all) ;; *)
  echo "cli_smoke.sh: PART must be core, quadrotor, studies, fwl, pareto or all, got '$part'" >&2
  exit 2
  ;;
esac

if [ "$part" = core ] || [ "$part" = all ]; then

"$keel" --out "$tmp/good" > "$tmp/stdout.txt"
grep -q "closed-loop poles" "$tmp/stdout.txt"
test -s "$tmp/good/uh60/report.md"
test -s "$tmp/good/uh60/report.json"
grep -q '"closed_loop_poles"' "$tmp/good/uh60/report.json"

set +e
"$keel" --out "$tmp/bad" overview bogus 2> "$tmp/stderr.txt"
rc=$?
set -e
test "$rc" -eq 2 || { echo "expected exit 2, got $rc"; exit 1; }
grep -q -- "overview: unknown case 'bogus'" "$tmp/stderr.txt"
test "$(wc -l < "$tmp/stderr.txt")" -eq 1
test ! -e "$tmp/bad"
# --version: version, commit and build type; every subcommand's help names the global options.
"$keel" --version | grep -qE '^keel [0-9]+\.[0-9]+\.[0-9]+ \(commit ([0-9a-f]+|unknown), [A-Za-z]* ?build\)$'
"$keel" analyze --help | grep -q "^Global options (before or after the subcommand): --out DIR"
"$keel" quadrotor tune --help | grep -q "^Global options"
"$keel" analyze uh60 --json --out "$tmp/an" > "$tmp/analyze.json"
grep -q '"real_radius"' "$tmp/analyze.json"
test -s "$tmp/an/analyze-uh60/table.json"
# keel's own report folder is replaced; a file or folder of the user's in its place is kept and
# the run refused (exit 2, one line, before any work).
"$keel" analyze uh60 --out "$tmp/an" > /dev/null
mkdir -p "$tmp/own"
echo precious > "$tmp/own/analyze-uh60"
mkdir -p "$tmp/own/realize-uh60-psi"
echo mine > "$tmp/own/realize-uh60-psi/notes.txt"
for cmd in "analyze uh60" "realize uh60 --objective psi"; do
  set +e
  # shellcheck disable=SC2086
  "$keel" --out "$tmp/own" $cmd > /dev/null 2> "$tmp/own_stderr.txt"
  rc=$?
  set -e
  test "$rc" -eq 2 || { echo "$cmd onto a user's file: expected exit 2, got $rc"; exit 1; }
  test "$(wc -l < "$tmp/own_stderr.txt")" -eq 1
  grep -q "^keel: .*not a report folder keel wrote\|^keel: .*holds notes.txt" "$tmp/own_stderr.txt"
done
test "$(cat "$tmp/own/analyze-uh60")" = precious
test "$(cat "$tmp/own/realize-uh60-psi/notes.txt")" = mine
test "$(ls -A "$tmp/own/realize-uh60-psi")" = notes.txt
set +e
"$keel" --out "$tmp/anbad" analyze uh60 --h -1 2> "$tmp/stderr2.txt"
rc=$?
set -e
test "$rc" -eq 2 || { echo "analyze --h -1: expected exit 2, got $rc"; exit 1; }
grep -q -- "--h" "$tmp/stderr2.txt"
test ! -e "$tmp/anbad"
# realize: a validated realization and its report; bad solver / objective: exit 2, nothing written.
"$keel" realize uh60 --objective psi --solver nlopt:lbfgs --json --out "$tmp/re" > "$tmp/re.json"
grep -q '"best"' "$tmp/re.json"
grep -q '"frequency_response_error"' "$tmp/re.json"
test -s "$tmp/re/realize-uh60-psi/report.md"
for args in "--solver nlopt:nosuch" "--objective psy" "--starts -1"; do
  # shellcheck disable=SC2086
  refused "^keel: ${args%% *}: " "$tmp/rebad" realize uh60 $args
done
# --repetitions reaches every part of a suite: the CAREX/DAREX timings solve each equation that
# many times (5 when not given; fewer only once 0.2 s are spent, far from it here).
"$keel" bench carex --repetitions 2 --quiet --out "$tmp/rep" > /dev/null
grep -q '"solves": 2' "$tmp/rep/bench-carex/timings.json"
! grep -qE '"solves": ([3-9]|[1-9][0-9])' "$tmp/rep/bench-carex/timings.json"
"$keel" bench carex --quiet --out "$tmp/rep5" > /dev/null
grep -q '"solves": 5' "$tmp/rep5/bench-carex/timings.json"
# bench on two solvers and two threads: the report, its data and its plots; an unknown suite
# or --jobs 0: exit 2, one line, nothing written.
uh60=bench-uh60-nlopt-bobyqa+nlopt-lbfgs  # the folder names the solvers kept
"$keel" bench uh60 --solvers nlopt:lbfgs,nlopt:bobyqa --jobs 2 --quiet --out "$tmp/be" \
  > "$tmp/bench.txt"
grep -q "^bench uh60: 18 entries" "$tmp/bench.txt"
for f in report.md results.csv results.json profiles.csv profile_time.png \
  profile_evaluations.png convergence.png; do
  test -s "$tmp/be/$uh60/$f"
done
grep -q "^uh60,min-psi,nlopt:lbfgs,schur-qr,converged,true" "$tmp/be/$uh60/results.csv"
for args in "nowhere" "uh60 --jobs 0" "uh60 --solvers nlopt:nope"; do
  set +e
  # shellcheck disable=SC2086
  "$keel" bench $args --out "$tmp/bebad" 2> "$tmp/stderr10.txt"
  rc=$?
  set -e
  test "$rc" -eq 2 || { echo "bench $args: expected exit 2, got $rc"; exit 1; }
  test "$(wc -l < "$tmp/stderr10.txt")" -eq 1 || { cat "$tmp/stderr10.txt"; exit 1; }
  test ! -e "$tmp/bebad"
done
grep -q "^keel: --solvers: unknown solver 'nlopt:nope'" "$tmp/stderr10.txt"  # the option named
# bench large (small sizes): the scaling table and plot; sparse and dense values agree to 1e-8
# wherever both ran; timings only in timings.json; bad sizes or limits: exit 2, nothing written.
large=bench-large-sizes-40+80-dense-80-nyquist-dense-40  # the folder names the options
"$keel" bench large --sizes 40,80 --dense-limit 80 --nyquist-dense-limit 40 --quiet \
  --out "$tmp/bl" > "$tmp/large.txt"
grep -q "^bench large: 0 entries" "$tmp/large.txt"
grep -q "^## Scaling: sparse and dense paths" "$tmp/bl/$large/report.md"
grep -q "^| heat-80 | 80 |" "$tmp/bl/$large/report.md"
head -c 4 "$tmp/bl/$large/scaling.png" | grep -q PNG
grep -q '"scaling"' "$tmp/bl/$large/results.json"
! grep -q median_time_s "$tmp/bl/$large/results.json"
grep -q median_time_s "$tmp/bl/$large/timings.json"
awk -F, 'NR > 1 { v[$2 "," $4 "," $5] = $6 }
  END {
    pairs = 0
    for (k in v) {
      split(k, a, ",")
      if (a[3] != "dense") continue
      s = v[a[1] "," a[2] ",sparse"]; d = v[k]; pairs++
      r = (s - d) / d; if (r < 0) r = -r
      if (r > 1e-8) { print "sparse/dense differ: " k " " s " " d; exit 1 }
    }
    if (pairs != 6) { print "expected 6 sparse/dense pairs, got " pairs; exit 1 }
  }' "$tmp/bl/$large/scaling.csv"
for args in "large --sizes 3" "uh60 --sizes 100" "large --dense-limit -1" \
  "large --nyquist-dense-limit -1" "reference --dense-limit 10" "reference --sizes 0"; do
  set +e
  # shellcheck disable=SC2086
  "$keel" bench $args --out "$tmp/blbad" 2> "$tmp/stderr11.txt"
  rc=$?
  set -e
  test "$rc" -eq 2 || { echo "bench $args: expected exit 2, got $rc"; exit 1; }
  test "$(wc -l < "$tmp/stderr11.txt")" -eq 1 || { cat "$tmp/stderr11.txt"; exit 1; }
  test ! -e "$tmp/blbad"
done
fi

if [ "$part" = quadrotor ] || [ "$part" = all ]; then
# quadrotor simulate: CSV, PNG plots (gnuplot) and report; bad --t-end: exit 2, nothing written.
"$keel" quadrotor simulate --t-end 4 --json --out "$tmp/q" > "$tmp/q.json"
for f in report.md report.json nonlinear.csv linear.csv attitudes.png rates.png rotors.png; do
  test -s "$tmp/q/quadrotor-simulate/$f"
done
cmp "$tmp/q.json" "$tmp/q/quadrotor-simulate/report.json"  # --json prints the report's JSON
grep -q '"model": "linearized"' "$tmp/q.json"
head -c 4 "$tmp/q/quadrotor-simulate/attitudes.png" | grep -q PNG
set +e
"$keel" quadrotor simulate --t-end -1 --out "$tmp/qbad" 2> "$tmp/stderr4.txt"
rc=$?
set -e
test "$rc" -eq 2 || { echo "quadrotor --t-end -1: expected exit 2, got $rc"; exit 1; }
test ! -e "$tmp/qbad"
# quadrotor tune: report, CSV and JSON; an unknown objective: exit 2, one line, nothing written.
"$keel" quadrotor tune --solvers nlopt:slsqp,nlopt:lbfgs --quiet --out "$tmp/t" > "$tmp/tune.txt"
grep -q "^best: nlopt:slsqp from nominal, improvement x" "$tmp/tune.txt"
for f in report.md runs.csv report.json; do test -s "$tmp/t/quadrotor-tune-psi/$f"; done
grep -q "^nlopt:lbfgs,-,refused" "$tmp/t/quadrotor-tune-psi/runs.csv"
set +e
"$keel" quadrotor tune --objective max --out "$tmp/tbad" 2> "$tmp/stderr5.txt"
rc=$?
set -e
test "$rc" -eq 2 || { echo "quadrotor tune --objective max: expected exit 2, got $rc"; exit 1; }
test "$(wc -l < "$tmp/stderr5.txt")" -eq 1
grep -q "^keel: --objective: unknown 'max', expected psi or rs" "$tmp/stderr5.txt"
test ! -e "$tmp/tbad"
# quadrotor envelope: tables, CSVs and PNGs; quadrotor realize with a bad --starts: exit 2.
# Three grid points per state (the smallest grid; the sweep of 13 took a minute under the
# sanitizers); tests/studies/test_quadrotor_envelope.cpp checks the report's figures.
"$keel" quadrotor envelope --t-end 4 --points 3 --out "$tmp/e" > "$tmp/envelope.txt"
grep -q "| hover LQR |" "$tmp/envelope.txt"
for f in envelope.md envelope.csv comparison.csv envelope.png margins.png; do
  test -s "$tmp/e/quadrotor-envelope/$f"
done
set +e
"$keel" quadrotor realize --starts -1 --out "$tmp/rbad" 2> "$tmp/stderr6.txt"
rc=$?
set -e
test "$rc" -eq 2 || { echo "quadrotor realize --starts -1: expected exit 2, got $rc"; exit 1; }
test "$(wc -l < "$tmp/stderr6.txt")" -eq 1
test ! -e "$tmp/rbad"
fi

if [ "$part" = pareto ] || [ "$part" = all ]; then
# realize --objective pareto: the front, checked in fixed point, with its files (a 3-point
# weight grid: 6 searches); --grid-steps out of range or with another objective: exit 2 naming it.
"$keel" realize uh60 --objective pareto --grid-steps 2 --h 0.01 --json --out "$tmp/pa" \
  > "$tmp/pa.json" 2> /dev/null
grep -q '"weights": \[' "$tmp/pa.json"
test "$(grep -c '"swept": true' "$tmp/pa.json")" -eq 6
for args in "--objective pareto --grid-steps 0" "--objective psi --grid-steps 2"; do
  # shellcheck disable=SC2086
  refused "--grid-steps" "$tmp/pabad2" realize uh60 $args
done
grep -q '"rank_correlations"' "$tmp/pa.json"
grep -q '"min_stable_word_length"' "$tmp/pa.json"
for f in pareto.md pareto.json pareto.csv front.png; do test -s "$tmp/pa/pareto-uh60/$f"; done
fi

if [ "$part" = fwl ] || [ "$part" = all ]; then
# min M_L2 on the sampled loop: a validated realization (l2 without a sample time: exit 2 naming
# --h, nothing written); the unscaled modal form, whose Stein
# equations are refused, has M_L2 null with the reason.
"$keel" realize uh60 --objective l2 --h 0.01 --json --out "$tmp/l2" > "$tmp/l2.json"
grep -q '"l2_sensitivity"' "$tmp/l2.json"
grep -q '"fwl_note"' "$tmp/l2.json"
set +e
"$keel" realize uh60 --objective l2 --out "$tmp/pabad" 2> "$tmp/stderr_pa.txt"
rc=$?
set -e
test "$rc" -eq 2 || { echo "realize --objective l2 without --h: expected exit 2, got $rc"; exit 1; }
grep -q "^keel: --h: " "$tmp/stderr_pa.txt" || { cat "$tmp/stderr_pa.txt"; exit 1; }
test ! -e "$tmp/pabad"
# fwl: the finite-word-length table (--json prints fwl.json); a word length out of 2..32 or a
# bad --h: exit 2, one line naming the option, nothing written.
"$keel" fwl uh60 --json --out "$tmp/fw" > "$tmp/fw.json"
cmp "$tmp/fw.json" "$tmp/fw/fwl-uh60/fwl.json"
grep -q '"structure": "delta state space"' "$tmp/fw.json"
grep -q '"structure": "rho-DFIIt"' "$tmp/fw.json"
grep -q '"l2_sensitivity_reason": "not computed: ' "$tmp/fw.json"
for f in fwl.md fwl.csv; do test -s "$tmp/fw/fwl-uh60/$f"; done
for args in "--word-length 40" "--word-length 1" "--h -1"; do
  set +e
  # shellcheck disable=SC2086
  "$keel" fwl uh60 $args --out "$tmp/fwbad" 2> "$tmp/stderr_fwl.txt"
  rc=$?
  set -e
  test "$rc" -eq 2 || { echo "fwl $args: expected exit 2, got $rc"; exit 1; }
  test "$(wc -l < "$tmp/stderr_fwl.txt")" -eq 1 || { cat "$tmp/stderr_fwl.txt"; exit 1; }
  grep -q -- "${args%% *}" "$tmp/stderr_fwl.txt"
  test ! -e "$tmp/fwbad"
done
fi

if [ "$part" = studies ] || [ "$part" = all ]; then
# finite-precision and simulate: tables and plots; a bad word length: exit 2, nothing written.
"$keel" finite-precision --out "$tmp/fp" > "$tmp/fp.txt"
grep -q "^| balanced" "$tmp/fp.txt"
test -s "$tmp/fp/finite-precision-uh60/report.json"
"$keel" simulate --word-lengths 12 --mantissa-bits 10 --out "$tmp/sim" > /dev/null
for f in responses.md responses.csv chirp.png step.png; do test -s "$tmp/sim/simulate-uh60/$f"; done
set +e
"$keel" simulate --word-lengths 12,x --out "$tmp/simbad" 2> "$tmp/stderr7.txt"
rc=$?
set -e
test "$rc" -eq 2 || { echo "simulate --word-lengths 12,x: expected exit 2, got $rc"; exit 1; }
test "$(wc -l < "$tmp/stderr7.txt")" -eq 1
test ! -e "$tmp/simbad"
# nyquist / circle: encirclement table and plots; an unknown case: exit 2, nothing written.
"$keel" nyquist --t-end 60 --out "$tmp/ny" > "$tmp/ny.txt"
grep -q "closed-loop unstable poles, Nyquist | 0" "$tmp/ny.txt"
test -s "$tmp/ny/stability-uh60/report.md"
set +e
"$keel" circle nowhere --out "$tmp/cbad" 2> "$tmp/stderr8.txt"
rc=$?
set -e
test "$rc" -eq 2 || { echo "circle nowhere: expected exit 2, got $rc"; exit 1; }
test "$(wc -l < "$tmp/stderr8.txt")" -eq 1
test ! -e "$tmp/cbad"
# delay: margins table and plots; a bad delay list: exit 2, nothing written.
"$keel" delay --delays 0,4,9 --out "$tmp/delay" > "$tmp/delay.txt"
grep -q "^| sampled, integer d | 8 samples stable" "$tmp/delay.txt"
for f in report.md report.json step.png radius.png fragility.png; do
  test -s "$tmp/delay/delay-uh60/$f"
done
set +e
"$keel" delay --delays 0,-1 --out "$tmp/dbad" 2> "$tmp/stderr9.txt"
rc=$?
set -e
test "$rc" -eq 2 || { echo "delay --delays 0,-1: expected exit 2, got $rc"; exit 1; }
test "$(wc -l < "$tmp/stderr9.txt")" -eq 1
test ! -e "$tmp/dbad"
fi

if [ "$part" = core ] || [ "$part" = all ]; then
# certify: exact verdicts of every UH-60 form as doubles, a realize report as --realization, and
# a 4-bit implementation (unstable: exit 1, report still written); bad --bits / file: exit 2,
# one line, nothing written.
"$keel" certify uh60 --out "$tmp/ce" > "$tmp/ce.txt"
grep -q "| transfer-function (controllable companion) | stable (exact) |" "$tmp/ce.txt"
test -s "$tmp/ce/certify-uh60/report.json"
"$keel" certify uh60 --realization "$tmp/re/realize-uh60-psi/report.json" --h 0 \
  --out "$tmp/cf" > "$tmp/cf.txt"
grep -q "stable (exact)" "$tmp/cf.txt"
grep -q "Routh-Hurwitz" "$tmp/cf/certify-uh60/report.json"
set +e
"$keel" certify uh60 --bits 4 --out "$tmp/c4" > "$tmp/c4.txt"
rc=$?
set -e
test "$rc" -eq 1 || { echo "certify --bits 4: expected exit 1 (unstable), got $rc"; exit 1; }
grep -q "unstable (exact)" "$tmp/c4.txt"
echo '{"A": [[1, 2], [3]], "B": [[1], [1]], "C": [[1, 0]], "D": [[0]]}' > "$tmp/ragged.json"
for args in "--bits 40" "--bits 12 --h 0" "--realization $tmp/nowhere.json" \
  "--realization $tmp/ragged.json"; do
  set +e
  # shellcheck disable=SC2086
  "$keel" certify uh60 $args --out "$tmp/cebad" 2> "$tmp/stderr11.txt"
  rc=$?
  set -e
  test "$rc" -eq 2 || { echo "certify $args: expected exit 2, got $rc"; exit 1; }
  test "$(wc -l < "$tmp/stderr11.txt")" -eq 1 || { cat "$tmp/stderr11.txt"; exit 1; }
  test ! -e "$tmp/cebad"
done
grep -q "A: row 1 is not an array of 2 numbers" "$tmp/stderr11.txt"
fi
echo "cli smoke ($part): ok"
