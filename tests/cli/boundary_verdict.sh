#!/usr/bin/env bash
# Issue 37: the boundary family (python/tests/boundary_family.py, one similarity per kind: 40
# loops) through the keel command: analyze and certify give the exact truth; simulate, fwl and
# finite-precision never call a refuted discrete loop stable nor give it a stable word length
# (finite-precision may refuse such a loop, exit 2, naming its stability).
# Usage: boundary_verdict.sh KEEL SOURCE_DIR PART
#   PART: discrete-uncontrollable | discrete-unobservable | continuous
set -euo pipefail
keel=$1
src=$2
part=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 "$src/python/tests/boundary_family.py" "$tmp/cases" 1
n=0
while read -r label kind truth; do
  # Under the sanitizers (KEEL_TEST_INSTRUMENTED=1, 5-20x slower) the SISO loops only.
  if [ -n "${KEEL_TEST_INSTRUMENTED:-}" ] && [[ "$label" == *-mimo-* ]]; then continue; fi
  case "$part" in
    discrete-*) [ "$kind" = d ] && [[ "$label" == *"-${part#discrete-}-"* ]] || continue ;;
  esac
  if [ "$part" = continuous ] && [ "$kind" != c ]; then continue; fi
  f="$tmp/cases/$label.json"
  out="$tmp/out"
  # analyze: the models as given, exact verdict.
  "$keel" analyze "$f" --json --out "$out" > "$tmp/a.json"
  got=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["loops"][0]["stability"]["verdict"])' "$tmp/a.json")
  [ "$got" = "$truth" ] || { echo "$label: analyze says '$got', the truth is '$truth'"; exit 1; }
  n=$((n + 1))
  if [ "$kind" = c ]; then
    # certify of a continuous file samples it: no truth to compare; analyze at h instead must
    # agree with certify's exact verdict of the same sampled loop on the given realization.
    "$keel" certify "$f" --h 0.015625 --json --out "$out" > "$tmp/c.json" || true
    "$keel" analyze "$f" --h 0.015625 --json --out "$out" > "$tmp/a.json"
    python3 - "$tmp/a.json" "$tmp/c.json" "$label" << 'PY'
import json, sys
a, c, label = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3]
sampled = [l for l in a["loops"] if l["loop"] == "discrete"][0]["stability"]["verdict"]
given = c["rows"][0]["verdict"]
assert sampled in (given, "not established"), (label, sampled, given)
PY
    n=$((n + 2))
    continue
  fi
  # certify exits 1 when a loop is not stable.
  set +e
  "$keel" certify "$f" --json --out "$out" > "$tmp/c.json"
  rc=$?
  set -e
  [ "$rc" -eq "$([ "$truth" = stable ] && echo 0 || echo 1)" ] ||
    { echo "$label: certify exit $rc"; exit 1; }
  python3 -c '
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
bad = [r["name"] for r in rows if r["verdict"] != sys.argv[2]]
assert rows and not bad, (sys.argv[3], bad)' "$tmp/c.json" "$truth" "$label"
  n=$((n + 1))
  [ "$truth" = unstable ] || continue
  "$keel" simulate "$f" --json --out "$out" > "$tmp/s.json"
  python3 -c '
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
bad = [(r["form"], r["bits"]) for r in rows if r["stable"] or r["stability"]["verdict"] == "stable"]
assert rows and not bad, (sys.argv[2], bad)' "$tmp/s.json" "$label"
  "$keel" fwl "$f" --json --out "$out" > "$tmp/f.json"
  python3 -c '
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
bad = [(r["form"], r["structure"]) for r in rows
       if r.get("min_stable_word_length") is not None or r.get("certified_stable")]
assert rows and not bad, (sys.argv[2], bad)' "$tmp/f.json" "$label"
  set +e
  "$keel" finite-precision "$f" --json --out "$out" > "$tmp/p.json" 2> "$tmp/p.err"
  rc=$?
  set -e
  if [ "$rc" -eq 0 ]; then
    python3 -c '
import json, sys
forms = json.load(open(sys.argv[1]))["forms"]
bad = [f["name"] for f in forms if f["fixed_point"]["min_stable_word_length"] != -1
       or f["float"]["min_stable_mantissa_bits"] != -1]
assert not bad, (sys.argv[2], bad)' "$tmp/p.json" "$label"
  else
    [ "$rc" -eq 2 ] && grep -q "stab" "$tmp/p.err" ||
      { echo "$label: finite-precision exit $rc: $(cat "$tmp/p.err")"; exit 1; }
  fi
  n=$((n + 3))
done < "$tmp/cases/truth.txt"
echo "boundary_verdict $part: $n keel invocations checked"
