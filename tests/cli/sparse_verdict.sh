#!/usr/bin/env bash
# The sparse path's stability verdict through the keel command: a sparse case file whose plant
# hides an eigenvalue at exactly 0 among stable ones is reported UNSTABLE by `keel analyze` and
# refused by `keel realize`, at 400 states (dense certificate) and at 3000 (above the certificate
# limit, where Arnoldi finds the eigenvalue at the shift s = 0); a stable plant at 3000 states is
# "stability NOT ESTABLISHED", with null radii and exit status 3, for analyze and realize alike.
# Usage: sparse_verdict.sh KEEL [PART]; PART: dense (the 401-state loops, dense certificate), zero
# (the 3001-state loop with the zero eigenvalue), stable (the stable 3001-state loop) or all (the
# default); ctest runs the three parts as three tests.
set -euo pipefail
keel=$1
part=${2:-all}
case "$part" in dense | zero | stable | all) ;; *)
  echo "sparse_verdict.sh: PART must be dense, zero, stable or all, got '$part'" >&2
  exit 2
  ;;
esac
sizes=()
if [ "$part" = dense ] || [ "$part" = all ]; then sizes+=(400); fi
if [ "$part" = zero ] || [ "$part" = all ]; then sizes+=(3000); fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# case NAME STATES ZERO_AT: A = diag(-1, -10 - 10 i/STATES for i >= 1) with A(ZERO_AT, ZERO_AT) = 0
# (ZERO_AT = -1: none), input and output on state 0, a first-order controller: the loop's two
# coupled eigenvalues (-1.11, -1.89) are the ones nearest s = 0.
case_file() {
  awk -v name="$1" -v n="$2" -v z="$3" 'BEGIN {
    printf "{\n  \"name\": \"%s\",\n  \"plant\": {\"type\": \"sparse_state_space\", \"states\": %d, \"inputs\": 1, \"outputs\": 1,\n    \"A\": [", name, n
    sep = ""
    for (i = 0; i < n; ++i) {
      if (i == z) continue
      printf "%s[%d, %d, %.17g]", sep, i, i, i == 0 ? -1 : -10 - 10 * i / n; sep = ", "
    }
    printf "],\n    \"B\": [[0, 0, 1]], \"C\": [[0, 0, 1]]},\n"
    printf "  \"controller\": {\"type\": \"state_space\", \"A\": [[-2]], \"B\": [[1]], \"C\": [[0.1]], \"D\": [[0]]},\n"
    printf "  \"interconnection\": {\"feedback_sign\": -1},\n"
    printf "  \"run\": [{\"task\": \"analyze\"}, {\"task\": \"realize\", \"objectives\": [\"psi\"], \"solvers\": [\"nlopt:lbfgs\"]}]\n}\n"
  }' > "$tmp/$1.json"
}

expect_rc() {  # expect_rc CODE command...
  local want=$1
  shift
  set +e
  "$@" > "$tmp/stdout.txt" 2> "$tmp/stderr.txt"
  local rc=$?
  set -e
  test "$rc" -eq "$want" || {
    echo "$*: expected exit $want, got $rc"
    cat "$tmp/stdout.txt" "$tmp/stderr.txt"
    exit 1
  }
}

for n in "${sizes[@]+"${sizes[@]}"}"; do
  case_file "zero-$n" "$n" 7
  expect_rc 0 "$keel" analyze "$tmp/zero-$n.json" --out "$tmp/out"
  grep -q "Closed loop UNSTABLE (eigenvalue 0" "$tmp/stdout.txt" ||
    { echo "zero-$n: analyze did not report UNSTABLE"; cat "$tmp/stdout.txt"; exit 1; }
  grep -q '"verdict": "unstable"' "$tmp/out/analyze-zero-$n/table.json"
  expect_rc 2 "$keel" realize "$tmp/zero-$n.json" --out "$tmp/out"
  grep -q "not stable" "$tmp/stderr.txt"
done

if [ "$part" = stable ] || [ "$part" = all ]; then
case_file "stable-3000" 3000 -1
expect_rc 3 "$keel" analyze "$tmp/stable-3000.json" --out "$tmp/out"
grep -q "stability NOT ESTABLISHED (3001 states is above the dense certificate limit" "$tmp/stdout.txt"
grep -q "keel: stability not established: " "$tmp/stderr.txt"
grep -q '"real_radius": null' "$tmp/out/analyze-stable-3000/table.json"
grep -q '"verdict": "not established"' "$tmp/out/analyze-stable-3000/table.json"
expect_rc 3 "$keel" realize "$tmp/stable-3000.json" --out "$tmp/out"
grep -q "closed loop stability NOT ESTABLISHED" "$tmp/stdout.txt"
grep -q '"verdict": "not established"' "$tmp/out/realize-stable-3000/report.json"
# No r_R of a loop not known to be stable: every one null, with the reason.
if grep -qE '"real_radius": [0-9]' "$tmp/out/realize-stable-3000/report.json"; then
  echo "realize reported an r_R of a loop whose stability is not established"; exit 1
fi
grep -q '"real_radius_note": "stability not established: ' "$tmp/out/realize-stable-3000/report.json"
fi

if [ "$part" = dense ] || [ "$part" = all ]; then
case_file "stable-400" 400 -1
expect_rc 0 "$keel" analyze "$tmp/stable-400.json" --out "$tmp/out"
grep -q "^Closed loop stable\.$" "$tmp/stdout.txt"
fi
echo "sparse verdict ($part): zero eigenvalue UNSTABLE at ${sizes[*]:-no} (+1) states;" \
  "$([ "$part" = stable ] || [ "$part" = all ] && echo "stable 3001-state loop not established (exit 3);")" \
  "$([ "$part" = dense ] || [ "$part" = all ] && echo "401-state loop stable")"
