#!/usr/bin/env bash
# bench_tol.sh — what the solver tolerances cost and give over a sweep: writes
# results/bench/tolerance.csv and prints it.
#
# sweeps/speed.ini (the overnight configuration: transient = auto, defaults) thinned to 73
# speeds (400–4000 r/min step 50), run with -j 2 at
#   default      rtol 1e-8, atol_um = 0 (the scaled absolute tolerance, sweeps/README.md, "Integration")
#   rtol_1e-6    rtol 1e-6, atol_um = 0
#   uniform      rtol 1e-8, atol_um = 1e-6 (one absolute tolerance of 1e-12 m for every coordinate)
# each --reps times in an order rotated from repeat to repeat (medians of wall and CPU time),
# and once at rtol 1e-10 (atol_um = 0) as the reference.  Per configuration: wall and CPU
# medians, total steps (deterministic), and over the jobs that are periodic in both it and
# the reference with the same period, the median and largest relative difference of every
# p2p and mean (y_p z_p y_g z_g x delta_y) from the reference, and of p2p(y_p), p2p(z_p).
#
# Usage: scripts/bench_tol.sh [--reps N] [--csv FILE] [--speeds A:B:S]
set -euo pipefail
cd "$(dirname "$0")/.."

reps=3 csv=results/bench/tolerance.csv speeds=400:4000:50
while [ $# -gt 0 ]; do
  case $1 in
    --reps) reps=$2; shift 2 ;;
    --csv) csv=$2; shift 2 ;;
    --speeds) speeds=$2; shift 2 ;;
    *) echo "usage: scripts/bench_tol.sh [--reps N] [--csv FILE] [--speeds A:B:S]" >&2; exit 2 ;;
  esac
done
case $reps in ''|*[!0-9]*|0) echo "bench_tol: --reps needs a positive integer" >&2; exit 2 ;; esac

make -s
gs=build/gearsweep
tmp=$(mktemp -d "${TMPDIR:-/tmp}/gearsweep-benchtol.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

# mkspec NAME RTOL ATOL_UM: speed.ini with the speed axis and the two tolerance keys set
mkspec() {
  awk -v speeds="$speeds" -v rtol="$2" -v atol="$3" '
    function flush() { if (insec == "[run]" && !done) { print "rtol = " rtol; print "atol_um = " atol; done = 1 } }
    /^[ \t]*\[/ { flush(); insec = $1; print; next }
    insec == "[sweep]" && $0 ~ /^[ \t]*speed_rpm[ \t]*=/ { print "speed_rpm = " speeds; next }
    insec == "[run]" && $0 ~ /^[ \t]*(rtol|atol_um)[ \t]*=/ { next }
    { print }
    END { flush() }
  ' sweeps/speed.ini > "$tmp/$1.ini"
  "$gs" expand "$tmp/$1.ini" > /dev/null 2>&1 || { echo "bench_tol: gearsweep expand $tmp/$1.ini failed" >&2; exit 1; }
}
mkspec default 1e-8 0
mkspec rtol_1e-6 1e-6 0
mkspec uniform 1e-8 1e-6
mkspec reference 1e-10 0

runs=$tmp/runs.csv
echo "config,rep,wall_s,cpu_s,load1" > "$runs"
one() {  # one NAME REP
  local dir=$tmp/$1_r$2 l1 t0 t1
  read -r l1 _ < /proc/loadavg
  t0=$(date +%s.%N)
  /usr/bin/time -f "%U %S" -o "$dir.cpu" "$gs" run "$tmp/$1.ini" -o "$dir" -j 2 --quiet 2>"$dir.err" \
    || { cat "$dir.err" >&2; echo "bench_tol: run $1 failed" >&2; exit 1; }
  t1=$(date +%s.%N)
  echo "$1,$2,$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }'),$(awk '{ printf "%.3f", $1 + $2 }' "$dir.cpu"),$l1" >> "$runs"
  echo "bench_tol: $1 rep $2 done" >&2
}
one reference 0
configs=(default rtol_1e-6 uniform)
for ((r = 0; r < reps; r++)); do
  for ((i = 0; i < ${#configs[@]}; i++)); do one "${configs[$(((i + r) % ${#configs[@]}))]}" "$r"; done
done

mkdir -p "$(dirname "$csv")"
/usr/bin/python3 - "$tmp" "$csv" "$speeds" <<'EOF'
import csv, statistics, sys
tmp, out, speeds = sys.argv[1:4]
runs = list(csv.DictReader(open(f"{tmp}/runs.csv")))
obs = ["y_p", "z_p", "y_g", "z_g", "x", "delta_y"]
def summary(name, rep):
    return {r["job"]: r for r in csv.DictReader(open(f"{tmp}/{name}_r{rep}/summary.csv"))}
ref = summary("reference", 0)
def periodic(r):
    return r["status"] == "ok" and r["period"].isdigit()
rows = []
for name in ["reference", "default", "rtol_1e-6", "uniform"]:
    rr = [r for r in runs if r["config"] == name]
    s = summary(name, 0)
    steps = sum(int(r["steps"]) for r in s.values())
    wall = statistics.median(float(r["wall_s"]) for r in rr)
    cpu = statistics.median(float(r["cpu_s"]) for r in rr)
    jobs = [j for j in s if periodic(s[j]) and periodic(ref[j]) and s[j]["period"] == ref[j]["period"]]
    def rel(col):
        return [abs(float(s[j][col]) - float(ref[j][col])) / abs(float(ref[j][col])) for j in jobs
                if float(ref[j][col]) != 0.0]
    every = [e for o in obs for st in ("p2p", "mean") for e in rel(f"{o}_{st}_um")]
    yp, zp = rel("y_p_p2p_um"), rel("z_p_p2p_um")
    med = lambda v: statistics.median(v) if v else float("nan")
    mx = lambda v: max(v) if v else float("nan")
    rows.append(dict(config=name, rtol=open(f"{tmp}/{name}.ini").read().split("rtol = ")[1].split()[0],
                     atol_um=open(f"{tmp}/{name}.ini").read().split("atol_um = ")[1].split()[0],
                     jobs=len(s), reps=len(rr), wall_median_s=f"{wall:.2f}", cpu_median_s=f"{cpu:.2f}",
                     steps=steps, periodic_jobs_compared=len(jobs),
                     all_rel_diff_median=f"{med(every):.2e}", all_rel_diff_max=f"{mx(every):.2e}",
                     p2p_yp_rel_diff_median=f"{med(yp):.2e}", p2p_yp_rel_diff_max=f"{mx(yp):.2e}",
                     p2p_zp_rel_diff_median=f"{med(zp):.2e}", p2p_zp_rel_diff_max=f"{mx(zp):.2e}",
                     load1=statistics.median(float(r["load1"]) for r in rr), speeds=speeds))
with open(out, "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
for r in rows:
    print(", ".join(f"{k} {v}" for k, v in r.items()))
EOF
