#!/usr/bin/env bash
# Case files through the keel command: every malformed file in tests/cases/bad gives,
# for `keel analyze FILE`, `keel realize FILE`, `keel bench FILE` and `keel certify FILE`, exit code 2, exactly one line on stderr that
# contains the expected JSON path and message (tests/cases/bad/expected.txt), and no output
# folder (sanitizer builds, KEEL_TEST_INSTRUMENTED=1: each file through one of the four commands
# in turn); the example case file runs end to end.
set -euo pipefail
keel=$1
src=$2
part=${3:-all}  # malformed (the bad files; malformed-1 / malformed-2 the odd / even ones, two
# ctest tests of half the time each), good (the example and sparse files), studies
# (finite-precision, simulate, nyquist and circle on a continuous and a discrete file), delay (the
# same for keel delay), limits (costs,
# concurrent runs, failed writes) or all
case "$part" in malformed | malformed-1 | malformed-2 | good | studies | delay | limits | all) ;; *)
  echo "case_files.sh: PART must be malformed, malformed-1, malformed-2, good, studies, delay," \
    "limits or all, got '$part'" >&2
  exit 2
  ;;
esac
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# shellcheck source=refused.sh
source "$(dirname "$0")/refused.sh"
if [ "$part" = malformed ] || [ "$part" = malformed-1 ] || [ "$part" = malformed-2 ] ||
  [ "$part" = all ]; then
bad="$src/tests/cases/bad"
count=0
index=0
while IFS=$'\t' read -r file field message when; do
  case "$file" in '#'* | '') continue ;; esac
  index=$((index + 1))
  if [ "$part" = malformed-1 ] && [ $((index % 2)) -eq 0 ]; then continue; fi
  if [ "$part" = malformed-2 ] && [ $((index % 2)) -eq 1 ]; then continue; fi
  commands="analyze realize bench certify"
  if [ "${KEEL_TEST_INSTRUMENTED:-0}" = 1 ]; then
    # Sanitizer builds: each file through one of the four commands in turn (each command still
    # refuses a quarter of the files; the case-file fuzzer parses every one of them as a seed),
    # as a sanitized keel takes 0.1 s to start and exit.
    every=(analyze realize bench certify)
    commands=${every[count % 4]}
  fi
  if [ "$when" = run ]; then
    # The file parses; only the commands that run its tasks refuse it. The others study the loop:
    # analyze reports it (exit 0), certify says whether it is stable (exit 0, or 1 when not).
    commands="realize bench"
    set +e
    "$keel" analyze "$bad/$file" --out "$tmp/run-$count" > "$tmp/stdout.txt" 2> "$tmp/stderr.txt"
    rc_analyze=$?
    "$keel" certify "$bad/$file" --out "$tmp/run-$count" > /dev/null 2>> "$tmp/stderr.txt"
    rc_certify=$?
    set -e
    test "$rc_analyze" -eq 0 || { echo "analyze $file: exit $rc_analyze"; cat "$tmp/stderr.txt"; exit 1; }
    test "$rc_certify" -le 1 || { echo "certify $file: exit $rc_certify"; cat "$tmp/stderr.txt"; exit 1; }
    grep -q "^# keel analyze bad$" "$tmp/stdout.txt"
  fi
  for cmd in $commands; do
    out="$tmp/out-$count-$cmd"
    set +e
    "$keel" "$cmd" "$bad/$file" --out "$out" > "$tmp/stdout.txt" 2> "$tmp/stderr.txt"
    rc=$?
    set -e
    test "$rc" -eq 2 || { echo "$cmd $file: expected exit 2, got $rc"; cat "$tmp/stderr.txt"; exit 1; }
    test "$(wc -l < "$tmp/stderr.txt")" -eq 1 || { echo "$cmd $file: stderr is not one line"; exit 1; }
    grep -qF -- "$file: $field: " "$tmp/stderr.txt" ||
      { echo "$cmd $file: no '$field' in: $(cat "$tmp/stderr.txt")"; exit 1; }
    grep -qF -- "$message" "$tmp/stderr.txt" ||
      { echo "$cmd $file: no '$message' in: $(cat "$tmp/stderr.txt")"; exit 1; }
    test ! -e "$out" || { echo "$cmd $file: wrote $out"; exit 1; }
    test ! -s "$tmp/stdout.txt" || { echo "$cmd $file: printed to stdout"; exit 1; }
  done
  count=$((count + 1))
done < "$bad/expected.txt"
case "$part" in malformed-*) least=12 ;; *) least=25 ;; esac
test "$count" -ge "$least" || { echo "only $count malformed files"; exit 1; }

# Options that do not apply to the input are errors naming the option (exit 2, one line, nothing
# written), not ignored: analyze --h other than a discrete case file's sample time or with a sparse
# plant, realize --h and --starts with a case file, --solvers that select no entry or
# name none, --solvers on a suite without solvers, --starts out of range, --seed on an unseeded
# suite or a case file, certify --h other than a discrete case file's sample time.
example="$src/problems/cases/example_lead_lag.json"
cat > "$tmp/discrete.json" << 'EOF_CASE'
{"name": "discrete", "plant": {"type": "state_space", "A": [[0.5, 0.1], [0, 0.8]], "B": [[0], [1]],
 "C": [[1, 0]]}, "controller": {"type": "state_space", "A": [[0.2]], "B": [[1]], "C": [[0.1]],
 "D": [[0]]}, "interconnection": {"feedback_sign": -1}, "sample_time": 0.1,
 "run": [{"task": "analyze"}]}
EOF_CASE
n=0
while IFS='|' read -r option args; do
  # shellcheck disable=SC2086
  refused "^keel: $option: " "$tmp/option-$n" $args
  n=$((n + 1))
done << EOF_OPTIONS
--h|analyze $example --h -1
--h|analyze $tmp/discrete.json --h 0.2
--h|analyze $src/problems/cases/chain-1000.json --h 0.01
--starts|realize $example --starts 3
--h|realize $example --h 0.1
--solvers|bench $example --solvers ipopt
--solvers|bench $example --solvers ,
--solvers|bench carex --solvers ipopt
--starts|realize uh60 --starts 100000000
--seed|bench uh60 --seed 3
--seed|bench $example --seed 3
--h|certify $tmp/discrete.json --h 0.2
EOF_OPTIONS
test "$n" -eq 12

# The same cause, the same one-line error and exit code in every subcommand: an --out that cannot
# hold a report (under a regular file), an unknown option; a loop of symbolic links says so; an
# upper-case FILE.JSON is a case file, not a built-in name.
echo file > "$tmp/plain"
for args in "analyze uh60" "realize uh60" "bench carex" "certify uh60" "analyze $example"; do
  # shellcheck disable=SC2086
  refused "^keel: .*cannot write a report there \(Not a directory\); choose another --out" \
    "$tmp/plain/out" $args
done
for args in "analyze --bogus" "bench --jobs" "realize uh60 --objective"; do
  set +e
  # shellcheck disable=SC2086
  "$keel" $args > /dev/null 2> "$tmp/stderr.txt"
  rc=$?
  set -e
  test "$rc" -eq 2 || { echo "$args: expected exit 2, got $rc"; exit 1; }
  test "$(wc -l < "$tmp/stderr.txt")" -eq 1 || { echo "$args: not one line"; exit 1; }
  grep -q "^keel: .*(keel --help, or keel SUBCOMMAND --help)$" "$tmp/stderr.txt"
done
ln -s "$tmp/loop-b.json" "$tmp/loop-a.json"
ln -s "$tmp/loop-a.json" "$tmp/loop-b.json"
refused "loop-a.json: Too many levels of symbolic links" "$tmp/loop-out" analyze "$tmp/loop-a.json"
cp "$example" "$tmp/UPPER.JSON"
(cd "$tmp" && "$keel" analyze UPPER.JSON --out "$tmp/upper" > /dev/null)
test -s "$tmp/upper/analyze-example-lead-lag/table.json"
fi

if [ "$part" = good ] || [ "$part" = all ]; then

example="$src/problems/cases/example_lead_lag.json"
"$keel" certify "$example" --out "$tmp/good" > "$tmp/certify.txt"
grep -q "^| given | stable (exact) |" "$tmp/certify.txt"
"$keel" analyze "$example" --out "$tmp/good" > "$tmp/analyze.txt"
grep -q "^| normalized modal |" "$tmp/analyze.txt"
test -s "$tmp/good/analyze-example-lead-lag/table.json"
# The continuous file is analyzed as given and sampled at --h (default 0.01 s).
grep -q "^## Continuous loop$" "$tmp/analyze.txt"
grep -q "^## Discrete loop, h = 0.01 s (plant zoh, controller tustin)$" "$tmp/analyze.txt"
"$keel" analyze "$example" --h 0.05 --json --out "$tmp/h05" > "$tmp/analyze-h05.json"
grep -q '"sample_time": 0.05' "$tmp/analyze-h05.json"
# A built-in case is its case file: `keel analyze uh60` (the compiled-in copy) prints and writes
# exactly what `keel analyze problems/cases/uh60.json` does, as Markdown and as JSON, for both
# plants and at another --h.
for args in "uh60|problems/cases/uh60.json" "uh60-deg|problems/cases/uh60-deg.json" \
            "uh60 --h 0.02|problems/cases/uh60.json --h 0.02"; do
  builtin=${args%%|*}
  file=${args#*|}
  for json in "" --json; do
    # shellcheck disable=SC2086
    (cd "$src" && "$keel" analyze $builtin $json --out "$tmp/b1" > "$tmp/b1.txt")
    # shellcheck disable=SC2086
    (cd "$src" && "$keel" analyze $file $json --out "$tmp/b2" > "$tmp/b2.txt")
    sed -i "s|$tmp/b[12]/|OUT/|" "$tmp/b1.txt" "$tmp/b2.txt"
    cmp "$tmp/b1.txt" "$tmp/b2.txt" || { echo "analyze $builtin $json differs from $file"; exit 1; }
    name=$(ls "$tmp/b1")
    for f in report.md table.json; do
      cmp "$tmp/b1/$name/$f" "$tmp/b2/$name/$f" || { echo "analyze $builtin: $f differs"; exit 1; }
    done
  done
  rm -rf "$tmp/b1" "$tmp/b2"
done
# The file's published figures are printed beside keel's.
"$keel" analyze uh60 --out "$tmp/b3" > "$tmp/b3.txt"
grep -q "^| transfer-function form | 1.601e+10 | 0.001 |$" "$tmp/b3.txt"
"$keel" realize "$example" --objective psi --solver nlopt:slsqp --out "$tmp/good" \
  > "$tmp/realize.txt" 2> /dev/null
# The case asks for objectives psi and rs with solvers nlopt:slsqp and nlopt:bobyqa; with
# --objective and --solver every realize task becomes the same run: it runs once.
test "$(grep -c "psi with nlopt:slsqp: Psi_total" "$tmp/realize.txt")" -eq 1
test -s "$tmp/good/realize-example-lead-lag-psi-nlopt-slsqp/report.json"
# One solver of the two the case names (the other, nlopt:bobyqa, spends 3.7 s on max-r_s).
"$keel" bench "$example" --solvers nlopt:slsqp --quiet --out "$tmp/good" > "$tmp/bench.txt"
grep -q "^bench example-lead-lag: " "$tmp/bench.txt"
test -s "$tmp/good/bench-example-lead-lag-nlopt-slsqp/report.md"  # the folder names it
# A sparse_state_space plant (problems/cases/chain-1000.json): analyze and realize run the
# sparse path; certify refuses a loop of that size in one line, writing nothing.
sparse="$src/problems/cases/chain-1000.json"
"$keel" analyze "$sparse" --out "$tmp/sp" > "$tmp/sp-analyze.txt"
grep -q "Psi_total is a PARTIAL sum over the" "$tmp/sp-analyze.txt"
grep -q "^| given | " "$tmp/sp-analyze.txt"
grep -q "^bounds over all realizations: Psi_total >= " "$tmp/sp-analyze.txt"
test -s "$tmp/sp/analyze-chain-1000/table.json"
"$keel" realize "$sparse" --out "$tmp/sp" > "$tmp/sp-realize.txt" 2> /dev/null
grep -q "psi with nlopt:lbfgs: Psi_total" "$tmp/sp-realize.txt"
grep -q "rs with nlopt:bobyqa: Psi_total" "$tmp/sp-realize.txt"
test -s "$tmp/sp/realize-chain-1000/report.json"
refused "chain-1000.json: plant: the closed loop has 1003 states" "$tmp/sp-certify" certify "$sparse"
fi
if [ "$part" = studies ] || [ "$part" = all ]; then
example="$src/problems/cases/example_lead_lag.json"
# keel finite-precision on a continuous SISO case (discretized at --h) and a discrete MIMO one
# (its own sample time; another --h is refused): the report and, with --json, its JSON.
"$keel" finite-precision "$example" --h 0.02 --json --out "$tmp/good" > "$tmp/fp.json"
grep -q '"case": "example-lead-lag"' "$tmp/fp.json"
grep -q '"sample_time": 0.02' "$tmp/fp.json"
test -s "$tmp/good/finite-precision-example-lead-lag/report.json"
mimo="$src/problems/cases/discrete_mimo.json"
"$keel" finite-precision "$mimo" --out "$tmp/good" > "$tmp/fp.txt"
grep -q '^| given | ' "$tmp/fp.txt"
grep -q '^| optimal (min Psi' "$tmp/fp.txt"
refused "^keel: --h: does not apply to a discrete case file" "$tmp/fpbad" finite-precision "$mimo" --h 0.2
# keel certify on the discrete MIMO file: every form proved stable, the JSON on stdout.
"$keel" certify "$mimo" --json --out "$tmp/good" > "$tmp/certify-mimo.json"
grep -q '"verdict": "stable"' "$tmp/certify-mimo.json"
! grep -q '"verdict": "unstable"' "$tmp/certify-mimo.json"
# keel simulate on the same two files: the report and, with --json, responses.json.
"$keel" simulate "$example" --word-lengths 12 --mantissa-bits 10 --out "$tmp/good" > "$tmp/sim.txt"
grep -q '^| given | fixed W = 12 | ' "$tmp/sim.txt"
test -s "$tmp/good/simulate-example-lead-lag/step.png"
"$keel" simulate "$mimo" --word-lengths 12 --mantissa-bits 10 --json --out "$tmp/good" > "$tmp/sim.json"
grep -q '"plant": "discrete"' "$tmp/sim.json" && grep -q '"channels": 2' "$tmp/sim.json"
refused "^keel: --h: does not apply to a discrete case file" "$tmp/sbad" simulate "$mimo" --h 0.01
# keel nyquist and keel circle on the same two files: the continuous loop and the sampled one, or
# the discrete loop alone (another --h refused); --json prints the analysis.
"$keel" nyquist "$example" --t-end 20 --out "$tmp/good" > "$tmp/nq.txt"
grep -q '^## continuous loop' "$tmp/nq.txt" && grep -q '^## discrete loop (h = 0.01 s)' "$tmp/nq.txt"
test -s "$tmp/good/stability-example-lead-lag/nyquist.png"
"$keel" circle "$mimo" --t-end 20 --json --out "$tmp/good" > "$tmp/circle.json"
grep -q '"case": "discrete-mimo"' "$tmp/circle.json"
! grep -q '"loop": "continuous"' "$tmp/circle.json"
refused "^keel: --h: does not apply to a discrete case file" "$tmp/cbad" circle "$mimo" --h 0.05
fi
if [ "$part" = delay ] || [ "$part" = all ]; then
example="$src/problems/cases/example_lead_lag.json"
mimo="$src/problems/cases/discrete_mimo.json"
# keel delay on both files (h = 0.05 s for the continuous one and a few delays: the default table
# re-searches the optimum at every stable d up to the margin): the discrete one has integer delays
# only; its --h must be its sample time.
"$keel" delay "$example" --h 0.05 --delays 0,1,40 --compensate 5 --json --out "$tmp/good" \
  > "$tmp/delay.json"
grep -q '"case": "example-lead-lag"' "$tmp/delay.json"
test -s "$tmp/good/delay-example-lead-lag/step.png"
"$keel" delay "$mimo" --delays 0,2,40 --compensate 3 --out "$tmp/good" > "$tmp/delay.txt"
grep -qE '^\| sampled, integer d \| [0-9]+ samples stable' "$tmp/delay.txt"
refused "^keel: --h: does not apply to a discrete case file" "$tmp/dbad" delay "$mimo" --h 0.05
fi
if [ "$part" = limits ] || [ "$part" = all ]; then
example="$src/problems/cases/example_lead_lag.json"
# A sparse plant of more than 10^5 states says up front what it will cost (one line on stderr);
# a second run into the same report folder while it runs is refused (exit 2, one line), and the
# first finishes with its report (0.9 s here; under the sanitizers, where it takes a minute, the
# first run is stopped once the second has been refused).
cat > "$tmp/wide.json" << 'EOF_CASE'
{"name": "wide", "plant": {"type": "sparse_state_space", "states": 100001, "inputs": 1,
 "outputs": 1, "A": [], "B": [[0, 0, 1]], "C": [[0, 0, 1]]},
 "controller": {"type": "transfer_function", "num": [1, 2], "den": [1, 3]},
 "interconnection": {"feedback_sign": -1}, "run": [{"task": "analyze"}]}
EOF_CASE
"$keel" analyze "$tmp/wide.json" --out "$tmp/wide" > /dev/null 2> "$tmp/wide.err" &
first=$!
for _ in $(seq 1 500); do  # until the first run has announced its work (it holds the lock by then)
  [ -s "$tmp/wide.err" ] && break
  sleep 0.01
done
set +e
"$keel" analyze "$tmp/wide.json" --out "$tmp/wide" > /dev/null 2> "$tmp/twice.err"
rc=$?
[ "${KEEL_TEST_INSTRUMENTED:-0}" = 1 ] && kill "$first"
wait "$first"
rc_first=$?
set -e
test "$rc" -eq 2 || { echo "second concurrent analyze: expected exit 2, got $rc"; exit 1; }
grep -q "^keel: .*analyze-wide: another keel run is writing this report now" "$tmp/twice.err"
if [ "${KEEL_TEST_INSTRUMENTED:-0}" != 1 ]; then
  test "$rc_first" -eq 0
  test -s "$tmp/wide/analyze-wide/report.md"
fi
grep -q "^keel: analyze: .*wide.json: a sparse plant of 100001 states (keel analyze measured on 2 cores: " "$tmp/wide.err"
# A search with no accepted run says why (here every start refused: nlopt:lbfgs takes no
# constraints, the task asks for cond(T) <= 100); exit 1.
cat > "$tmp/refused.json" << 'EOF_CASE'
{"name": "refused",
 "plant": {"type": "state_space", "A": [[0, 1], [1, 0]], "B": [[0], [1]], "C": [[1, 0]]},
 "controller": {"type": "transfer_function", "num": [50, 30, 2.5], "den": [1, 10.01, 0.1]},
 "interconnection": {"feedback_sign": -1},
 "run": [{"task": "realize", "solvers": ["nlopt:lbfgs"], "max_condition": 100}]}
EOF_CASE
set +e
"$keel" realize "$tmp/refused.json" --out "$tmp/refused" > "$tmp/refused.txt" 2> /dev/null
rc=$?
set -e
test "$rc" -eq 1
grep -q "psi with nlopt:lbfgs: no accepted run: every start refused: .*does not support inequality constraints" "$tmp/refused.txt"
# Two benches of different solvers into one --out keep both reports: the folder (and its cache)
# names the solvers kept; a run of all the file's solvers goes to bench-NAME.
cat > "$tmp/two.json" << 'EOF_CASE'
{"name": "two",
 "plant": {"type": "state_space", "A": [[0, 1], [1, 0]], "B": [[0], [1]], "C": [[1, 0]]},
 "controller": {"type": "transfer_function", "num": [50, 30, 2.5], "den": [1, 10.01, 0.1]},
 "interconnection": {"feedback_sign": -1},
 "run": [{"task": "realize", "objectives": ["psi"], "solvers": ["nlopt:slsqp", "nlopt:lbfgs"]}]}
EOF_CASE
"$keel" bench "$tmp/two.json" --solvers nlopt:slsqp --quiet --out "$tmp/two" > /dev/null
cp "$tmp/two/bench-two-nlopt-slsqp/results.json" "$tmp/first-results.json"
"$keel" bench "$tmp/two.json" --solvers nlopt:lbfgs,nlopt:slsqp,ipopt --quiet --out "$tmp/two" > /dev/null
"$keel" bench "$tmp/two.json" --solvers nlopt:lbfgs --quiet --out "$tmp/two" > /dev/null
cmp "$tmp/first-results.json" "$tmp/two/bench-two-nlopt-slsqp/results.json"
grep -q '"solver": "nlopt:lbfgs"' "$tmp/two/bench-two-nlopt-lbfgs/results.json"
! grep -q '"solver": "nlopt:slsqp"' "$tmp/two/bench-two-nlopt-lbfgs/results.json"
grep -q '"solver": "nlopt:slsqp"' "$tmp/two/bench-two/results.json"  # both: the whole run
test -s "$tmp/two/bench-two-nlopt-slsqp.cache.jsonl"
test -s "$tmp/two/bench-two-nlopt-lbfgs.cache.jsonl"
# A results cache that cannot be written (here a file size limit of 8 KiB, as a full disk would)
# fails the run loudly (exit 1, one line naming the cache) instead of leaving it torn silently.
set +e
(
  ulimit -f 8
  trap '' XFSZ
  "$keel" bench "$example" --solvers nlopt:slsqp --quiet --fresh --out "$tmp/full" \
    > /dev/null 2> "$tmp/full_stderr.txt"
)
rc=$?
set -e
test "$rc" -eq 1 || { echo "bench with an unwritable cache: expected exit 1, got $rc"; exit 1; }
test "$(wc -l < "$tmp/full_stderr.txt")" -eq 1
grep -q "^keel: error: bench: results cache .*: write failed" "$tmp/full_stderr.txt"
fi
per_file="x 4 commands"
[ "${KEEL_TEST_INSTRUMENTED:-0}" = 1 ] && per_file="x 1 command of 4 in turn"
echo "case files ($part): ${count:-no} malformed files $per_file and ${n:-no} inapplicable options ok; part $part ok"
