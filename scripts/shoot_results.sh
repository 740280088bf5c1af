#!/bin/sh
# shoot_results.sh — the shipped results of `gearsweep shoot` in results/shoot/ (README.md
# there), each from its brute-force run and its shoot run, with their wall times:
#   cascade      b_b = 0, τ = 0, 880–960 r/min: the period-1 branch, branch switching two
#                levels deep (period 2, 4), over a 0.25 r/min `run` sweep's dots
#                → cascade_bb0.png, cascade_bb0.csv, cascade_bb0_bifurcations.csv, _branches.csv
#   curves_bb0   sweeps/shoot_curves_bb0.ini over sweeps/speed_backlash_bb0.ini's dynamics
#                → curves_bb0.png, curves_bb0.csv (bifurcation_curves.csv)
#   curves       the same at the model's defaults (shoot_curves.ini, speed_backlash.ini)
#                → curves_defaults.png, curves_defaults.csv
# Usage: scripts/shoot_results.sh [-j N] [-w WORKDIR] [cascade] [curves_bb0] [curves]
#   (default: all three, WORKDIR out/shoot_results, -j 2)
set -eu
cd "$(dirname "$0")/.."
threads=2 work=out/shoot_results
while [ $# -gt 0 ]; do
  case $1 in
    -j) threads=$2; shift 2 ;;
    -w) work=$2; shift 2 ;;
    *) break ;;
  esac
done
what=${*:-cascade curves_bb0 curves}
py=/usr/bin/python3
make -s build/gearsweep
mkdir -p "$work" results/shoot
timed() { # label, command…
  label=$1
  shift
  t0=$(date +%s)
  "$@"
  echo "shoot_results.sh: $label took $(($(date +%s) - t0)) s of wall time"
}
for w in $what; do
  case $w in
  cascade)
    cat >"$work/cascade_bf.ini" <<INI
[model]
bearing_clearance_um = 0
torque_fluct = 0
[run]
transient = auto
t_end = 1
record_periods = 16
continuation = up
lyapunov = 0
[sweep]
speed_rpm = 880:960:0.25
INI
    timed "the cascade's run" build/gearsweep run "$work/cascade_bf.ini" -o "$work/cascade_bf" -j "$threads" --quiet
    timed "the cascade's shoot" build/gearsweep shoot --set bearing_clearance_um=0 --set torque_fluct=0 \
      --set speed_rpm=880 --set from=880 --set to=960 --set step=1 --set doublings=2 -j "$threads" \
      -o "$work/cascade" --force
    $py scripts/plot.py bifurcation "$work/cascade_bf" --branches "$work/cascade" --dot-size 1.5 \
      -o results/shoot/cascade_bb0.png --size 10x6 --dpi 100
    cp "$work/cascade/cascade.csv" results/shoot/cascade_bb0.csv
    cp "$work/cascade/bifurcations.csv" results/shoot/cascade_bb0_bifurcations.csv
    cp "$work/cascade/branches.csv" results/shoot/cascade_bb0_branches.csv
    ;;
  curves_bb0 | curves)
    suffix=$([ "$w" = curves_bb0 ] && echo _bb0 || echo "")
    name=$([ "$w" = curves_bb0 ] && echo bb0 || echo defaults)
    timed "$w's map (run)" build/gearsweep run "sweeps/speed_backlash$suffix.ini" -o "$work/map$suffix" \
      -j "$threads" --quiet
    timed "$w's curves (shoot)" build/gearsweep shoot "sweeps/shoot_curves$suffix.ini" -j "$threads" \
      -o "$work/curves$suffix" --force || echo "shoot_results.sh: a slice stopped short (above); the curves drawn"
    $py scripts/plot.py curves "$work/curves$suffix" --map "$work/map$suffix" -o "results/shoot/curves_$name.png" \
      --size 11x6 --dpi 100
    cp "$work/curves$suffix/bifurcation_curves.csv" "results/shoot/curves_$name.csv"
    ;;
  *) echo "usage: scripts/shoot_results.sh [-j N] [-w WORKDIR] [cascade] [curves_bb0] [curves]" >&2; exit 2 ;;
  esac
done
