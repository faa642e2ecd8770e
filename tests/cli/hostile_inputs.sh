#!/usr/bin/env bash
# Hostile inputs through the keel command (issue 37, input files, the parser and messages): every
# invocation runs under `timeout 10` and, outside the sanitizer builds, a 500 MB address-space
# cap, and is refused with exit 2, one line on stderr naming the input (the option, the path or
# the case-file key) and matching the expected message, nothing on stdout and nothing written at
# --out (tests/cli/refused.sh). Inputs: files that are not regular files or are too large
# (devices, FIFOs, directories, /dev/zero behind a symbolic link), JSON numbers that overflow or
# underflow double precision and NaN/Infinity literals, certify --realization of a realization
# that is not one of the controller, realize with a solver that cannot run the objective, and
# options that make the sampled loop unstable or its discretization overflow.
set -euo pipefail
keel_binary=$1
src=$2
part=${3:-all}  # files (non-regular and oversized files), json (numbers, --realization
# contents), options (solvers and options that break the loop) or all; three ctest tests
case "$part" in files | json | options | all) ;; *)
  echo "hostile_inputs.sh: PART must be files, json, options or all, got '$part'" >&2
  exit 2
  ;;
esac
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# shellcheck source=refused.sh
source "$(dirname "$0")/refused.sh"

# keel under the caps: each run at most 10 s (a FIFO that blocked a reader, /dev/zero read to the
# end, would be killed and fail the test with exit 124) and 500 MB of address space.
keel="$tmp/keel-capped"
if [ "${KEEL_TEST_INSTRUMENTED:-0}" = 1 ]; then
  limit=""  # ASan reserves terabytes of address space
else
  limit="ulimit -v 500000"
fi
cat > "$keel" << EOF
#!/usr/bin/env bash
$limit
exec timeout 10 "$keel_binary" "\$@"
EOF
chmod +x "$keel"
n=0
expect_refused() {
  refused "$@"
  cat "$tmp/refusal.err" >> "$tmp/all.err"
  n=$((n + 1))
}

r="--realization"
three='[[-1, 0, 0], [0, -2, 0], [0, 0, -3]]'
: > "$tmp/all.err"
if [ "$part" = files ] || [ "$part" = all ]; then
# --- Files that are not regular files, or are too large: refused by type or size before reading.
mkfifo "$tmp/fifo.json"
mkdir "$tmp/dir.json"
ln -s /dev/zero "$tmp/zero.json"
ln -s "$tmp/loop-b.json" "$tmp/loop-a.json"
ln -s "$tmp/loop-a.json" "$tmp/loop-b.json"
truncate -s $((64 * 1024 * 1024 + 1)) "$tmp/big-realization.json"  # sparse: no disk space
truncate -s $((256 * 1024 * 1024 + 1)) "$tmp/big-case.json"
: > "$tmp/empty.json"
expect_refused "^keel: --realization: /dev/zero: a character device, not a regular file$" \
  "$tmp/o" certify uh60 $r /dev/zero
expect_refused "^keel: --realization: /dev/null: a character device, not a regular file$" \
  "$tmp/o" certify uh60 $r /dev/null
expect_refused "^keel: --realization: .*/fifo.json: a FIFO \(named pipe\), not a regular file$" \
  "$tmp/o" certify uh60 $r "$tmp/fifo.json"
expect_refused "^keel: --realization: .*/dir.json: a directory, not a regular file$" \
  "$tmp/o" certify uh60 $r "$tmp/dir.json"
expect_refused "^keel: --realization: .*/zero.json: a character device, not a regular file$" \
  "$tmp/o" certify uh60 $r "$tmp/zero.json"
expect_refused "^keel: --realization: .*/big-realization.json: a file of 67108865 bytes, more than the 67108864 \(64 MiB\) a realization file may have$" \
  "$tmp/o" certify uh60 $r "$tmp/big-realization.json"
expect_refused "^keel: --realization: .*/nowhere.json: no such file$" \
  "$tmp/o" certify uh60 $r "$tmp/nowhere.json"
expect_refused "^keel: --realization: .*/loop-a.json: Too many levels of symbolic links$" \
  "$tmp/o" certify uh60 $r "$tmp/loop-a.json"
expect_refused "^keel: --realization: .*/empty.json: line 1 column 1: JSON syntax error" \
  "$tmp/o" certify uh60 $r "$tmp/empty.json"
# The same for a case file, through every command that reads one.
for cmd in analyze realize bench certify simulate fwl finite-precision delay nyquist; do
  expect_refused "^keel: .*/fifo.json: a FIFO \(named pipe\), not a regular file$" \
    "$tmp/o" "$cmd" "$tmp/fifo.json"
done
expect_refused "^keel: /dev/zero: a character device, not a regular file$" "$tmp/o" analyze /dev/zero
expect_refused "^keel: .*/zero.json: a character device, not a regular file$" \
  "$tmp/o" certify "$tmp/zero.json"
expect_refused "^keel: .*/dir.json: a directory, not a regular file$" "$tmp/o" realize "$tmp/dir.json"
expect_refused "^keel: .*/big-case.json: a file of 268435457 bytes, more than the 268435456 \(256 MiB\) a case file may have$" \
  "$tmp/o" analyze "$tmp/big-case.json"
# The bench results cache beside the report folder: a FIFO or a link to /dev/zero in its place is
# refused before any entry runs, and left as it is (no report folder).
for victim in fifo zero; do
  mkdir "$tmp/bench-$victim"
  cache="$tmp/bench-$victim/bench-uh60-nlopt-lbfgs.cache.jsonl"
  if [ $victim = fifo ]; then mkfifo "$cache"; else ln -s /dev/zero "$cache"; fi
  set +e
  "$keel" bench uh60 --solvers nlopt:lbfgs --out "$tmp/bench-$victim" > "$tmp/b.out" 2> "$tmp/b.err"
  rc=$?
  set -e
  test "$rc" -eq 2 || { echo "bench with a $victim cache: exit $rc: $(cat "$tmp/b.err")"; exit 1; }
  test "$(wc -l < "$tmp/b.err")" -eq 1
  grep -qE "^keel: --out: .*cache.jsonl is a (special file|symbolic link), not a results cache keel wrote" "$tmp/b.err"
  test "$(ls "$tmp/bench-$victim")" = bench-uh60-nlopt-lbfgs.cache.jsonl
  if [ $victim = fifo ]; then test -p "$cache"; else test "$(readlink "$cache")" = /dev/zero; fi
  cat "$tmp/b.err" >> "$tmp/all.err"
  n=$((n + 1))
done

fi

if [ "$part" = json ] || [ "$part" = all ]; then
# --- JSON numbers: an underflow to 0 or an overflow, and NaN / Infinity literals, name the key.
write_realization() {  # FILE A-TEXT [SAMPLE-TIME-TEXT]
  printf '{"A": %s, "B": [[1], [0], [0]], "C": [[1, 0, 0]], "D": [[0]]%s}\n' "$2" \
    "${3:+, \"sample_time\": $3}" > "$1"
}
write_realization "$tmp/uf.json" '[[-1e-400, 0, 0], [0, -2, 0], [0, 0, -3]]'
write_realization "$tmp/of.json" '[[-1, 0, 0], [0, -2e400, 0], [0, 0, -3]]'
write_realization "$tmp/nan.json" '[[-1, 0, 0], [0, -2, 0], [0, 0, NaN]]'
write_realization "$tmp/inf.json" '[[-Infinity, 0, 0], [0, -2, 0], [0, 0, -3]]'
write_realization "$tmp/ufh.json" "$three" 1e-400
expect_refused "^keel: --realization: .*/uf.json: A\[0\]\[0\]: -1e-400 underflows to 0 in double precision" \
  "$tmp/o" certify uh60 $r "$tmp/uf.json"
expect_refused "^keel: --realization: .*/of.json: A\[1\]\[1\]: -2e400 overflows double precision" \
  "$tmp/o" certify uh60 $r "$tmp/of.json"
expect_refused "^keel: --realization: .*/nan.json: A\[2\]\[2\]: NaN is not a number in JSON" \
  "$tmp/o" certify uh60 $r "$tmp/nan.json"
expect_refused "^keel: --realization: .*/inf.json: A\[0\]\[0\]: -Infinity is not a number in JSON" \
  "$tmp/o" certify uh60 $r "$tmp/inf.json"
expect_refused "^keel: --realization: .*/ufh.json: sample_time: 1e-400 underflows to 0" \
  "$tmp/o" certify uh60 $r "$tmp/ufh.json"
# A discrete case file whose sample_time underflows is not analysed as continuous.
sed 's/"sample_time": 0.1/"sample_time": 1e-400/' > "$tmp/st.json" << 'EOF'
{"name": "st", "plant": {"type": "state_space", "A": [[0.5, 0.1], [0, 0.8]], "B": [[0], [1]],
 "C": [[1, 0]]}, "controller": {"type": "state_space", "A": [[0.2]], "B": [[1]], "C": [[0.1]],
 "D": [[0]]}, "interconnection": {"feedback_sign": -1}, "sample_time": 0.1}
EOF
for cmd in analyze certify simulate; do
  expect_refused "^keel: .*/st.json: sample_time: 1e-400 underflows to 0" "$tmp/o" "$cmd" "$tmp/st.json"
done

# --- certify --realization must realize the case's controller (the UH-60 controller: 3 states,
# 1 input, 1 output): sizes, order and transfer function.
printf '{"A": [[-1]], "B": [[1]], "C": [[1]], "D": [[0]]}\n' > "$tmp/one.json"
printf '{"A": [], "B": [], "C": [], "D": [[0.5]]}\n' > "$tmp/zero-states.json"
printf '{"A": %s, "B": [[1, 0], [0, 1], [0, 0]], "C": [[1, 0, 0]], "D": [[0, 0]]}\n' "$three" \
  > "$tmp/two-inputs.json"
write_realization "$tmp/other.json" "$three"  # 3 states, but 1/(s+1)
printf '[1, 2]\n' > "$tmp/array.json"
expect_refused "^keel: --realization: .*/one.json: 1 state, the controller has 3 " \
  "$tmp/o" certify uh60 $r "$tmp/one.json"
expect_refused "^keel: --realization: .*/zero-states.json: 0 states, the controller has 3 " \
  "$tmp/o" certify uh60 $r "$tmp/zero-states.json"
expect_refused "^keel: --realization: .*/two-inputs.json: 2 inputs, the controller has 1 " \
  "$tmp/o" certify uh60 $r "$tmp/two-inputs.json"
expect_refused "^keel: --realization: .*/other.json: not a realization of the controller: its transfer function differs by .* relative tolerance 1e-06\)$" \
  "$tmp/o" certify uh60 $r "$tmp/other.json"
expect_refused "^keel: --realization: .*/other.json: not a realization of the controller" \
  "$tmp/o" certify uh60 --h 0 $r "$tmp/other.json"
expect_refused "^keel: --realization: .*/array.json: not a JSON object \(got array\)$" \
  "$tmp/o" certify uh60 $r "$tmp/array.json"

fi

if [ "$part" = options ] || [ "$part" = all ]; then
# --- realize with a solver that cannot run the objective: refused before the work, naming
# --solver and the solvers that can (from the registry).
dfree="solvers that can: nlopt:bobyqa, nlopt:cobyla, nlopt:neldermead, nlopt:sbplx$"
expect_refused "^keel: --solver: nlopt:lbfgs cannot run the delta-psi search: needs gradients.*$dfree" \
  "$tmp/o" realize uh60 --objective delta-psi --h 0.01
expect_refused "^keel: --solver: ipopt cannot run the delta-psi search: needs gradients.*$dfree" \
  "$tmp/o" realize uh60 --objective delta-psi --h 0.01 --solver ipopt
expect_refused "^keel: --solver: nlopt:slsqp cannot run the mix search: needs gradients.*$dfree" \
  "$tmp/o" realize uh60 --objective mix --solver nlopt:slsqp
expect_refused "^keel: --solver: nlopt:lbfgs cannot run the rs search: .*inequality constraints.*solvers that can: ipopt, nlopt:slsqp" \
  "$tmp/o" realize uh60 --objective rs

# The same for a case file whose solvers --objective / --solver replace (they used to write a
# report of refused starts): discrete_mimo.json's tasks name nlopt:lbfgs and nlopt:slsqp.
mimo="$src/problems/cases/discrete_mimo.json"
expect_refused "^keel: --objective: none of nlopt:lbfgs, nlopt:slsqp \(run\[1\].solvers\) can run the delta-psi search: needs gradients.*give --solver with one that can: nlopt:bobyqa" \
  "$tmp/o" realize "$mimo" --objective delta-psi
expect_refused "^keel: --solver: none of nlopt:slsqp \(run\[1\].solvers\) can run the mix search" \
  "$tmp/o" realize "$mimo" --objective mix --solver nlopt:slsqp
expect_refused "^keel: --objective: objective delta-psi needs a discrete loop, and .*example_lead_lag.json is continuous" \
  "$tmp/o" realize "$src/problems/cases/example_lead_lag.json" --objective delta-psi
expect_refused "^keel: --objective: objective l2 needs a discrete loop" \
  "$tmp/o" realize "$src/problems/cases/example_lead_lag.json" --objective l2 --solver nlopt:lbfgs
# A continuous file whose own realize task asks for l2 (it reached RealizationSearch's message).
cat > "$tmp/l2c.json" << 'EOF_CASE'
{"name": "l2c", "plant": {"type": "state_space", "A": [[0, 1], [1, 0]], "B": [[0], [1]],
 "C": [[1, 0]]}, "controller": {"type": "transfer_function", "num": [50, 30, 2.5],
 "den": [1, 10.01, 0.1]}, "interconnection": {"feedback_sign": -1},
 "run": [{"task": "realize", "objectives": ["l2"], "solvers": ["nlopt:bobyqa"]}]}
EOF_CASE
expect_refused "^keel: .*/l2c.json: run\[0\].objectives: objective l2 needs a discrete loop, and .*l2c.json is continuous" \
  "$tmp/o" realize "$tmp/l2c.json"

# --- Options that break the loop: named, not the kernel's class or function names.
example="$src/problems/cases/example_lead_lag.json"
expect_refused "^keel: --h: at sample time 0.5 s the sampled loop is not stable: eigenvalue .* is not inside the unit circle" \
  "$tmp/o" simulate uh60 --h 0.5
expect_refused "^keel: --h: at sample time 0.5 s the sampled loop is not stable" \
  "$tmp/o" realize uh60 --h 0.5
expect_refused "^keel: --h: at sample time 0.5 s the sampled loop is not stable" \
  "$tmp/o" realize uh60 --objective pareto --h 0.5 --grid-steps 1
expect_refused "^keel: --h: at sample time 2 s the sampled loop is not stable" \
  "$tmp/o" finite-precision "$example" --h 2
expect_refused "^keel: --h: at sample time 2 s the sampled loop is not stable" \
  "$tmp/o" delay "$example" --h 2
cat > "$tmp/unstable.json" << 'EOF'
{"name": "unstable", "plant": {"type": "state_space", "A": [[1.5]], "B": [[1]], "C": [[1]]},
 "controller": {"type": "state_space", "A": [[0.5]], "B": [[1]], "C": [[0.01]], "D": [[0]]},
 "interconnection": {"feedback_sign": -1}, "sample_time": 0.1}
EOF
expect_refused "^keel: .*/unstable.json: sample_time: at sample time 0.1 s the sampled loop is not stable" \
  "$tmp/o" finite-precision "$tmp/unstable.json"
cat > "$tmp/huge.json" << 'EOF'
{"name": "huge", "plant": {"type": "state_space", "A": [[1e100, 1], [0, -1]], "B": [[0], [1]],
 "C": [[1, 0]]}, "controller": {"type": "transfer_function", "num": [1, 2], "den": [1, 3]},
 "interconnection": {"feedback_sign": -1}}
EOF
for cmd in analyze certify simulate; do
  expect_refused "^keel: .*/huge.json: plant: its zoh discretization at --h 0.01 s failed: A\(0,0\) is not finite in the sampled model" \
    "$tmp/o" "$cmd" "$tmp/huge.json"
done
expect_refused "^keel: --cost-margin: " "$tmp/o" quadrotor tune --cost-margin -1
# --repetitions is bounded (2000000000 used to be accepted).
for reps in 2000000000 1001 0 -3; do
  expect_refused "^keel: --repetitions: $reps, expected 1 to 1000" \
    "$tmp/o" bench uh60 --solvers nlopt:lbfgs --repetitions $reps
done
fi
# No message of them all names a kernel type or function.
test "$(wc -l < "$tmp/all.err")" -eq "$n"
if grep -E "StateSpace:|RealizationSearch|LqrTuningOptions|linear_chirp|implicit_formats|form_closed_loop|case_models_at" \
  "$tmp/all.err"; then
  echo "a message names a kernel type or function"
  exit 1
fi

case "$part" in all) least=50 ;; files) least=20 ;; *) least=13 ;; esac
test "$n" -ge "$least" || { echo "only $n hostile invocations"; exit 1; }
echo "hostile inputs ($part): $n invocations refused as expected"
