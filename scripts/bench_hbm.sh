#!/bin/sh
# bench_hbm.sh — harmonic balance vs brute-force time integration (benchmark).
#
# The periodic response over 400–4000 r/min with b_b = 0, τ = 0: `gearsweep hbm`
# (arc-length continuation, H harmonics) against `gearsweep run` at 10 r/min steps
# (transient = auto, 32 mesh periods per window, all cores).  Prints both wall times, their
# ratio and the largest relative difference of y_p p2p on the stable period-1 parts: the
# run sweep's p2p interpolated (local cubic through 4 neighbours, all period 1) to each
# stable HB point.  Each command is run REPS times (default 3) and its shortest wall time
# is kept: the machine is shared, and the minimum is the least disturbed measurement.
# Writes results/bench/hbm.csv.  Usage: scripts/bench_hbm.sh [H [REPS]]
set -eu
cd "$(dirname "$0")/.."
H=${1:-16}
REPS=${2:-3}
make -s
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cat >"$out/run.ini" <<INI
[model]
torque_fluct = 0
bearing_clearance_um = 0
[run]
transient = auto
record_periods = 32
[sweep]
speed_rpm = 400:4000:10
INI
now() { date +%s.%N; }
best() { /usr/bin/python3 -c "import sys; print(min(float(x) for x in sys.argv[1:]))" "$@"; }
hb_times="" run_times=""
i=0
while [ "$i" -lt "$REPS" ]; do
    t0=$(now)
    build/gearsweep hbm --set torque_fluct=0 --set bearing_clearance_um=0 --set harmonics="$H" \
        --set from=400 --set to=4000 -o "$out/hbm" --force >/dev/null
    t1=$(now)
    rm -rf "$out/run"
    build/gearsweep run "$out/run.ini" -o "$out/run" --quiet >/dev/null
    t2=$(now)
    hb_times="$hb_times $(awk "BEGIN { print $t1 - $t0 }")"
    run_times="$run_times $(awk "BEGIN { print $t2 - $t1 }")"
    i=$((i + 1))
done
# shellcheck disable=SC2086
t_hb=$(best $hb_times)
# shellcheck disable=SC2086
t_run=$(best $run_times)
mkdir -p results/bench
/usr/bin/python3 - "$out" "$H" "$t_hb" "$t_run" "$REPS" <<'PY'
import csv, sys
import numpy as np
out, H, t_hb, t_run, reps = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
hb = list(csv.DictReader(open(f"{out}/hbm/frf.csv")))
rs = list(csv.DictReader(open(f"{out}/run/summary.csv")))
n = np.array([float(r["speed_rpm"]) for r in rs])
p = np.array([float(r["y_p_p2p_um"]) for r in rs])
per = np.array([int(r["period"]) if r["period"].lstrip("-").isdigit() else 0 for r in rs])
worst, at, used = 0.0, None, 0
for r in hb:
    if r["stable"] != "1":
        continue
    x = float(r["speed_rpm"])
    i = int(np.searchsorted(n, x))
    lo = max(0, min(i - 2, len(n) - 4))
    idx = np.arange(lo, lo + 4)
    if np.any(per[idx] != 1):
        continue
    # Lagrange cubic through the four neighbours
    v = 0.0
    for a in idx:
        w = 1.0
        for b in idx:
            if b != a:
                w *= (x - n[b]) / (n[a] - n[b])
        v += w * p[a]
    d = abs(float(r["y_p_p2p_um"]) - v) / v
    used += 1
    if d > worst:
        worst, at = d, x
print(f"hbm  H = {H}: {len(hb)} points, {t_hb:.3f} s wall (best of {reps})")
print(f"run  10 r/min steps: {len(rs)} jobs, {t_run:.2f} s wall (best of {reps})")
print(f"speed-up {t_run / t_hb:.1f}x; largest |y_p p2p difference| / p2p on {used} stable points: {worst:.2e} at {at} r/min")
with open("results/bench/hbm.csv", "w") as f:
    f.write("harmonics,hbm_points,hbm_wall_s,run_jobs,run_wall_s,speedup,max_rel_diff,at_rpm,compared_points,reps\n")
    f.write(f"{H},{len(hb)},{t_hb:.3f},{len(rs)},{t_run:.3f},{t_run / t_hb:.2f},{worst:.3e},{at},{used},{reps}\n")
PY
