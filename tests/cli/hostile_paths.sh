#!/usr/bin/env bash
# Hostile paths (issue 37, "writes outside --out, user data lost"): keel writes only inside --out,
# never follows a symbolic link out of it, never appends to or deletes what it did not write.
# Every refusal: exit 2, one line on stderr naming the path and why, nothing on stdout, the victim
# byte-identical (cmp) and nothing new anywhere in the scratch tree (find -newer: --out, TMPDIR,
# the working directory, the victims). Every run: nothing in the working directory, no lock or
# temporary file left in TMPDIR or --out.
# Usage: hostile_paths.sh KEEL_BINARY PART, PART one of
#   cache     the bench results cache: link out of --out, a user's file, a folder, a hard link,
#             /dev/zero, a FIFO (with and without --fresh); a real keel cache still resumes
#   reports-1 / reports-2 / reports-3   a folder, a symbolic link or a changed file under a
#             report file's name, for every report command (three parts of 4-8 s)
#   out       --out too long, under /proc or /sys, a file, under a file; odd characters work
#   tmp       TMPDIR unset, missing, a file, with odd characters; gnuplot failing, missing,
#             killed; a second run while the first holds the report
set -euo pipefail
limit_seconds=10
[ -z "${KEEL_TEST_INSTRUMENTED:-}" ] || limit_seconds=100
keel=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")  # absolute: runs in another folder
part=${2:-}
case "$part" in cache | reports-1 | reports-2 | reports-3 | out | tmp) ;; *)
  echo "hostile_paths.sh: PART must be cache, reports-1, reports-2, reports-3, out or tmp," \
    "got '$part'" >&2
  exit 2
  ;;
esac
tmp=$(mktemp -d)  # the scratch tree: --out folders, TMPDIR, working directory, victims
log=$(mktemp -d)  # this script's own files (outside the tree that is checked)
bg=
cleanup() {
  if [ -n "$bg" ]; then kill -KILL "$bg" 2> /dev/null || true; fi
  rm -rf "$tmp" "$log"
}
trap cleanup EXIT
mkdir -p "$tmp/cwd" "$tmp/tmpdir"
instrumented=${KEEL_TEST_INSTRUMENTED:-0}
count=0
fail() {
  echo "FAIL: $*"
  exit 1
}
# keel ARGS in the empty working directory $tmp/cwd, with the environment changes in kenv (env's
# arguments: TMPDIR=$tmp/tmpdir unless a test sets others).
kenv=("TMPDIR=$tmp/tmpdir")
k() { (cd "$tmp/cwd" && exec env "${kenv[@]}" "$keel" "$@"); }
# Starts a check: a time stamp that every later change in $tmp is newer than.
stamp() {
  touch "$log/stamp"
  sleep 0.02  # file times have the kernel's tick as resolution
}
# Nothing newer than the stamp in $tmp (a refused run created, changed or deleted nothing).
unchanged() {
  local new
  new=$(find "$tmp" -newer "$log/stamp")
  [ -z "$new" ] || fail "$1: wrote $new"
}
# No lock, temporary or stray file from keel in the working directory or TMPDIR.
clean() {
  [ -z "$(ls -A "$tmp/cwd")" ] || fail "$1: left in the working directory: $(ls -A "$tmp/cwd")"
  [ -z "$(ls -A "$tmp/tmpdir")" ] || fail "$1: left in TMPDIR: $(ls -A "$tmp/tmpdir")"
  local stray
  stray=$(find "$tmp" -name '*.lock' -o -name 'keel-gnuplot-*' -o -name '.*.tmp-*' -o -name '.*.old-*')
  [ -z "$stray" ] || fail "$1: left behind: $stray"
}
# refused PATTERN ARGS...: keel ARGS exits 2 within 10 s and 500 MB of address space with one
# line matching PATTERN (grep -E), prints nothing on stdout and changes nothing in $tmp.
refused() {
  local pattern=$1
  shift
  count=$((count + 1))
  stamp
  set +e
  # Sanitizer builds (KEEL_TEST_INSTRUMENTED=1) reserve terabytes of shadow address space: no
  # ulimit there, and 10x the time.
  (if [ -z "${KEEL_TEST_INSTRUMENTED:-}" ]; then ulimit -v 500000; fi && cd "$tmp/cwd" &&
    exec timeout "${limit_seconds}" env "${kenv[@]}" "$keel" "$@") > "$log/out" 2> "$log/err"
  local rc=$?
  set -e
  local err
  err=$(cat "$log/err")
  [ "$rc" -eq 2 ] || fail "keel $*: expected exit 2, got $rc: $err"
  [ "$(wc -l < "$log/err")" -eq 1 ] || fail "keel $*: stderr is not one line: $err"
  grep -qE -- "$pattern" "$log/err" || fail "keel $*: no '$pattern' in: $err"
  [ ! -s "$log/out" ] || fail "keel $*: printed to stdout"
  unchanged "keel $*"
  clean "keel $*"
}
# ran ARGS...: keel ARGS exits 0 (stderr in $log/err) and leaves nothing behind.
ran() {
  count=$((count + 1))
  set +e
  k "$@" > "$log/out" 2> "$log/err"
  local rc=$?
  set -e
  [ "$rc" -eq 0 ] || fail "keel $*: exit $rc: $(cat "$log/err")"
  clean "keel $*"
}
# Victims: a user's file and folder outside every --out, compared byte for byte afterwards.
printf 'the user'"'"'s own data\n' > "$tmp/victim.txt"
cp "$tmp/victim.txt" "$log/victim.txt"
victim_ok() { cmp -s "$tmp/victim.txt" "$log/victim.txt" || fail "$1: the victim file changed"; }

if [ "$part" = cache ]; then
  name="bench-uh60-nlopt-lbfgs"
  bench=(bench uh60 --solvers nlopt:lbfgs --quiet)
  # A real keel cache: written, then resumed from (6 of 6 entries).
  ran "${bench[@]}" --out "$tmp/real"
  [ -s "$tmp/real/$name.cache.jsonl" ] || fail "no cache"
  [ -f "$tmp/real/$name/report.md" ] || fail "no report"
  ran "${bench[@]}" --out "$tmp/real"
  grep -q "^keel bench: 6 of 6 entries from the results cache" "$log/err" || fail "no resume"
  cp "$tmp/real/$name.cache.jsonl" "$log/real.cache"
  o="$tmp/o"
  mkdir -p "$o"
  cache="$o/$name.cache.jsonl"
  why="^keel: --out: $cache is"
  # A symbolic link to a file outside --out, with and without --fresh.
  ln -s "$tmp/victim.txt" "$cache"
  refused "$why a symbolic link, not a results cache keel wrote \(keel does not follow it\)" \
    "${bench[@]}" --out "$o"
  refused "$why a symbolic link" "${bench[@]}" --fresh --out "$o"
  victim_ok "symbolic link"
  # A link to keel's own cache elsewhere is not followed either.
  rm "$cache"
  ln -s "$tmp/real/$name.cache.jsonl" "$cache"
  refused "$why a symbolic link" "${bench[@]}" --fresh --out "$o"
  cmp -s "$tmp/real/$name.cache.jsonl" "$log/real.cache" || fail "the linked cache changed"
  # A dangling link: its target is not created.
  rm "$cache"
  ln -s "$tmp/created-outside" "$cache"
  refused "$why a symbolic link" "${bench[@]}" --out "$o"
  [ ! -e "$tmp/created-outside" ] || fail "created the link's target"
  # /dev/zero and a FIFO: refused by type at once (no read, no hang).
  rm "$cache"
  ln -s /dev/zero "$cache"
  refused "$why a symbolic link" "${bench[@]}" --out "$o"
  rm "$cache"
  mkfifo "$cache"
  refused "$why a special file" "${bench[@]}" --out "$o"
  refused "$why a special file" "${bench[@]}" --fresh --out "$o"
  # The user's own file at the cache's path, with and without --fresh.
  rm "$cache"
  cp "$tmp/victim.txt" "$cache"
  refused "$why not a results cache keel wrote \(it does not start as one\)" "${bench[@]}" --out "$o"
  refused "$why not a results cache keel wrote" "${bench[@]}" --fresh --out "$o"
  cmp -s "$cache" "$log/victim.txt" || fail "the user's file at the cache path changed"
  # A hard link to the victim.
  rm "$cache"
  ln "$tmp/victim.txt" "$cache"
  refused "$why a file with 2 hard links" "${bench[@]}" --fresh --out "$o"
  victim_ok "hard link"
  # A folder holding a user's file.
  rm "$cache"
  mkdir "$cache"
  cp "$tmp/victim.txt" "$cache/mine.txt"
  refused "$why a folder, not a results cache keel wrote" "${bench[@]}" --fresh --out "$o"
  cmp -s "$cache/mine.txt" "$log/victim.txt" || fail "the user's file in the folder changed"
  # keel's first bytes, then grown to 300 MiB (sparse): refused by size before it is read;
  # --fresh removes it (it starts as keel's) and runs.
  rm -r "$cache"
  printf '{"key":{"case":"uh60"' > "$cache"
  truncate -s 300M "$cache"
  refused "$cache has 314572800 bytes, more than 256 MiB" "${bench[@]}" --out "$o"
  ran "${bench[@]}" --fresh --out "$o"
  [ "$(stat -c %s "$cache")" -lt 100000 ] || fail "--fresh kept the oversized cache"
  rm -r "$o"
  # --out itself a symbolic link to a folder is the user's choice: keel's cache there resumes.
  ln -s "$tmp/real" "$tmp/real-link"
  ran "${bench[@]}" --out "$tmp/real-link"
  grep -q "^keel bench: 6 of 6 entries from the results cache" "$log/err" || fail "no resume"
  victim_ok cache
fi

if [ "$part" = reports-1 ] || [ "$part" = reports-2 ] || [ "$part" = reports-3 ]; then
  # One real report per command, then under the name of one of its files (the first *.md its
  # .keel-report lists): a folder holding a user's file, a symbolic link to the victim, a file
  # with other bytes. Each rerun is refused and changes nothing.
  if [ "$part" = reports-1 ]; then
    commands=("uh60" "analyze uh60" "certify uh60" "realize uh60 --objective psi --solver nlopt:lbfgs")
    [ "$instrumented" = 1 ] || commands+=("fwl uh60" "finite-precision")
  elif [ "$part" = reports-2 ]; then
    commands=("quadrotor simulate --t-end 1" "fwl uh60 --h 0.01")
    [ "$instrumented" = 1 ] ||
      commands+=("bench uh60 --solvers nlopt:lbfgs --quiet" "quadrotor tune --solvers nlopt:slsqp --starts 0")
    [ "$instrumented" = 1 ] || commands+=("nyquist --t-end 2")
  else  # the slowest two: their real runs take 2-4 s (one of them in sanitizer builds)
    commands=("delay --delays 0")
    [ "$instrumented" = 1 ] || commands+=("simulate")
  fi
  for c in "${commands[@]}"; do
    o="$tmp/out-${c// /_}"
    # shellcheck disable=SC2086  # the command's words
    ran $c --out "$o"
    dir=$(find "$o" -mindepth 1 -maxdepth 1 -type d)
    [ -f "$dir/.keel-report" ] || fail "$c: no report folder in $o"
    file=$(cut -f1 "$dir/.keel-report" | grep '\.md$' | head -1)
    [ -n "$file" ] || fail "$c: no Markdown page listed in $dir/.keel-report"
    cp "$dir/$file" "$log/page"
    rm "$dir/$file"
    mkdir "$dir/$file"
    cp "$tmp/victim.txt" "$dir/$file/mine.txt"
    # shellcheck disable=SC2086
    refused "^keel: $dir: holds $file, which is a folder where keel wrote a file; move it away or choose another --out$" \
      $c --out "$o"
    cmp -s "$dir/$file/mine.txt" "$log/victim.txt" || fail "$c: the user's file in $file changed"
    rm -r "${dir:?}/$file"
    ln -s "$tmp/victim.txt" "$dir/$file"
    # shellcheck disable=SC2086
    refused "^keel: $dir: holds $file, which is a symbolic link where keel wrote a file" $c --out "$o"
    victim_ok "$c"
    rm "$dir/$file"
    { cat "$log/page"; echo "my own notes"; } > "$dir/$file"
    # shellcheck disable=SC2086
    refused "^keel: $dir: holds $file, which changed since keel wrote it" $c --out "$o"
    grep -q "^my own notes$" "$dir/$file" || fail "$c: the edited page changed"
  done
fi

if [ "$part" = out ]; then
  long="$tmp"
  for _ in $(seq 1 24); do long="$long/$(printf 'd%.0s' $(seq 1 199))"; done
  refused "^keel: --out: the report folder's path has [0-9]+ characters, more than 3840 \(PATH_MAX 4096" \
    analyze uh60 --out "$long"
  refused "^keel: --out: the report folder's path has" bench uh60 --solvers nlopt:lbfgs --out "$long"
  refused "^keel: --out: a folder name in .* has 300 characters, more than NAME_MAX 255" \
    fwl uh60 --out "$tmp/$(printf 'n%.0s' $(seq 1 300))"
  refused "^keel: --out: /proc/keel-no-such is on the kernel's proc file system" \
    analyze uh60 --out /proc/keel-no-such
  refused "^keel: --out: /proc/self is on the kernel's proc file system" certify uh60 --out /proc/self
  refused "^keel: --out: /sys/kernel is on the kernel's sysfs file system" fwl uh60 --out /sys/kernel
  refused "is on the kernel's sysfs file system" bench uh60 --solvers nlopt:lbfgs --out /sys/keel
  refused "^keel: $tmp/victim.txt: cannot write a report there \(Not a directory\)" \
    analyze uh60 --out "$tmp/victim.txt"
  refused "^keel: $tmp/victim.txt/sub: cannot write a report there \(Not a directory\)" \
    bench uh60 --solvers nlopt:lbfgs --out "$tmp/victim.txt/sub"
  victim_ok "--out a file"
  # An apostrophe, a space, '$' and a backquote in --out: written, with the plots.
  odd="$tmp/it's a \$HOME \`x\` out"
  ran quadrotor simulate --t-end 1 --out "$odd"
  [ -s "$odd/quadrotor-simulate/attitudes.png" ] || fail "no plot under $odd"
  [ ! -e "$odd/quadrotor-simulate/plots-missing.txt" ] || fail "plots missing under $odd"
fi

if [ "$part" = tmp ]; then
  plotting=(quadrotor simulate --t-end 1)
  # TMPDIR a file, missing, unset, with odd characters: the run works, draws its plots, and
  # leaves nothing in the working directory or TMPDIR.
  cp "$tmp/victim.txt" "$tmp/tmpdir-file"
  odd_tmp="$tmp/it's \$T m\`p\`"
  mkdir -p "$odd_tmp"
  for t in "TMPDIR=$tmp/tmpdir-file" "TMPDIR=$tmp/no-such-folder" "-u TMPDIR" "TMPDIR=$odd_tmp"; do
    o="$tmp/out-tmp-$count"
    if [ "$t" = "-u TMPDIR" ]; then kenv=(-u TMPDIR); else kenv=("$t"); fi
    ran "${plotting[@]}" --out "$o"
    kenv=("TMPDIR=$tmp/tmpdir")
    [ -s "$o/quadrotor-simulate/rotors.png" ] || fail "TMPDIR $t: no plot"
    [ ! -e "$o/quadrotor-simulate/plots-missing.txt" ] || fail "TMPDIR $t: plots missing"
    [ -z "$(ls -A "$odd_tmp")" ] || fail "TMPDIR $t: left $(ls -A "$odd_tmp")"
  done
  rmdir "$odd_tmp"
  cmp -s "$tmp/tmpdir-file" "$log/victim.txt" || fail "the TMPDIR file changed"
  [ ! -e "$tmp/no-such-folder" ] || fail "created the missing TMPDIR"
  # gnuplot failing, missing, killed: the work is kept (exit 0, report written without the
  # plots), with the reason on stderr and in the report.
  fake="$tmp/fake-bin"
  mkdir -p "$fake"
  # shellcheck disable=SC2016  # $1 is the fake's argument
  printf '#!/bin/sh\necho "fake gnuplot: cannot draw $1" >&2\nexit 3\n' > "$fake/gnuplot"
  chmod +x "$fake/gnuplot"
  o="$tmp/out-fail"
  kenv=("TMPDIR=$tmp/tmpdir" "PATH=$fake")
  ran "${plotting[@]}" --out "$o"
  page="$o/quadrotor-simulate"
  grep -q "^keel: warning: plots .* not drawn: gnuplot exited with status 3: fake gnuplot: cannot draw plots.gp$" \
    "$log/err" || fail "gnuplot failure: $(cat "$log/err")"
  grep -q "gnuplot exited with status 3: fake gnuplot: cannot draw plots.gp" "$page/plots-missing.txt"
  grep -q "^> \*\*Plots not drawn.\*\* .*status 3" "$page/report.md" || fail "no note in report.md"
  [ -s "$page/nonlinear.csv" ] || fail "the work was thrown away"
  [ -s "$page/plots.gp" ] || fail "the plot script was thrown away"
  [ ! -e "$page/attitudes.png" ] || fail "a plot from a failed gnuplot"
  kenv=("TMPDIR=$tmp/tmpdir" "PATH=$tmp/no-bin")
  ran "${plotting[@]}" --out "$tmp/out-none"
  grep -q "not drawn: cannot run gnuplot (No such file or directory)$" "$log/err" ||
    fail "no gnuplot: $(cat "$log/err")"
  printf '#!/bin/sh\nkill -9 $$\n' > "$fake/gnuplot"
  kenv=("TMPDIR=$tmp/tmpdir" "PATH=$fake")
  ran "${plotting[@]}" --out "$tmp/out-killed"
  grep -q "not drawn: gnuplot was killed by signal 9$" "$log/err" || fail "killed: $(cat "$log/err")"
  # A second run into a report folder while the first holds it (its gnuplot waits for a file):
  # refused at once; the first finishes, and nothing is left of the lock.
  printf '#!/bin/sh\n%s "%s/started"\nwhile [ ! -e "%s/go" ]; do %s 0.05; done\nexit 0\n' \
    "$(command -v touch)" "$log" "$log" "$(command -v sleep)" > "$fake/gnuplot"
  (cd "$tmp/cwd" && env TMPDIR="$tmp/tmpdir" PATH="$fake" "$keel" "${plotting[@]}" \
    --out "$tmp/out-held" > "$log/bg.out" 2> "$log/bg.err") &
  bg=$!
  for _ in $(seq 1 600); do [ -e "$log/started" ] && break; sleep 0.05; done
  [ -e "$log/started" ] || fail "the first run did not reach gnuplot"
  count=$((count + 1))
  set +e
  k "${plotting[@]}" --out "$tmp/out-held" > "$log/out" 2> "$log/err"
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "second run: exit $rc"
  grep -q "^keel: $tmp/out-held/quadrotor-simulate: another keel run is writing this report now" \
    "$log/err" || fail "second run: $(cat "$log/err")"
  kenv=("TMPDIR=$tmp/tmpdir")
  touch "$log/go"
  wait "$bg" || fail "the first run failed: $(cat "$log/bg.err")"
  bg=
  [ -s "$tmp/out-held/quadrotor-simulate/report.md" ] || fail "the first run wrote no report"
  clean "after the held run"
  ran "${plotting[@]}" --out "$tmp/out-held"  # released: the same folder again
fi

echo "hostile_paths.sh $part: $count keel invocations"
