#!/bin/sh
# bench_shoot.sh — what shooting costs (results/bench/shoot.csv, shoot_range.csv).
#
# 1. One Newton iteration against one period's integration (build/bench_shoot,
#    scripts/bench_shoot.c), in callgrind instructions of the measured part only (they do
#    not depend on the machine's load): b_b = 0, τ = 0 at 800 r/min (single shooting over
#    the mesh period) and the defaults at 600 r/min (9 segments over the shaft period).
#    The per-iteration cost is the Newton measurement over its count of period maps with
#    monodromy; its floor is about 1 + n = 11 periods' integration (ten tangent columns).
# 2. The 700–1100 r/min range at b_b = 0, τ = 0 with its period doublings located, three
#    ways, in CPU seconds (user + system, one thread): `shoot` (continuation, bifurcations
#    to 1e-3 r/min), the brute-force `run` at 0.1 r/min that resolves the same points to its
#    step (continuation up, transient = auto, lean protocol), and `hbm` with H = 64.
#    --quick: step 1 r/min for the brute force (its CPU time scaled by 10 in the row
#    `run_0.1_scaled`).
# Usage: scripts/bench_shoot.sh [--quick]
set -eu
cd "$(dirname "$0")/.."
quick=0
[ "${1:-}" = "--quick" ] && quick=1
make -s build/gearsweep build/bench_shoot
mkdir -p results/bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# 1. instructions
out=results/bench/shoot.csv
echo "case,variant,instructions,evaluations,steps,segments,max_multiplier,per_evaluation_over_period" >"$out"
for c in "bb0_800|--set bearing_clearance_um=0 --set torque_fluct=0 --set speed_rpm=800" \
         "defaults_600|--set speed_rpm=600"; do
  name=${c%%|*} args=${c#*|}
  period_ir=""
  for v in period newton; do
    # shellcheck disable=SC2086
    valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$tmp/cg.out" \
      build/bench_shoot --reps 1 --only "$v" --case "$name" $args >"$tmp/row.csv" 2>"$tmp/vg.log"
    ir=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$tmp/vg.log")
    row=$(tail -n 1 "$tmp/row.csv")
    evals=$(echo "$row" | cut -d, -f4)
    rest=$(echo "$row" | cut -d, -f4-)
    if [ "$v" = period ]; then
      period_ir=$ir
      echo "$name,$v,$ir,$rest," >>"$out"
    else
      echo "$name,$v,$ir,$rest,$(awk -v a="$ir" -v e="$evals" -v p="$period_ir" 'BEGIN { printf "%.2f", a / e / p }')" >>"$out"
    fi
  done
done
cat "$out"

# 2. the range three ways, CPU seconds
cpu() { # command… → "user+sys" seconds of it
  /usr/bin/time -f "%U %S" -o "$tmp/time" "$@" >"$tmp/cmd.log" 2>&1 || { cat "$tmp/cmd.log" >&2; return 1; }
  awk '{ printf "%.2f", $1 + $2 }' "$tmp/time"
}
step=0.1
[ "$quick" -eq 1 ] && step=1
cat >"$tmp/bf.ini" <<EOF
[model]
bearing_clearance_um = 0
torque_fluct = 0
[run]
continuation = up
transient = auto
t_end = 1
record_periods = 16
lyapunov = 0
[sweep]
speed_rpm = 700:1100:$step
EOF
range=results/bench/shoot_range.csv
echo "method,cpu_s,points,doublings_r_min" >"$range"
t=$(cpu build/gearsweep shoot -j 1 --set bearing_clearance_um=0 --set torque_fluct=0 --set speed_rpm=700 \
    --set from=700 --set to=1100 --set locate_tol=1e-3 -o "$tmp/shoot")
pts=$(($(wc -l <"$tmp/shoot/branch.csv") - 1))
pds=$(awk -F, 'NR > 1 && $4 == "pd" { printf "%s%.4f", n++ ? " " : "", $5 }' "$tmp/shoot/bifurcations.csv")
echo "shoot,$t,$pts,$pds" >>"$range"
t=$(cpu build/gearsweep run "$tmp/bf.ini" -o "$tmp/bf" -j 1 --quiet)
jobs=$(($(wc -l <"$tmp/bf/summary.csv") - 1))
# the brute force's period changes (period 1 → other and back), at the step's midpoint
pcs=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "period") c = i; next }
      { p = ($c == "1"); if (NR > 2 && p != last) printf "%s%.2f", n++ ? " " : "", (v + $2) / 2; last = p; v = $2 }' \
      "$tmp/bf/summary.csv")
echo "run_$step,$t,$jobs,$pcs" >>"$range"
[ "$quick" -eq 1 ] && echo "run_0.1_scaled,$(awk -v t="$t" 'BEGIN { printf "%.2f", 10 * t }'),$((jobs * 10 - 9))," >>"$range"
t=$(cpu build/gearsweep hbm --set bearing_clearance_um=0 --set torque_fluct=0 --set harmonics=64 \
    --set hbm.from=700 --set hbm.to=1100 -o "$tmp/hbm")
pts=$(($(wc -l <"$tmp/hbm/frf.csv") - 1))
hpd=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "bifurcation") b = i; if ($i == "bifurcation_at") a = i }; next }
      $b == "pd" { printf "%s%.4f", n++ ? " " : "", $a }' "$tmp/hbm/frf.csv")
echo "hbm_H64,$t,$pts,$hpd" >>"$range"
cat "$range"
