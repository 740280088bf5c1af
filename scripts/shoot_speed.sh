#!/bin/sh
# shoot_speed.sh — the overnight speed diagrams with their branches of periodic orbits
# (results/speed/, results/shoot/README.md).
#
# From a brute-force run over speed with continuation = both (sweeps/speed_both.ini or
# speed_both_bb0.ini, RUNDIR) it takes each periodic window of the up branch — a run of at
# least MIN speeds of one detected period — and its middle job as a start (its final state
# in the journal, its period from summary.csv), follows every start's branch over the
# run's range both ways by shooting with branch switching at the doublings (so the
# periodic windows' orbits are continued as unstable orbits through the chaotic ranges),
# and draws the diagram with the branches over the dots.
#
# Usage: scripts/shoot_speed.sh RUNDIR OUTDIR NAME [MIN]
#   writes OUTDIR/ (the shoot run) and results/speed/branches_y_p_NAME.png; prints the
#   wall time of the shoot run.  Through the chaotic ranges a branch can fold back and forth
#   for hundreds of points, so the run has budgets (environment):
#     MAX_POINTS  points per direction of each branch (default 300)
#     DOUBLINGS   levels of branch switching at the doublings (default 0: the windows'
#                 own branches only; each level adds a branch per doubling)
#     BUDGET      seconds of wall time (default: none); when they are up the shoot run is
#                 sent SIGTERM, every branch ends at its next point and what was found is
#                 drawn (branches.csv's end says "interrupted")
#   Bifurcations are located to 0.01 r/min.  Example (defaults; 2 cores):
#     build/gearsweep run sweeps/speed_both.ini -o out/speed_both
#     scripts/shoot_speed.sh out/speed_both out/shoot_speed defaults
set -eu
cd "$(dirname "$0")/.."
[ $# -ge 3 ] || { echo "usage: scripts/shoot_speed.sh RUNDIR OUTDIR NAME [MIN]" >&2; exit 2; }
run=$1 out=$2 name=$3 min=${4:-10}
max_points=${MAX_POINTS:-300} doublings=${DOUBLINGS:-0} budget=${BUDGET:-}
case $budget in *[!0-9]*) echo "shoot_speed.sh: BUDGET=$budget: whole seconds" >&2; exit 2 ;; esac
limit=${budget:+timeout -s TERM $budget}
py=/usr/bin/python3
[ -f "$run/summary.csv" ] || { echo "shoot_speed.sh: $run/summary.csv: not a finished run" >&2; exit 2; }
# the middle job of each periodic window of the up branch, largest windows first (at most 12)
jobs=$("$py" - "$run/summary.csv" "$min" <<'PY'
import csv, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r.get("direction", "up") == "up" and r["status"] == "ok"]
rows.sort(key=lambda r: float(r["speed_rpm"]))
windows, start = [], 0
for i in range(1, len(rows) + 1):
    if i == len(rows) or rows[i]["period"] != rows[start]["period"]:
        p = rows[start]["period"]
        if p.isdigit() and int(p) >= 1 and i - start >= int(sys.argv[2]):
            windows.append((i - start, rows[(start + i) // 2]["job"]))
        start = i
windows.sort(key=lambda w: -w[0])
print(" ".join("--job %s" % j for _, j in windows[:12]))
PY
)
[ -n "$jobs" ] || { echo "shoot_speed.sh: no periodic window of $min speeds in $run" >&2; exit 1; }
lo=$("$py" -c "import csv,sys; v=[float(r['speed_rpm']) for r in csv.DictReader(open(sys.argv[1]))]; print('%g %g' % (min(v), max(v)))" "$run/summary.csv")
from=${lo% *} to=${lo#* }
echo "shoot_speed.sh: starts $jobs over $from–$to r/min"
t0=$(date +%s)
rc=0
# shellcheck disable=SC2086
$limit build/gearsweep shoot --from "$run" $jobs --direction up --set from="$from" --set to="$to" \
  --set doublings="$doublings" --set max_points="$max_points" --set locate_tol=0.01 -j 2 -o "$out" --force || rc=$?
case $rc in
  0) ;;
  124 | 130) echo "shoot_speed.sh: the budget of $budget s is used up; drawing what was found" ;;
  1) echo "shoot_speed.sh: some branch stopped short (see above); drawing what was found" ;;
  *) echo "shoot_speed.sh: gearsweep shoot exited $rc" >&2; exit 1 ;;
esac
echo "shoot_speed.sh: shoot took $(($(date +%s) - t0)) s"
"$py" scripts/plot.py bifurcation "$run" --branches "$out" --where direction=up --dot-size 1 \
  -o "results/speed/branches_y_p_$name.png" --size 12x6 --dpi 110
