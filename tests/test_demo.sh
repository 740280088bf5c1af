#!/usr/bin/env bash
# tier: slow, threads=2
# `make demo`'s run (scripts/demo.sh: sweeps/demo.ini, 290 jobs, about 80 s of CPU on 2 cores)
# into a temporary directory, then tests/demo_check.py on what it printed and drew: the
# ranges table (on the defaults a chaotic range covers 1500 r/min, a periodic one 500 r/min,
# on both branches; the table agrees with summary.csv), the two PNG paths, and both figures
# read back.  The check must also fail: on the same log with the chaotic ranges taken out.
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${GEARSWEEP:-build/gearsweep}
case "$bin" in /*) ;; *) bin="$PWD/$bin" ;; esac
cd "$root" || exit 1
py=${GS_PLOT_PYTHON:-/usr/bin/python3}
if ! [ -x "$py" ] || ! "$py" -c 'import numpy, matplotlib' 2>/dev/null; then
  echo "FAIL: $py cannot import numpy and matplotlib (make test-deps installs them)"; exit 1
fi
[ -x "$bin" ] || { echo "FAIL: $bin not built (make)"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
out=$tmp/demo
fails=0
t0=$SECONDS
if scripts/demo.sh "$bin" "$out" > "$tmp/demo.log" 2>&1; then
  echo "PASS: scripts/demo.sh exits 0 ($((SECONDS - t0)) s)"
else
  echo "FAIL: scripts/demo.sh exited $?"; tail -20 "$tmp/demo.log" | sed 's/^/    /'; exit 1
fi
grep -q '^gearsweep run: [0-9]*/290 done .*ETA' "$tmp/demo.log" &&
  echo "PASS: the run's progress is shown (jobs done of 290, time left)" ||
  { echo "FAIL: no progress line 'gearsweep run: N/290 done … ETA' in the demo's output"; fails=$((fails + 1)); }
"$py" tests/demo_check.py "$tmp/demo.log" "$out" "$tmp" || fails=$((fails + 1))
# the check can fail: the same log without its chaotic ranges
grep -v '  chaotic  ' "$tmp/demo.log" > "$tmp/tampered.log"
if "$py" tests/demo_check.py "$tmp/tampered.log" "$out" "$tmp" > "$tmp/tampered.out" 2>&1; then
  echo "FAIL: demo_check.py passes a table without chaotic ranges"; fails=$((fails + 1))
else
  echo "PASS: demo_check.py fails on a table without chaotic ranges ($(grep -c '^FAIL' "$tmp/tampered.out") checks)"
fi
[ "$fails" -eq 0 ]
