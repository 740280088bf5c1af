#!/usr/bin/env bash
# tier: fast
# test_cli_help.sh — `gearsweep CMD --help` and `CMD -h` for every command that `gearsweep --help`
# lists: exit 0, the command's own synopsis (the same line as in the full usage) on stdout,
# nothing on stderr, even among other (bad) arguments.
set -u
G=${GEARSWEEP:-build/gearsweep}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0 n=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
"$G" --help >"$T/usage" || fail "gearsweep --help exits $?"
cmds=$(sed -n 's/^  \([a-z][a-z]*\) .*/\1/p' "$T/usage")
[ "$(echo "$cmds" | wc -w)" -ge 6 ] || fail "gearsweep --help lists only: $cmds"
for c in $cmds; do
  synopsis=$(grep -m1 "^  $c " "$T/usage" | sed 's/^  //')
  for h in --help -h "--bogus --help" "-o /nonexistent/x -h"; do
    # shellcheck disable=SC2086
    "$G" $c $h >"$T/out" 2>"$T/err"
    rc=$?
    if [ $rc -ne 0 ]; then fail "$c $h: exit $rc ($(head -c 200 "$T/err"))"; continue; fi
    [ -s "$T/err" ] && fail "$c $h: wrote to stderr: $(head -c 200 "$T/err")"
    [ "$(head -1 "$T/out")" = "usage: gearsweep $synopsis" ] || fail "$c $h: first line '$(head -1 "$T/out")'"
    n=$((n + 1))
  done
done
[ -e /nonexistent/x ] && fail "-h created the output directory"
[ $fails -eq 0 ] && echo "PASS: --help and -h of $(echo "$cmds" | wc -w) commands ($n calls): exit 0, own synopsis"
[ $fails -eq 0 ]
