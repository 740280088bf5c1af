#!/usr/bin/env bash
# tier: fast
# -o DIR: missing parents are made (like mkdir -p); a path through a file is refused with
# a message naming it and exit 1, and nothing else is written.
set -u
G=${GEARSWEEP:-build/gearsweep}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
pass=0 fail=0
check() { if eval "$2"; then echo "ok: $1"; pass=$((pass + 1)); else echo "FAIL: $1"; fail=$((fail + 1)); fi; }
short=(--set t_end=0.02 --set record_from=0.01)
"$G" sim "${short[@]}" -o "$T/a/b/c" >/dev/null 2>&1
check "sim -o makes missing parents" '[ -s "$T/a/b/c/summary.csv" ]'
touch "$T/file"
"$G" sim "${short[@]}" -o "$T/file/x" >/dev/null 2>"$T/err"; rc=$?
check "sim -o through a file: exit 1" '[ $rc -eq 1 ]'
check "sim -o through a file: message names it" 'grep -q "$T/file/x: cannot create" "$T/err"'
echo "output dirs: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
