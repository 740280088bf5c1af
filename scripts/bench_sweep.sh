#!/usr/bin/env bash
# bench_sweep.sh — the sweep benchmark (threads, scheduling, determinism): writes results/bench/sweep.csv and prints it.
#
# sweeps/speed.ini thinned to 73 speeds (400–4000 r/min step 50), its specs generated from
# speed.ini in a temporary directory (so the bench follows whatever speed.ini says), run as
#   overnight    speed.ini as is (transient = auto, record_periods = 32, b_b default), -j 1 and -j 2
#   paper        transient = fixed, record_periods = 0 (0–3 s, window 2.95–3.00 s),  -j 2
#   auto_bb0     overnight with bearing_clearance_um = 0,                              -j 2
#   paper_bb0    paper with bearing_clearance_um = 0,                                  -j 2
#   auto_bb0_tau0, paper_bb0_tau0   the two above with torque_fluct = 0 as well       -j 2
# Every repeat runs all seven, in an order rotated from repeat to repeat, so a change of the
# (shared, noisy) machine's load hits every configuration alike; medians over the repeats.
#   parallel efficiency = t1 / (2 t2) of the overnight configuration (target >= 0.9)
#   auto speedup (b_b = 0) = fixed / auto wall time over the jobs the auto run itself calls
#     periodic (numeric `period`), from the per-job medians of DIR/timing.csv (target >= 10),
#     and the whole-run ratio
#   jobs/s, and the projected time of the 3601-job speed.ini on 2 cores from the -j 2 jobs/s
# The 1-, 5-, 15-minute load averages before every run go into the CSV.
#
# --chaos runs instead the benchmark of the Lyapunov exponents and the aperiodic verdict
# (scripts/bench_chaos.py; writes results/bench/chaos.csv unless --csv): on the same 73
# speeds, speed.ini as is with lyapunov = 0, 1 and 10 (-j 2, --reps repeats, rotated), a
# reference with a long fixed transient (transient = fixed, transient_periods = 40,
# record_periods = 64, lyapunov = 1, once), and with --baseline BIN the same speed.ini run
# by another build's gearsweep BIN (e.g. main's) with lyapunov = 0 and 1 beside l0 and l1.
#
# --sundials runs instead the overnight configuration (speed.ini as is: transient = auto,
# λ₁ on, -j 2, the same 73 speeds) with the program on Debian's SUNDIALS
# (build/debian-sundials/gearsweep, built here) and on make sundials' build
# (build/gearsweep), and with --baseline BIN that program too (e.g. main's before); --reps
# repeats, rotated; writes results/bench/sundials_sweep.csv unless --csv: the medians,
# their ratios, and whether the summaries are byte-identical.
#
# Usage: scripts/bench_sweep.sh [--reps N] [--csv FILE] [--keep] [--speeds A:B:S] [--chaos | --sundials] [--baseline BIN]
#   --reps N   repeats of each configuration (default 3, ~3 min each on 2 idle cores)
#   --keep     keep the run directories (their path is printed)
#   --speeds   another speed axis (default 400:4000:50), e.g. a quick check of the script
set -euo pipefail
cd "$(dirname "$0")/.."

reps=3 csv=results/bench/sweep.csv keep=0 speeds=400:4000:50 chaos=0 sundials=0 baseline=
while [ $# -gt 0 ]; do
  case $1 in
    --chaos) chaos=1; [ "$csv" != results/bench/sweep.csv ] || csv=results/bench/chaos.csv; shift ;;
    --sundials) sundials=1; [ "$csv" != results/bench/sweep.csv ] || csv=results/bench/sundials_sweep.csv; shift ;;
    --baseline) baseline=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --csv) csv=$2; shift 2 ;;
    --keep) keep=1; shift ;;
    --speeds) speeds=$2; shift 2 ;;
    *) echo "usage: scripts/bench_sweep.sh [--reps N] [--csv FILE] [--keep] [--speeds A:B:S] [--chaos | --sundials] [--baseline BIN]" >&2; exit 2 ;;
  esac
done
case $reps in ''|*[!0-9]*|0) echo "bench_sweep: --reps needs a positive integer" >&2; exit 2 ;; esac
py=/usr/bin/python3   # the analysis needs only the standard library; this one is always there
[ -x "$py" ] || py=python3

make -s
gs=build/gearsweep
tmp=$(mktemp -d "${TMPDIR:-/tmp}/gearsweep-bench.XXXXXX")
[ "$keep" = 1 ] || trap 'rm -rf "$tmp"' EXIT

# set_key FILE SECTION KEY VALUE: KEY = VALUE in SECTION, replacing any KEY line there and
# adding the section at the end if the file has none.
set_key() {
  awk -v sec="[$2]" -v key="$3" -v val="$4" '
    function flush() { if (insec && !done) { print key " = " val; done = 1 } }
    /^[ \t]*\[/ { flush(); insec = ($1 == sec); print; next }
    insec && $0 ~ "^[ \t]*" key "[ \t]*=" { next }
    { print }
    END { flush(); if (!done) { print ""; print sec; print key " = " val } }
  ' "$1" > "$1.new" && mv "$1.new" "$1"
}

mkspec() {  # mkspec NAME transient record_periods [bearing_clearance_um [torque_fluct]]
  local f=$tmp/$1.ini
  cp sweeps/speed.ini "$f"
  set_key "$f" sweep speed_rpm "$speeds"
  set_key "$f" run transient "$2"
  set_key "$f" run record_periods "$3"
  [ $# -lt 4 ] || set_key "$f" model bearing_clearance_um "$4"
  [ $# -lt 5 ] || set_key "$f" model torque_fluct "$5"
  n=
  n=$("$gs" expand "$f" 2>&1 >/dev/null | sed -n 's/.*: \([0-9]*\) jobs.*/\1/p')
  [ "$speeds" != 400:4000:50 ] || [ "$n" = 73 ] \
    || { echo "bench_sweep: $f expands to '${n}' jobs, expected 73" >&2; exit 1; }
  [ -n "$n" ] || { echo "bench_sweep: gearsweep expand $f failed" >&2; exit 1; }
}
# timed_run NAME SPEC REP BIN: one -j 2 run into $tmp/NAME_rREP, a line of runs.csv
timed_run() {
  local dir=$tmp/$1_r$3 l1 l5 l15 t0 t1
  read -r l1 l5 l15 _ < /proc/loadavg
  t0=$(date +%s.%N)
  /usr/bin/time -f "%U %S" -o "$dir.cpu" "$4" run "$2" -o "$dir" -j 2 --quiet 2>"$dir.err" \
    || { cat "$dir.err" >&2; echo "bench_sweep: run $1 failed" >&2; exit 1; }
  t1=$(date +%s.%N)
  echo "$1,$3,$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }'),$(awk '{ printf "%.3f", $1 + $2 }' "$dir.cpu"),$l1" >> "$tmp/runs.csv"
  printf 'bench_sweep: rep %d  %-10s %7.2f s wall  (load %s)\n' "$(($3 + 1))" "$1" "$(tail -1 "$tmp/runs.csv" | cut -d, -f3)" "$l1" >&2
}

if [ "$chaos" = 1 ]; then
  for k in 0 1 10; do
    cp sweeps/speed.ini "$tmp/l$k.ini"
    set_key "$tmp/l$k.ini" sweep speed_rpm "$speeds"
    set_key "$tmp/l$k.ini" run lyapunov "$k"
  done
  cp "$tmp/l1.ini" "$tmp/reference.ini"
  set_key "$tmp/reference.ini" run transient fixed
  set_key "$tmp/reference.ini" run transient_periods 40
  set_key "$tmp/reference.ini" run record_periods 64
  cp "$tmp/l0.ini" "$tmp/baseline.ini"
  cp "$tmp/l1.ini" "$tmp/baseline_l1.ini"
  echo "config,rep,wall_s,cpu_s,load1" > "$tmp/runs.csv"
  names=(l0 l1 l10)
  [ -z "$baseline" ] || names+=(baseline baseline_l1)
  for ((r = 0; r < reps; r++)); do
    for ((i = 0; i < ${#names[@]}; i++)); do
      name=${names[$(((i + r) % ${#names[@]}))]}
      bin=$gs
      [ "${name#baseline}" = "$name" ] || bin=$baseline
      timed_run "$name" "$tmp/$name.ini" "$r" "$bin"
    done
  done
  timed_run reference "$tmp/reference.ini" 0 "$gs"
  mkdir -p "$(dirname "$csv")"
  "$py" scripts/bench_chaos.py "$tmp" "$csv"
  [ "$keep" = 1 ] && echo "bench_sweep: run directories kept in $tmp" >&2
  exit 0
fi

if [ "$sundials" = 1 ]; then
  [ -e build/sundials/gearsweep-sundials.txt ] || make -s sundials > /dev/null
  make -s -j"$(nproc)" BUILD=build/debian-sundials SUNDIALS_DIR= build/debian-sundials/gearsweep
  cp sweeps/speed.ini "$tmp/overnight.ini"
  set_key "$tmp/overnight.ini" sweep speed_rpm "$speeds"
  declare -A bins=([debian]=build/debian-sundials/gearsweep [optimised]=$gs)
  names=(debian optimised)
  [ -z "$baseline" ] || { bins[baseline]=$baseline; names+=(baseline); }
  echo "config,rep,wall_s,cpu_s,load1" > "$tmp/runs.csv"
  for ((r = 0; r < reps; r++)); do
    for ((i = 0; i < ${#names[@]}; i++)); do
      name=${names[$(((i + r) % ${#names[@]}))]}
      timed_run "$name" "$tmp/overnight.ini" "$r" "${bins[$name]}"
    done
  done
  mkdir -p "$(dirname "$csv")"
  "$py" - "$tmp" "$csv" "$reps" "${names[@]}" <<'PY'
import csv, hashlib, os, statistics, sys
tmp, out, reps, names = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4:]
rows = list(csv.DictReader(open(os.path.join(tmp, "runs.csv"))))
md5 = lambda name: hashlib.md5(open(os.path.join(tmp, "%s_r0" % name, "summary.csv"), "rb").read()).hexdigest()
res = {}
for n in names:
    sel = [r for r in rows if r["config"] == n]
    res[n] = (statistics.median(float(r["wall_s"]) for r in sel), statistics.median(float(r["cpu_s"]) for r in sel),
              statistics.median(float(r["load1"]) for r in sel), " ".join(r["wall_s"] for r in sel))
with open(out, "w", newline="") as fh:
    w = csv.writer(fh)
    w.writerow(["run", "reps", "wall_median_s", "cpu_median_s", "wall_over_debian", "cpu_over_debian",
                "wall_over_baseline", "cpu_over_baseline", "summary_as_debian", "load1_median", "walls"])
    for n in names:
        wall, cpu, load, walls = res[n]
        b = res.get("baseline")
        w.writerow([n, reps, "%.2f" % wall, "%.2f" % cpu, "%.3f" % (wall / res["debian"][0]), "%.3f" % (cpu / res["debian"][1]),
                    "%.3f" % (wall / b[0]) if b else "", "%.3f" % (cpu / b[1]) if b else "",
                    "yes" if md5(n) == md5("debian") else "no", "%.2f" % load, walls])
print(open(out).read())
PY
  [ "$keep" = 1 ] && echo "bench_sweep: run directories kept in $tmp" >&2
  exit 0
fi

# the overnight spec keeps speed.ini's own protocol (read back from it, not assumed)
auto_tr=$(awk -F= '/^\[/{s=$0} s=="[run]" && $1 ~ /^[ \t]*transient[ \t]*$/ {gsub(/[ \t]/,"",$2); print $2}' sweeps/speed.ini)
auto_rp=$(awk -F= '/^\[/{s=$0} s=="[run]" && $1 ~ /^[ \t]*record_periods[ \t]*$/ {gsub(/[ \t]/,"",$2); print $2}' sweeps/speed.ini)
[ "$auto_tr" = auto ] || echo "bench_sweep: note: sweeps/speed.ini has transient = '${auto_tr}', not auto" >&2
mkspec overnight "${auto_tr:-auto}" "${auto_rp:-32}"
mkspec paper fixed 0
mkspec auto_bb0 "${auto_tr:-auto}" "${auto_rp:-32}" 0
mkspec paper_bb0 fixed 0 0
# the same without torque fluctuation: mesh-periodic responses, the mesh-period stroboscope
mkspec auto_bb0_tau0 "${auto_tr:-auto}" "${auto_rp:-32}" 0 0
mkspec paper_bb0_tau0 fixed 0 0 0

configs=("overnight 1" "overnight 2" "paper 2" "auto_bb0 2" "paper_bb0 2" "auto_bb0_tau0 2" "paper_bb0_tau0 2")
runs=$tmp/runs.csv
echo "config,threads,rep,wall_s,cpu_s,load1,load5,load15,summary_md5" > "$runs"
echo "bench_sweep: $reps repeat(s) of ${#configs[@]} runs of $n jobs ($speeds r/min); runs in $tmp" >&2
for ((r = 0; r < reps; r++)); do
  for ((i = 0; i < ${#configs[@]}; i++)); do
    set -- ${configs[$(((i + r) % ${#configs[@]}))]}
    name=$1 j=$2 dir=$tmp/$1_j$2_r$r
    read -r l1 l5 l15 _ < /proc/loadavg
    t0=$(date +%s.%N)
    /usr/bin/time -f "%U %S" -o "$dir.cpu" "$gs" run "$tmp/$name.ini" -o "$dir" -j "$j" --quiet 2>"$dir.err" \
      || { cat "$dir.err" >&2; echo "bench_sweep: run $name -j $j failed" >&2; exit 1; }
    t1=$(date +%s.%N)
    wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }')
    cpu=$(awk '{ printf "%.3f", $1 + $2 }' "$dir.cpu")
    md5=$(md5sum < "$dir/summary.csv" | cut -c1-32)
    echo "$name,$j,$r,$wall,$cpu,$l1,$l5,$l15,$md5" >> "$runs"
    printf 'bench_sweep: rep %d  %-10s -j %s  %7.2f s wall  (load %s)\n' "$((r + 1))" "$name" "$j" "$wall" "$l1" >&2
  done
done

mkdir -p "$(dirname "$csv")"
"$py" scripts/bench_sweep.py "$tmp" "$csv"
[ "$keep" = 1 ] && echo "bench_sweep: run directories kept in $tmp" >&2
exit 0
