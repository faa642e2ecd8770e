#!/usr/bin/env bash
# `mpirun -np 2 keel bench` (benchmarks/bench_mpi.hpp): the report of the distributed run equals
# that of the single-process run, timings aside; the results cache works under mpirun (a rerun
# takes everything from it, a partial cache is completed without solving cached entries again);
# a bad argument, or a failure on rank 1 alone, gives one error line, a non-zero status, no report
# and no hanging rank; SIGINT to rank 0 stops every rank with status 130 and the rerun resumes.
# Compared: results.json byte for byte (it holds no timing field); results.csv without its
# wall_time_s and evaluation_time_s columns; report.md without its timing lines (the header rows
# "jobs" and "total time", the closing "Total time" line) and with its time columns masked (median
# time of the solver tables, the wall-time profile columns, the scaling table's times);
# profiles.csv without its wall_time_s rows. The PNGs are not compared. The comparison is checked
# to catch a changed record.
# Usage: bench_mpi.sh KEEL_BINARY [MPIEXEC [PART]]; PART: report (steps 1-5), faults (steps 1 and
# 6-8) or all (the default); ctest runs the two parts as two tests.
set -euo pipefail
keel=$1
mpiexec=${2:-mpirun}
part=${3:-all}
case "$part" in report | faults | all) ;; *)
  echo "bench_mpi.sh: PART must be report, faults or all, got '$part'" >&2
  exit 2
  ;;
esac
work=$(mktemp -d)
pid=
cleanup() {
  if [ -n "$pid" ]; then kill -KILL "$pid" 2> /dev/null || true; fi
  [ -n "${KEEL_KEEP_WORK:-}" ] || rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  exit 1
}

# Open MPI on one machine, possibly as root in a container without network: shared memory
# between the ranks (self,vader), no cross-memory attach (often blocked in containers).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none
mpi=("$mpiexec" -q --oversubscribe -np 2)
# Min-Psi only, quick solves far inside their time limit (deterministic records).
# --repetitions 5: entries long enough (a few ms) for both ranks to get some.
name=bench-uh60-ceres-bfgs+ceres-lbfgs+ceres-ncg+nlopt-lbfgs  # the report folders name the solvers kept
slow_name=bench-uh60-nlopt-bobyqa+nlopt-cobyla+nlopt-mma
args=(bench uh60 --solvers nlopt:lbfgs,ceres:lbfgs,ceres:bfgs,ceres:ncg --repetitions 5 --jobs 1
  --quiet)

# What must agree between two reports (directories $1 and $2); prints what differs.
csv_cut() {  # results.csv without the timing columns (found by name in the header)
  local cols
  cols=$(head -1 "$1" | tr ',' '\n' | grep -nvxE 'wall_time_s|evaluation_time_s' | cut -d: -f1 |
    paste -sd,)
  cut -d, -f"$cols" "$1"
}
md_cut() {  # report.md without the timing lines, the time columns of its tables masked
  awk -F'|' -v OFS='|' '
    /^\| (jobs \(threads\)|total time) \|/ || /^Total time of the run/ { next }
    /^\| / && !/^\|---/ {
      if ($0 ~ /median time of successes/) { lo = 6; hi = 6 }         # solver tables
      else if ($0 ~ /^\| solver \| time: 1 /) { lo = 3; hi = 6 }     # profile table
      else if ($0 ~ /^\| controller order \|/) { lo = 5; hi = 6 }     # scaling table
      else if (!in_table) { lo = 0; hi = -1 }
      for (k = lo; k <= hi; ++k) $k = " T "
      in_table = 1; print; next
    }
    /^\|---/ { print; next }
    { in_table = 0; lo = 0; hi = -1; print }' "$1"
}
same_report() {
  cmp "$1/results.json" "$2/results.json" || return 1
  diff <(csv_cut "$1/results.csv") <(csv_cut "$2/results.csv") > /dev/null || {
    echo "results.csv differs"
    return 1
  }
  diff <(md_cut "$1/report.md") <(md_cut "$2/report.md") || {
    echo "report.md differs"
    return 1
  }
  diff <(grep -v '^wall_time_s,' "$1/profiles.csv") <(grep -v '^wall_time_s,' "$2/profiles.csv") ||
    {
      echo "profiles.csv differs"
      return 1
    }
}

# 1. Reference: single process (MPI build, no launcher: no MPI at all).
"$keel" "${args[@]}" --out "$work/single" > "$work/single.out"
total=$(sed -n 's/^bench uh60: \([0-9]*\) entries.*/\1/p' "$work/single.out")
[ -n "$total" ] && [ "$total" -ge 20 ] || fail "single run: no entry count in $(cat "$work/single.out")"
single="$work/single/$name"
! grep -q '"status": "max_time"' "$single/results.json" || fail "a solve hit its time limit"
grep -q '"mpi_ranks": 1' "$single/timings.json" || fail "single run: no mpi_ranks 1 in timings.json"

if [ "$part" != faults ]; then
# 2. Two ranks: same report, one summary line, nothing else on stdout or stderr.
timeout 300 "${mpi[@]}" "$keel" "${args[@]}" --out "$work/mpi" > "$work/mpi.out" 2> "$work/mpi.err" ||
  fail "mpirun -np 2: exit status $? ($(cat "$work/mpi.err"))"
grep -q "^bench uh60: $total entries, .* x 2 MPI ranks$" "$work/mpi.out" ||
  fail "mpirun -np 2: summary: $(cat "$work/mpi.out")"
[ "$(wc -l < "$work/mpi.out")" -eq 2 ] || fail "mpirun -np 2: stdout: $(cat "$work/mpi.out")"
[ ! -s "$work/mpi.err" ] || fail "mpirun -np 2: stderr: $(cat "$work/mpi.err")"
dist="$work/mpi/$name"
grep -q '"mpi_ranks": 2' "$dist/timings.json" || fail "no mpi_ranks 2 in timings.json"
same_report "$single" "$dist" || fail "the 2-rank report differs from the single-process one"
# Both ranks solved entries (timings.json says which rank solved each record).
grep -q '"mpi_rank": 1' "$dist/timings.json" || fail "rank 1 solved no entry"
grep -q '"mpi_rank": 0' "$dist/timings.json" || fail "rank 0 solved no entry"
cache="$work/mpi/$name.cache.jsonl"
[ "$(grep -c . "$cache")" -eq "$total" ] || fail "cache: $(grep -c . "$cache") lines, expected $total"

# 3. The comparison catches a changed record (here one iteration count).
cp -r "$dist" "$work/changed"
sed -i '0,/"iterations": [0-9]*/s//"iterations": 999999/' "$work/changed/results.json"
! cmp -s "$dist/results.json" "$work/changed/results.json" || fail "the edit changed nothing"
! same_report "$single" "$work/changed" > /dev/null 2>&1 || fail "a changed record went unnoticed"
cp "$dist/results.json" "$work/changed/results.json"
sed -i '2s/,converged,/,failed,/' "$work/changed/results.csv"
! same_report "$single" "$work/changed" > /dev/null 2>&1 || fail "a changed CSV row went unnoticed"

# 4. Rerun under mpirun: every entry from the cache (rank 0 reads it), nothing solved or
# appended, same report.
timeout 300 "${mpi[@]}" "$keel" "${args[@]}" --out "$work/mpi" > /dev/null 2> "$work/again.err" ||
  fail "cached rerun: exit status $?"
grep -qx "keel bench: $total of $total entries from the results cache $cache (--fresh to redo them)" \
  "$work/again.err" || fail "cached rerun: $(cat "$work/again.err")"
[ "$(grep -c . "$cache")" -eq "$total" ] || fail "cached rerun appended to the cache"
same_report "$single" "$dist" || fail "the cached 2-rank report differs"

# 5. A partial cache: the kept entries are not solved again by any rank (each solve appends one
# line, so the cache ends with exactly one line per entry), the rest are, same report.
keep=$((total / 2))
head -n "$keep" "$cache" > "$work/half" && mv "$work/half" "$cache"
timeout 300 "${mpi[@]}" "$keel" "${args[@]}" --out "$work/mpi" > /dev/null 2> "$work/half.err" ||
  fail "partial-cache rerun: exit status $?"
grep -q "^keel bench: $keep of $total entries from the results cache" "$work/half.err" ||
  fail "partial-cache rerun: $(cat "$work/half.err")"
[ "$(grep -c . "$cache")" -eq "$total" ] || fail "partial-cache rerun: $(grep -c . "$cache") lines"
same_report "$single" "$dist" || fail "the resumed 2-rank report differs"

fi

if [ "$part" != report ]; then
# 6. A bad argument: one error line (from rank 0), non-zero status, no output, no hang.
set +e
timeout 60 "${mpi[@]}" "$keel" bench no-such-suite --out "$work/bad" > "$work/bad.out" 2> "$work/bad.err"
rc=$?
set -e
[ "$rc" -ne 124 ] || fail "bad suite: mpirun hung"
[ "$rc" -ne 0 ] || fail "bad suite: exit status 0"
[ "$(grep -c . "$work/bad.err")" -eq 1 ] && grep -q "^keel: bench: unknown suite 'no-such-suite'" "$work/bad.err" ||
  fail "bad suite: stderr: $(cat "$work/bad.err")"
[ ! -s "$work/bad.out" ] && [ ! -e "$work/bad" ] || fail "bad suite: output written"

# 7. A failure on rank 1 only (an MPMD launch where rank 1 has other solvers, so other entries):
# one line naming the rank, non-zero status, no report, no hang.
set +e
odd=(bench uh60 --solvers nlopt:lbfgs --repetitions 5 --jobs 1 --quiet --out "$work/odd")
timeout 60 "$mpiexec" -q --oversubscribe -np 1 "$keel" "${args[@]}" --out "$work/odd" : \
  -np 1 "$keel" "${odd[@]}" > "$work/odd.out" 2> "$work/odd.err"
rc=$?
set -e
[ "$rc" -ne 124 ] || fail "rank-1 failure: mpirun hung"
[ "$rc" -ne 0 ] || fail "rank-1 failure: exit status 0"
[ "$(grep -c . "$work/odd.err")" -eq 1 ] &&
  grep -q "^keel: rank 1: error: bench: this rank built 6 entries, rank 0 built $total" \
    "$work/odd.err" || fail "rank-1 failure: stderr: $(cat "$work/odd.err")"
[ ! -e "$work/odd/bench-uh60-nlopt-lbfgs" ] || fail "rank-1 failure: a report was written"

# 8. SIGINT to rank 0 during a run (three derivative-free or MMA solvers: 48 entries, the min-Psi
# ones in milliseconds, then max-r_s solves of up to a second, about 4.6 s of work in all: long
# enough to interrupt after the first few): the running entries finish into the cache, status 130
# from every rank, one line, no report; the rerun under mpirun resumes every cached entry.
run="$work/int"
icache="$run/$slow_name.cache.jsonl"
slow=(bench uh60 --solvers nlopt:mma,nlopt:bobyqa,nlopt:cobyla --jobs 1 --quiet --out "$run")
"${mpi[@]}" "$keel" "${slow[@]}" > "$work/int.out" 2> "$work/int.err" &
pid=$!
rank0=
for _ in $(seq 1 3000); do
  if [ -z "$rank0" ]; then
    for stat in /proc/[0-9]*/stat; do  # the children of mpirun (no procps needed)
      read -r c _ _ ppid _ < "$stat" 2> /dev/null || continue
      [ "$ppid" = "$pid" ] || continue
      if tr '\0' '\n' < "/proc/$c/environ" 2> /dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=0'; then
        rank0=$c
      fi
    done
  fi
  if [ -n "$rank0" ] && [ -f "$icache" ] && [ "$(grep -c . "$icache")" -ge 3 ]; then break; fi
  kill -0 "$pid" 2> /dev/null || fail "interrupt: the run ended before it could be interrupted"
  sleep 0.02
done
[ -n "$rank0" ] || fail "interrupt: rank 0 not found among the children of mpirun"
kill -INT "$rank0"
timeout 120 tail --pid="$pid" -f /dev/null || fail "interrupt: still running 120 s after SIGINT"
set +e
wait "$pid"
rc=$?
set -e
pid=
[ "$rc" -eq 130 ] || fail "interrupt: exit status $rc, expected 130 ($(cat "$work/int.err"))"
[ "$(grep -c . "$work/int.err")" -eq 1 ] || fail "interrupt: stderr: $(cat "$work/int.err")"
kept=$(sed -n 's/^keel bench: interrupted after \([0-9]*\) of \([0-9]*\) entries; no report.*/\1/p' \
  "$work/int.err")
[ -n "$kept" ] && [ "$kept" -eq "$(grep -c . "$icache")" ] ||
  fail "interrupt: '$(cat "$work/int.err")' against $(grep -c . "$icache") cached lines"
[ ! -e "$run/$slow_name" ] || fail "interrupt: a report was written"
timeout 300 "${mpi[@]}" "$keel" "${slow[@]}" > /dev/null 2> "$work/resume.err" ||
  fail "interrupt: resume: exit status $?"
grep -q "^keel bench: $kept of [0-9]* entries from the results cache" "$work/resume.err" ||
  fail "interrupt: resume: $(cat "$work/resume.err")"
[ -s "$run/$slow_name/results.json" ] || fail "interrupt: resume wrote no report"

fi

case "$part" in
  report) echo "bench_mpi (report): $total entries; 2-rank report equals the single-process one;" \
    "cached and half-cached reruns equal" ;;
  faults) echo "bench_mpi (faults): bad suite and rank-1 failure: one line, non-zero status;" \
    "SIGINT to rank 0 after $kept entries: status 130, resumed" ;;
  *) echo "bench_mpi: $total entries; 2-rank report equals the single-process one; cached and" \
    "half-cached reruns equal; bad suite and rank-1 failure: one line, non-zero status;" \
    "SIGINT to rank 0 after $kept entries: status 130, resumed" ;;
esac
