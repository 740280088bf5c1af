# sweep_common.inc — shared set-up of the tests/test_sweep_*.sh CLI tests (sourced, not run).
set -u
G=${GEARSWEEP:-build/gearsweep}
case "$G" in /*) ;; *) G="$PWD/$G" ;; esac
T=$(mktemp -d /tmp/gs_sweep_test.XXXXXX)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
ok() { echo "ok: $*"; }
same() { # same FILE... in two directories: byte-identical
  local a=$1 b=$2; shift 2
  for f in "$@"; do cmp -s "$a/$f" "$b/$f" || fail "$a/$f and $b/$f differ"; done
}
# A tiny sweep: τ = 0 makes the common period the mesh period (1.3 ms at 1000 r/min), so a
# job is a few hundredths of a second even under ASan.
tiny_spec() { # tiny_spec FILE [extra [run] lines]
  {
    printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 60\nrecord_periods = 10\n'
    [ $# -gt 1 ] && printf '%s\n' "${@:2}"
    printf '[sweep]\nspeed_rpm = 800:1300:100\nbearing_clearance_um = 0, 20\n'
  } > "$1"
}
NUMPY=/usr/bin/python3   # the Debian Python that `make test` gives python3-numpy
have_numpy() { [ -x "$NUMPY" ] && "$NUMPY" -c 'import numpy' 2>/dev/null; }
# expect_refused NAME PATTERN CMD...: CMD exits 2 with PATTERN (fixed text) in its stderr
# (kept in $T/err, its stdout in $T/out)
expect_refused() {
  local name=$1 pat=$2; shift 2
  "$@" > "$T/out" 2> "$T/err"; local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2 ($(head -c 400 "$T/err"))"
  grep -qF -- "$pat" "$T/err" || fail "$name: message lacks '$pat': $(head -c 400 "$T/err")"
}
# basins_spec FILE SPEEDS [basins]-LINES...: a tiny sweep over SPEEDS with a [basins] section
basins_spec() {
  {
    printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 60\nrecord_periods = 10\n'
    printf '[sweep]\nspeed_rpm = %s\n[basins]\n' "$2"
    printf '%s\n' "${@:3}"
  } > "$1"
}
