#!/usr/bin/env bash
# `keel bench` interrupted mid-run: SIGINT and then SIGKILL while entries are being
# solved must leave no report folder (and no half-written one), only the results cache; the rerun
# resumes from the cache, skips the finished entries and writes a results.json byte-identical to
# that of an uninterrupted run (which also checks determinism across --jobs 1 and 2, and after
# --fresh).
# Usage: bench_interrupt.sh KEEL_BINARY
set -euo pipefail
keel=$1
work=$(mktemp -d)
pid=
cleanup() {
  if [ -n "$pid" ]; then kill -KILL "$pid" 2>/dev/null || true; fi
  [ -n "${KEEL_KEEP_WORK:-}" ] || rm -rf "$work"
}
trap cleanup EXIT
# Min-Psi only (none of these solvers is in the uh60 max-r_R list): quick solves that finish far
# inside their time limit, so that the records are deterministic.
name=bench-uh60-ceres-bfgs+ceres-lbfgs+ceres-ncg+nlopt-lbfgs  # the report folder names the solvers kept
args=(bench uh60 --solvers nlopt:lbfgs,ceres:lbfgs,ceres:bfgs,ceres:ncg --repetitions 5 --quiet)
fail() {
  echo "FAIL: $*"
  exit 1
}
lines() { if [ -f "$1" ]; then grep -c . "$1" || true; else echo 0; fi; }

# Reference: one uninterrupted run on 2 threads.
"$keel" "${args[@]}" --jobs 2 --out "$work/ref" > "$work/ref.out"
total=$(sed -n 's/^bench uh60: \([0-9]*\) entries.*/\1/p' "$work/ref.out")
[ -n "$total" ] && [ "$total" -ge 20 ] || fail "reference run: no entry count in $(cat "$work/ref.out")"
ref="$work/ref/$name/results.json"
[ -s "$ref" ] || fail "reference run wrote no results.json"
! grep -q '"status": "max_time"' "$ref" || fail "a reference solve hit its time limit (not deterministic)"

run="$work/run"
cache="$run/$name.cache.jsonl"
# Starts a run in the background and waits until the cache holds at least $1 records.
start_and_wait() {
  "$keel" "${args[@]}" --jobs 1 --out "$run" 2> "$work/bg.err" &
  pid=$!
  for _ in $(seq 1 15000); do
    if [ "$(lines "$cache")" -ge "$1" ]; then return 0; fi
    kill -0 "$pid" 2>/dev/null || fail "the run ended before it could be interrupted"
    sleep 0.02
  done
  fail "no $1 cached records after 300 s"
}
no_report() {
  [ ! -e "$run/$name" ] || fail "$1: a report folder exists"
  leftovers=$(find "$run" -mindepth 1 -maxdepth 1 ! -name "$name.cache.jsonl")
  [ -z "$leftovers" ] || fail "$1: left behind: $leftovers"
}

# 1. SIGINT: the running entry finishes into the cache, exit status 130, no report.
start_and_wait 3
kill -INT "$pid"
set +e
wait "$pid"
rc=$?
set -e
pid=
[ "$rc" -eq 130 ] || fail "SIGINT: exit status $rc, expected 130"
grep -q "rerun the same command to resume" "$work/bg.err" || fail "SIGINT: no resume hint"
no_report SIGINT
k1=$(lines "$cache")
[ "$k1" -lt "$total" ] || fail "SIGINT: all $total entries done before the interrupt"

# 2. SIGKILL (no handler runs): the cache keeps what was flushed, still no report.
start_and_wait $((k1 + 2))
kill -KILL "$pid"
wait "$pid" 2>/dev/null || true
pid=
no_report SIGKILL
k2=$(lines "$cache")
[ "$k2" -lt "$total" ] || fail "SIGKILL: all $total entries done before the kill"

# 3. Resume: at least the k2 - 1 records before a possibly torn last line come from the cache.
"$keel" "${args[@]}" --jobs 2 --out "$run" > "$work/resume.out" 2> "$work/resume.err" ||
  fail "resume: exit status $?"
resumed=$(sed -n 's/^keel bench: \([0-9]*\) of \([0-9]*\) entries from the results cache.*/\1/p' \
  "$work/resume.err")
[ -n "$resumed" ] && [ "$resumed" -ge $((k2 - 1)) ] && [ "$resumed" -lt "$total" ] ||
  fail "resume: resumed '$resumed' entries, expected >= $((k2 - 1)) of $total"
cmp "$ref" "$run/$name/results.json" || fail "resumed results.json differs from the reference"
[ -s "$run/$name/report.md" ] && [ -s "$run/$name/timings.json" ] ||
  fail "resume: report incomplete"

# 4. Everything cached: nothing solved, same bytes; --fresh solves again, same bytes.
"$keel" "${args[@]}" --jobs 1 --out "$run" > /dev/null 2> "$work/again.err"
grep -q "^keel bench: $total of $total entries from the results cache" "$work/again.err" ||
  fail "second rerun: $(cat "$work/again.err")"
cmp "$ref" "$run/$name/results.json" || fail "cached results.json differs"
"$keel" "${args[@]}" --jobs 1 --fresh --out "$run" > /dev/null 2> "$work/fresh.err"
! grep -q "results cache" "$work/fresh.err" || fail "--fresh still used the cache"
cmp "$ref" "$run/$name/results.json" || fail "--fresh --jobs 1 results.json differs"
echo "bench_interrupt: $total entries; SIGINT after $k1, SIGKILL after $k2, resumed $resumed; results.json identical"
