# Sourced by the shell tests of the keel command (case_files.sh, cli_smoke.sh); they set $keel
# (the executable) and $tmp (a scratch folder).
# refused PATTERN OUT ARGS...: `keel ARGS --out OUT` exits 2 with one line on stderr that matches
# PATTERN (grep -E), prints nothing on stdout and writes nothing at OUT.
refused() {
  local pattern=$1 out=$2
  shift 2
  set +e
  "$keel" "$@" --out "$out" > "$tmp/refusal.out" 2> "$tmp/refusal.err"
  local rc=$?
  set -e
  local err
  err=$(cat "$tmp/refusal.err")
  test "$rc" -eq 2 || { echo "keel $*: expected exit 2, got $rc: $err"; exit 1; }
  test "$(wc -l < "$tmp/refusal.err")" -eq 1 || { echo "keel $*: stderr is not one line: $err"; exit 1; }
  grep -qE -- "$pattern" "$tmp/refusal.err" || { echo "keel $*: no '$pattern' in: $err"; exit 1; }
  test ! -e "$out" || { echo "keel $*: wrote $out"; exit 1; }
  test ! -s "$tmp/refusal.out" || { echo "keel $*: printed to stdout"; exit 1; }
}
