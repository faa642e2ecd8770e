#!/usr/bin/env bash
# Hostile input to `python3 -m keel` (issue 37), the command-line face of the Python module: bad
# options and arguments, malformed case files, an --out that keel may not write. Each invocation
# exits 2 with one line on stderr naming the option, file or field (no Python traceback), prints
# nothing on stdout and writes nothing at --out; a user's report folder stays byte-identical.
# Usage: hostile_python.sh PYTHON MODULE_DIR SRC PART, PART options-1 (--h and the arguments),
# options-2 (case files and --out) or files-1 ... files-4 (a quarter each of the malformed files of
# tests/cases/bad; in sanitizer builds, KEEL_TEST_INSTRUMENTED=1, a quarter of that). Each
# python3 -m keel takes about 0.6 s on an idle machine (numpy's import).
set -euo pipefail
python=$1
module_dir=$2
src=$3
part=$4
case "$part" in options-1 | options-2 | files-1 | files-2 | files-3 | files-4) ;; *)
  echo "hostile_python.sh: PART must be options-1, options-2 or files-1 ... files-4, got" \
    "'$part'" >&2
  exit 2
  ;;
esac
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# refused() runs "$keel": here python3 -m keel with the module under test.
keel="$tmp/python-keel"
printf '#!/bin/sh\nPYTHONPATH=%q exec %q -m keel "$@"\n' "$module_dir" "$python" > "$keel"
chmod +x "$keel"
# shellcheck source=refused.sh
source "$(dirname "$0")/refused.sh"
count=0
ere() { printf '%s' "$1" | sed 's/[][\.*^$()+?{}|]/\\&/g'; }  # a literal as an ERE
expect() {  # expect PATTERN ARGS...: refused, counted
  refused "$@"
  if grep -q Traceback "$tmp/refusal.err"; then echo "python3 -m keel ${*:3}: traceback"; exit 1; fi
  count=$((count + 1))
}

out="$tmp/out"
if [ "$part" = options-1 ]; then
  expect "argument --h: invalid float value: 'x'" "$out" analyze --h x
  expect "argument --h: invalid float value: ''" "$out" analyze --h ''
  expect "^keel: --h: nan, expected a finite number$" "$out" analyze --h nan
  expect "^keel: --h: inf, expected a finite number$" "$out" analyze --h inf
  expect "^keel: --h: sample time -1" "$out" analyze --h -1
  expect "^keel: --h: sample time 0" "$out" analyze --h 0
  expect "^keel: --h: -inf, expected a finite number$" "$out" analyze --h=-inf
  expect "argument --h: expected one argument" "$out" analyze --h
  expect "unknown case 'quadrotor'" "$out" analyze quadrotor
  expect "unknown case 'UH60'" "$out" analyze UH60
  expect "nosuch.json: no such file" "$out" analyze "$tmp/nosuch.json"
  expect "invalid choice: 'frobnicate'" "$out" frobnicate
  expect "unrecognized arguments: --bogus" "$out" analyze --bogus
  expect "unrecognized arguments: extra" "$out" analyze uh60 extra
  expect "the following arguments are required: command" "$out"
  least=15
elif [ "$part" = options-2 ]; then
  mkdir "$tmp/folder.json"
  expect "folder.json" "$out" analyze "$tmp/folder.json"
  printf '{"name": "x", "plant": ' > "$tmp/cut.json"
  expect "cut.json: line 1 column 24: JSON syntax error" "$out" analyze "$tmp/cut.json"
  printf '{"name": "x", "plant": NaN}' > "$tmp/nan.json"
  expect "nan.json: plant: NaN is not a number in JSON" "$out" analyze "$tmp/nan.json"
  printf '[1, 2]' > "$tmp/array.json"
  expect "array.json: \(top level\): expected a JSON object" "$out" analyze "$tmp/array.json"
  # --out where no folder can be made: under a regular file, and a user's report folder.
  printf 'mine\n' > "$tmp/file"
  expect "$tmp/file" "$tmp/file/sub" analyze
  mkdir -p "$tmp/user/analyze-uh60"
  printf 'my report\n' > "$tmp/user/analyze-uh60/report.md"
  cp "$tmp/user/analyze-uh60/report.md" "$tmp/victim.md"
  set +e
  "$keel" analyze --out "$tmp/user" > "$tmp/user.out" 2> "$tmp/user.err"
  rc=$?
  set -e
  test "$rc" -eq 2 || { echo "user folder: exit $rc: $(cat "$tmp/user.err")"; exit 1; }
  test "$(wc -l < "$tmp/user.err")" -eq 1 || { echo "user folder: $(cat "$tmp/user.err")"; exit 1; }
  grep -qF "$tmp/user/analyze-uh60" "$tmp/user.err"
  cmp "$tmp/user/analyze-uh60/report.md" "$tmp/victim.md"
  test "$(ls -A "$tmp/user/analyze-uh60")" = report.md
  test ! -s "$tmp/user.out"
  count=$((count + 1))
  # A run that is not refused writes its report (the helper is not vacuous).
  "$keel" analyze --json --out "$tmp/good" > "$tmp/good.json"
  test -s "$tmp/good/analyze-uh60/report.md"
  "$python" -c 'import json, sys; assert json.load(open(sys.argv[1]))["loops"]' "$tmp/good.json"
  least=6
else
  bad="$src/tests/cases/bad"
  index=0
  while IFS=$'\t' read -r file field message when; do
    case "$file" in '#'* | '') continue ;; esac
    index=$((index + 1))
    if [ "$when" = run ]; then continue; fi  # analyze studies such a file (exit 0)
    if [ "${KEEL_TEST_INSTRUMENTED:-0}" = 1 ]; then
      if [ $((index % 16)) -ne $((${part#files-} - 1)) ]; then continue; fi
    elif [ $((index % 4)) -ne $((${part#files-} - 1)) ]; then
      continue
    fi
    expect "$(ere "$file: $field: ").*$(ere "$message")" "$tmp/out-$index" analyze "$bad/$file"
  done < "$bad/expected.txt"
  least=$([ "${KEEL_TEST_INSTRUMENTED:-0}" = 1 ] && echo 4 || echo 19)
fi
test "$count" -ge "$least" || { echo "only $count refusals"; exit 1; }
echo "hostile_python.sh $part: $count refused invocations"
