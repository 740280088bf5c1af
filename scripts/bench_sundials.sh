#!/usr/bin/env bash
# bench_sundials.sh — what the SUNDIALS build and the engine cost per job, against the plain-C
# floor and against XPPAUT; one command for the whole table (scripts/bench.sh --sundials).
#
# One job: b_b = 0, 1000 r/min, 0–3 s from rest, window 2.95–3 s (bench_sim's case bb0),
# at the floor's weights (the uniform atol_um = 1e-6, as plain DP5 in scripts/bench_sim.c
# uses them) and at the defaults (per-coordinate tolerances), run by
#   debian    the engine on Debian's SUNDIALS (build/debian-sundials/bench_sim)
#   optimised the engine on make sundials' build (build/bench_sim)
#   floor     plain Dormand–Prince 5(4) in C (bench_sim --only floor)
# each in a process of its own (bench_sim --only: one uncounted job, then the measured
# one), the three in an order rotated from repeat to repeat, --reps repeats; medians of the
# job's wall and CPU time, and ratios of the medians.  Unless --no-callgrind, the measured
# job's instructions under valgrind --tool=callgrind (one run each: they do not depend on
# the load).
#
# The peer (unless --no-peer): XPPAUT (Debian's xppaut, installed if missing) on the same
# job at the floor's weights — the model file from bench_sim --xppaut, methods cvode and
# 5dp, tol 1e-8, atol 1e-12 — beside `gearsweep sim` of the same job (optimised, at the
# floor's weights and at the defaults, and on Debian's SUNDIALS), whole processes, timed
# with /usr/bin/time, rotated as above; the largest difference of y_p from gearsweep's over
# the window's samples, relative to p2p(y_p), says that both solve the same problem.
#
# With --baseline BIN (another build's gearsweep, e.g. main's before the engine's cuts) and
# callgrind on: the instructions of the whole `sim` process of the same job (b_b = 0,
# atol_um = 1e-6, and the defaults) by BIN, by the engine on Debian's SUNDIALS and on the
# optimised one, in results/bench/sundials_sim_instructions.csv: what the engine's own cuts
# and the optimised SUNDIALS each save, at equal work (the same steps).
#
# Then (unless --no-sweep) scripts/bench_sweep.sh --sundials: the 73-speed overnight
# configuration on both builds (and --baseline BIN).
#
# Writes results/bench/sundials_job.csv and results/bench/peer.csv (and sundials_sweep.csv,
# sundials_sim_instructions.csv) and prints them.  Wall times on a shared machine are noisy: the CPU times and the
# instruction counts are the repeatable columns.
#
# Usage: scripts/bench_sundials.sh [--reps N] [--no-callgrind] [--no-peer] [--no-sweep]
#                                  [--sweep-reps N] [--baseline BIN]
set -euo pipefail
cd "$(dirname "$0")/.."
reps=7 callgrind=1 peer=1 sweep=1 sweep_reps=3 baseline=
while [ $# -gt 0 ]; do
  case $1 in
    --reps) reps=$2; shift 2 ;;
    --no-callgrind) callgrind=0; shift ;;
    --no-peer) peer=0; shift ;;
    --no-sweep) sweep=0; shift ;;
    --sweep-reps) sweep_reps=$2; shift 2 ;;
    --baseline) baseline=$2; shift 2 ;;
    *) echo "usage: scripts/bench_sundials.sh [--reps N] [--no-callgrind] [--no-peer] [--no-sweep] [--sweep-reps N] [--baseline BIN]" >&2
       exit 2 ;;
  esac
done
case $reps in ''|*[!0-9]*|0) echo "bench_sundials: --reps needs a positive integer" >&2; exit 2 ;; esac
py=/usr/bin/python3
scripts/install_deps.sh build bench
make -s sundials > /dev/null
make -s -j"$(nproc)" bench
make -s -j"$(nproc)" BUILD=build/debian-sundials SUNDIALS_DIR= bench build/debian-sundials/gearsweep
tmp=$(mktemp -d "${TMPDIR:-/tmp}/gearsweep-bench-sundials.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
mkdir -p results/bench

weights=("floor|--set atol_um=1e-6" "defaults|")
who=(debian optimised floor)
# one WEIGHTS WHO REP: one measured job, a line of jobs.csv
one() {
  local bin=build/bench_sim what=engine
  [ "$2" = debian ] && bin=build/debian-sundials/bench_sim
  [ "$2" = floor ] && what=floor
  # shellcheck disable=SC2086
  "$bin" --only "$what" --case bb0 $4 | sed "s/^/$1,$2,$3,/" >> "$tmp/jobs.csv"
}
echo "weights,who,rep,case,solver,steps,rejected,rhs_evals,wall_s,cpu_s" > "$tmp/jobs.csv"
for ((r = 0; r < reps; r++)); do
  for w in "${weights[@]}"; do
    for ((i = 0; i < 3; i++)); do one "${w%%|*}" "${who[$(((i + r) % 3))]}" "$r" "${w#*|}"; done
  done
  echo "bench_sundials: job repeat $((r + 1)) of $reps (load $(cut -d' ' -f1 /proc/loadavg))" >&2
done
echo "weights,who,instructions" > "$tmp/ir.csv"
if [ "$callgrind" = 1 ]; then
  for w in "${weights[@]}"; do
    for x in "${who[@]}"; do
      bin=build/bench_sim what=engine
      [ "$x" = debian ] && bin=build/debian-sundials/bench_sim
      [ "$x" = floor ] && what=floor
      # shellcheck disable=SC2086
      valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$tmp/cg.out" \
        "$bin" --only "$what" --case bb0 ${w#*|} > /dev/null 2> "$tmp/cg.err"
      echo "${w%%|*},$x,$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$tmp/cg.err")" >> "$tmp/ir.csv"
    done
  done
fi

# the whole sim process of the job under callgrind, by the baseline and by both builds
if [ "$callgrind" = 1 ] && [ -n "$baseline" ]; then
  echo "run,weights,instructions,instr_over_baseline" > results/bench/sundials_sim_instructions.csv
  for w in floor defaults; do
    set_w=(--set bearing_clearance_um=0)
    [ "$w" = floor ] && set_w+=(--set atol_um=1e-6)
    base=
    for x in baseline debian optimised; do
      bin=build/gearsweep
      [ "$x" = debian ] && bin=build/debian-sundials/gearsweep
      [ "$x" = baseline ] && bin=$baseline
      rm -rf "$tmp/cg_sim"
      valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$bin" sim "${set_w[@]}" -o "$tmp/cg_sim" \
        > /dev/null 2> "$tmp/cg.err" || { cat "$tmp/cg.err" >&2; exit 1; }
      ir=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$tmp/cg.err")
      [ -n "$base" ] || base=$ir
      echo "$x,$w,$ir,$(awk -v a="$ir" -v b="$base" 'BEGIN { printf "%.3f", a / b }')" >> results/bench/sundials_sim_instructions.csv
    done
  done
  echo "== results/bench/sundials_sim_instructions.csv (the whole sim process; baseline $baseline)"
  cat results/bench/sundials_sim_instructions.csv
fi

if [ "$peer" = 1 ]; then
  build/bench_sim --xppaut "$tmp/job.ode" --case bb0 --set atol_um=1e-6
  for m in cvode 5dp; do
    mkdir -p "$tmp/xpp_$m"
    sed "s/^@ total/@ meth=$m, tol=1e-8, atol=1e-12, total/" "$tmp/job.ode" > "$tmp/xpp_$m/job.ode"
  done
  peers=("xppaut_cvode|floor" "xppaut_5dp|floor" "gearsweep|floor" "gearsweep|defaults" "gearsweep_debian|floor")
  echo "peer,weights,rep,wall_s,cpu_s" > "$tmp/peer.csv"
  for ((r = 0; r < reps; r++)); do
    for ((i = 0; i < ${#peers[@]}; i++)); do
      p=${peers[$(((i + r) % ${#peers[@]}))]}
      name=${p%%|*} w=${p#*|}
      case $name in
        xppaut_*) cmd=(sh -c "cd '$tmp/${name/xppaut_/xpp_}' && exec xppaut job.ode -silent > xpp.log 2>&1") ;;
        gearsweep*) bin=build/gearsweep
                    [ "$name" = gearsweep_debian ] && bin=build/debian-sundials/gearsweep
                    set_w=(--set bearing_clearance_um=0)
                    [ "$w" = floor ] && set_w+=(--set atol_um=1e-6)
                    rm -rf "$tmp/sim_${name}_$w"
                    cmd=("$bin" sim "${set_w[@]}" -o "$tmp/sim_${name}_$w") ;;
      esac
      /usr/bin/time -f "%e %U %S" -o "$tmp/time" "${cmd[@]}" > /dev/null
      echo "$name,$w,$r,$(awk '{ printf "%.3f,%.3f", $1, $2 + $3 }' "$tmp/time")" >> "$tmp/peer.csv"
    done
    echo "bench_sundials: peer repeat $((r + 1)) of $reps (load $(cut -d' ' -f1 /proc/loadavg))" >&2
  done
fi

"$py" - "$tmp" "$reps" <<'PY'
import csv, os, statistics, sys
tmp, reps = sys.argv[1], int(sys.argv[2])
rows = list(csv.DictReader(open(os.path.join(tmp, "jobs.csv"))))
ir = {(r["weights"], r["who"]): int(r["instructions"]) for r in csv.DictReader(open(os.path.join(tmp, "ir.csv")))}
med = lambda xs: statistics.median(xs)
def write(path, rows, title):   # the CSV, then printed
    with open(path, "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    print("== %s (%s)" % (path, title))
    print(open(path).read())
out = []
for w in ("floor", "defaults"):
    m = {}
    for who in ("debian", "optimised", "floor"):
        sel = [r for r in rows if r["weights"] == w and r["who"] == who]
        m[who] = dict(wall=med([float(r["wall_s"]) for r in sel]), cpu=med([float(r["cpu_s"]) for r in sel]),
                      steps=sel[0]["steps"], rhs=sel[0]["rhs_evals"], ir=ir.get((w, who)))
    for who in ("debian", "optimised", "floor"):
        x, f = m[who], m["floor"]
        out.append({"weights": w, "run": who, "reps": reps, "steps": x["steps"], "rhs_evals": x["rhs"],
                    "wall_median_s": "%.4f" % x["wall"], "cpu_median_s": "%.4f" % x["cpu"],
                    "wall_over_floor": "%.3f" % (x["wall"] / f["wall"]), "cpu_over_floor": "%.3f" % (x["cpu"] / f["cpu"]),
                    "cpu_over_debian": "%.3f" % (x["cpu"] / m["debian"]["cpu"]),
                    "instructions": x["ir"] or "",
                    "instr_over_floor": "%.3f" % (x["ir"] / f["ir"]) if x["ir"] and f["ir"] else ""})
write("results/bench/sundials_job.csv", out, "one job, b_b = 0, 1000 r/min, 0-3 s; medians of %d" % reps)
pp = os.path.join(tmp, "peer.csv")
if os.path.exists(pp):
    import numpy as np
    rows = list(csv.DictReader(open(pp)))
    gs = np.load(os.path.join(tmp, "sim_gearsweep_floor", "timeseries.npy"))
    p2p = gs[:, 1].max() - gs[:, 1].min()
    def dev(d):   # largest |y_p − gearsweep's| on the common sample times, relative to p2p
        x = np.loadtxt(os.path.join(tmp, d, "output.dat"))
        k = np.rint((x[:, 0] - gs[0, 0]) / (gs[1, 0] - gs[0, 0])).astype(int)
        ok = (k >= 0) & (k < len(gs))
        return np.max(np.abs(x[ok, 1] - gs[k[ok], 1])) / p2p
    base = med([float(r["cpu_s"]) for r in rows if r["peer"] == "gearsweep" and r["weights"] == "floor"])
    out = []
    for name, w in (("xppaut_cvode", "floor"), ("xppaut_5dp", "floor"), ("gearsweep", "floor"),
                    ("gearsweep", "defaults"), ("gearsweep_debian", "floor")):
        sel = [r for r in rows if r["peer"] == name and r["weights"] == w]
        cpu = med([float(r["cpu_s"]) for r in sel])
        out.append({"peer": name, "weights": w, "reps": reps, "wall_median_s": "%.3f" % med([float(r["wall_s"]) for r in sel]),
                    "cpu_median_s": "%.3f" % cpu, "cpu_over_gearsweep": "%.2f" % (cpu / base),
                    "max_dy_p_over_p2p": "%.2e" % dev("xpp_" + name[7:]) if name.startswith("xppaut") else ""})
    write("results/bench/peer.csv", out, "the same job, whole processes; medians of %d" % reps)
PY

if [ "$sweep" = 1 ]; then
  scripts/bench_sweep.sh --sundials --reps "$sweep_reps" ${baseline:+--baseline "$baseline"}
fi
