#!/bin/sh
# bench_lyapunov.sh — what the Lyapunov exponents cost against the job's integration.
#
# Builds build/bench_lyapunov (scripts/bench_lyapunov.c) and, for three cases — defaults
# at 1500 r/min (chaotic), defaults at 1000 r/min, and b_b = 0, τ = 0 at 800 r/min
# (periodic) — integrates the same span after a settled start with the job's integrator
# (integ_run, no observers), the generic integrator alone (k = 0), λ₁ (k = 1) and the full
# spectrum (k = 10).  Instruction counts come from callgrind (one run per case × variant,
# only the measured integration collected: they do not depend on the machine's load);
# wall times are medians of --reps runs in one process, beside them.
# Writes results/bench/lyapunov.csv and prints it.
#
# Usage: scripts/bench_lyapunov.sh [--reps N] [--tangent-atol A]
set -eu
cd "$(dirname "$0")/.."
reps=5
extra=""
while [ $# -gt 0 ]; do
  case $1 in
    --reps) reps=$2; shift 2 ;;
    --tangent-atol) extra="--tangent-atol $2"; shift 2 ;;
    *) echo "usage: scripts/bench_lyapunov.sh [--reps N] [--tangent-atol A]" >&2; exit 2 ;;
  esac
done
make -s build/bench_lyapunov
mkdir -p results/bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# case name, then bench_lyapunov arguments
cases="chaotic_1500|--set speed_rpm=1500 --periods 10 --settle 8
defaults_1000|--periods 10 --settle 8
periodic_800_bb0|--set bearing_clearance_um=0 --set torque_fluct=0 --set speed_rpm=800 --periods 400 --settle 200"

echo "$cases" | while IFS='|' read -r name args; do
  # shellcheck disable=SC2086
  build/bench_lyapunov --reps "$reps" --case "$name" $args $extra | tail -n +2 >"$tmp/wall_$name.csv"
  for v in job state k=1 k=10; do
    # shellcheck disable=SC2086
    valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$tmp/cg.out" \
      build/bench_lyapunov --reps 1 --case "$name" --only "$v" $args $extra >/dev/null 2>"$tmp/cg.err"
    ir=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$tmp/cg.err")
    echo "$name,$v,$ir" >>"$tmp/ir.csv"
  done
done

/usr/bin/python3 - "$tmp" results/bench/lyapunov.csv <<'PY'
import csv, sys, os
tmp, out = sys.argv[1], sys.argv[2]
ir = {}
for row in csv.reader(open(os.path.join(tmp, "ir.csv"))):
    ir[(row[0], row[1])] = int(row[2])
cols = ["case", "variant", "periods", "wall_median_s", "wall_over_job", "steps", "rejected", "rhs_evals",
        "rhs_over_job", "switches", "lambda_1", "lambda_1_err"]
rows = []
for f in sorted(os.listdir(tmp)):
    if f.startswith("wall_"):
        rows += [dict(zip(cols, r)) for r in csv.reader(open(os.path.join(tmp, f)))]
with open(out, "w", newline="") as fh:
    w = csv.writer(fh)
    w.writerow(["case", "variant", "periods", "instructions", "instr_over_job", "wall_median_s", "wall_over_job",
                "steps", "rejected", "rhs_evals", "rhs_over_job", "located_switches", "lambda_1", "lambda_1_err"])
    for r in rows:
        n = ir[(r["case"], r["variant"])]
        base = ir[(r["case"], "job")]
        w.writerow([r["case"], r["variant"], r["periods"], n, "%.3f" % (n / base), r["wall_median_s"],
                    r["wall_over_job"], r["steps"], r["rejected"], r["rhs_evals"], r["rhs_over_job"], r["switches"],
                    r["lambda_1"], r["lambda_1_err"]])
print(open(out).read(), end="")
PY
