#!/usr/bin/env bash
# demo.sh — what `make demo` does once the program is built: run sweeps/demo.ini into
# OUT_DIR (its progress as `gearsweep run` prints it: jobs done, total, time left), print
# the speed ranges of each continuation branch by dynamics verdict and period (with λ₁ and
# y_p's p2p over each), then draw the bifurcation diagram of y_p with λ₁ under it and the
# p2p amplitude curves, and print the two figures' paths.  Says what it does at each step.
# Usage: scripts/demo.sh GEARSWEEP OUT_DIR     (OUT_DIR is replaced)
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: scripts/demo.sh GEARSWEEP OUT_DIR" >&2; exit 2; }
bin=$1 out=$2
root=$(cd "$(dirname "$0")/.." && pwd)
spec=sweeps/demo.ini
cd "$root"
[ -x "$bin" ] || { echo "demo.sh: $bin: not built (make)" >&2; exit 2; }
jobs=$("$bin" expand "$spec" 2>&1 >/dev/null | sed -n 's/^gearsweep expand: \([0-9]*\) jobs.*/\1/p')
echo "== demo: running $spec into $out — the defaults at ${jobs:-?} speeds from 400 to 4000 r/min, each continued" \
     "up and down, with λ₁ and the dynamics verdict of every job (progress below)"
rm -rf "$out"
"$bin" run "$spec" -o "$out"
echo
echo "== $out/summary.csv: speed ranges of each continuation branch by dynamics verdict and detected period," \
     "with λ₁ and y_p's p2p over each range"
scripts/summary_table.py --ranges "$out/summary.csv"
echo
echo "== demo: drawing the bifurcation diagram of y_p with λ₁ under it, and the p2p amplitude curves" \
     "(scripts/plot.py; make plot RUN=$out draws every figure)"
/usr/bin/python3 scripts/plot.py bifurcation "$out" --lyapunov --size 12x7
/usr/bin/python3 scripts/plot.py amplitude "$out" --size 12x5
