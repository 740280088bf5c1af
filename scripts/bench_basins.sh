#!/usr/bin/env bash
# bench_basins.sh — basin fractions converge, and what a basin sweep costs: writes
# results/bench/basins.csv and prints it.
#
# At 900 r/min (model defaults, the protocol of sweeps/basin_fractions.ini, its box of
# starting states) two independent samples of random starts — N1 with seed 1 and N2 with
# seed 2 — are run with -j 2 and grouped by `gearsweep attractors`.  The attractors of the
# two runs are paired by y_p p2p (within 1 %; ids are numbered by first appearance, which
# differs between samples), and the fractions of each pair must agree within 3 combined
# standard errors, |f1 − f2| ≤ 3 √(se1² + se2²); an attractor found by one run only counts
# with fraction 0 in the other; the exit status is 1 when a pair disagrees
# (tests/test_basins_convergence.sh runs it so).  The CSV holds per attractor and run: starts,
# fraction, standard error, and per run the wall time and jobs/s (1-minute load average
# before each run beside them: the machine is shared).
#
# Usage: scripts/bench_basins.sh [--n1 N] [--n2 N] [--csv FILE] [--keep] [--from DIR] [--lyapunov K]
#   defaults: --n1 200 --n2 800 --csv results/bench/basins.csv
#   --from DIR: analyse the runs a --keep run left in DIR again, without running them
#   --lyapunov K: the runs with lyapunov = K instead of the protocol's (default 1).  0 for
#     the test: the attractors are grouped by period and y_p p2p, and at 900 r/min the λ₁
#     test of a long transient (about 17 shaft periods past its start, 1.1 s) never comes before
#     t_end = 1 s, so λ₁ changes no window and no attractor — it only costs a sixth of
#     each start's time.
set -euo pipefail
cd "$(dirname "$0")/.."

n1=200 n2=800 csv=results/bench/basins.csv keep=0 from= lyapunov=
while [ $# -gt 0 ]; do
  case $1 in
    --n1) n1=$2; shift 2 ;;
    --n2) n2=$2; shift 2 ;;
    --csv) csv=$2; shift 2 ;;
    --keep) keep=1; shift ;;
    --from) from=$2; shift 2 ;;
    --lyapunov) lyapunov=$2; shift 2 ;;
    *) echo "usage: scripts/bench_basins.sh [--n1 N] [--n2 N] [--csv FILE] [--keep] [--from DIR] [--lyapunov K]" >&2; exit 2 ;;
  esac
done
for n in "$n1" "$n2"; do
  case $n in ''|*[!0-9]*|0) echo "bench_basins: --n1/--n2 need a positive integer" >&2; exit 2 ;; esac
done
case $lyapunov in ''|[0-9]|10) ;; *) echo "bench_basins: --lyapunov needs 0 … 10" >&2; exit 2 ;; esac
py=/usr/bin/python3
[ -x "$py" ] || py=python3
# GEARSWEEP: another build of the program (the test suite's sanitizer pass); else this tree's
if [ -n "${GEARSWEEP:-}" ]; then
  G=$GEARSWEEP
  case "$G" in /*) ;; *) G="$PWD/$G" ;; esac
else
  make -s -j2 build/gearsweep
  G=$PWD/build/gearsweep
fi
if [ -n "$from" ]; then
  T=$from
else
  T=$(mktemp -d /tmp/gs_bench_basins.XXXXXX)
  [ $keep = 1 ] && echo "bench_basins: runs kept in $T" || trap 'rm -rf "$T"' EXIT
fi

for k in 1 2; do
  [ -n "$from" ] && break
  n=$([ $k = 1 ] && echo "$n1" || echo "$n2")
  sed -e "s/^speed_rpm = .*/speed_rpm = 900/" -e "s/^random = .*/random = $n/" -e "s/^seed = .*/seed = $k/" \
    ${lyapunov:+-e "s/^\[run\]\$/[run]\nlyapunov = $lyapunov/"} sweeps/basin_fractions.ini > "$T/s$k.ini"
  grep -q "^random = $n$" "$T/s$k.ini" && grep -q "^seed = $k$" "$T/s$k.ini" || { echo "bench_basins: spec edit failed" >&2; exit 1; }
  [ -z "$lyapunov" ] || grep -q "^lyapunov = $lyapunov$" "$T/s$k.ini" || { echo "bench_basins: spec edit failed" >&2; exit 1; }
  cut -d' ' -f1 /proc/loadavg > "$T/load$k"
  t0=$(date +%s.%N)
  "$G" run "$T/s$k.ini" -o "$T/r$k" -j 2 --quiet
  t1=$(date +%s.%N)
  echo "$t0 $t1" > "$T/time$k"
  "$G" attractors "$T/r$k" > "$T/a$k.txt"
done

"$py" - "$T" "$csv" <<'EOF'
import csv, math, os, sys
T, out = sys.argv[1], sys.argv[2]
runs = []
for k in (1, 2):
    t0, t1 = (float(v) for v in open(os.path.join(T, "time%d" % k)).read().split())
    rows = list(csv.DictReader(open(os.path.join(T, "r%d" % k, "attractors.csv"))))
    n = sum(int(r["jobs"]) for r in rows)
    runs.append(dict(k=k, rows=rows, n=n, wall=t1 - t0, load=open(os.path.join(T, "load%d" % k)).read().strip()))
lines = [["run", "seed", "starts", "attractor", "period", "y_p_p2p_um", "jobs", "fraction", "fraction_se",
          "wall_s", "jobs_per_s", "load1"]]
for r in runs:
    for a in r["rows"]:
        lines.append(["n%d" % r["k"], r["k"], r["n"], a["attractor"], a["period"], a["y_p_p2p_um"], a["jobs"],
                      a["fraction"], a["fraction_se"], "%.1f" % r["wall"], "%.3f" % (r["n"] / r["wall"]), r["load"]])
ok = True
# pairs by y_p p2p (unsettled rows, attractor -1, pair with each other)
def key(a):
    return "unsettled" if int(a["attractor"]) < 0 else float(a["y_p_p2p_um"])
pairs, left = [], list(runs[1]["rows"])
for a in runs[0]["rows"]:
    m = next((b for b in left if (key(a) == key(b) == "unsettled") or (key(a) != "unsettled" and key(b) != "unsettled"
              and abs(key(a) - key(b)) <= 0.01 * max(key(a), key(b)))), None)
    if m is not None:
        left.remove(m)
    pairs.append((a, m))
pairs += [(None, b) for b in left]
for a, b in pairs:
    f1, s1 = (float(a["fraction"]), float(a["fraction_se"])) if a else (0.0, 0.0)
    f2, s2 = (float(b["fraction"]), float(b["fraction_se"])) if b else (0.0, 0.0)
    lim = 3 * math.sqrt(s1 * s1 + s2 * s2)
    agree = abs(f1 - f2) <= lim and a is not None and b is not None
    ok &= agree
    name = key(a or b)
    print("%s: %.4f ± %.4f (N = %d) vs %.4f ± %.4f (N = %d): |Δ| = %.4f, 3σ = %.4f: %s"
          % ("unsettled" if name == "unsettled" else "y_p p2p %.2f um" % name, f1, s1, runs[0]["n"], f2, s2,
             runs[1]["n"], abs(f1 - f2), lim, "agree" if agree else "DISAGREE"))
for r in runs:
    print("run N = %d: %.1f s wall, %.2f jobs/s on -j 2 (load %s before)" % (r["n"], r["wall"], r["n"] / r["wall"],
                                                                            r["load"]))
os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
with open(out, "w", newline="") as f:
    csv.writer(f).writerows(lines)
print("wrote", out)
sys.exit(0 if ok else 1)
EOF
