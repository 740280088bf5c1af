#!/usr/bin/env bash
# bench_slurm.sh — what a sweep costs on SLURM: writes results/bench/slurm.csv and prints it.
# Runs as root on a one-node cluster started for it (tests/slurm/cluster.inc), through the
# shipped scripts/slurm/submit.sh, so it measures what a user's array and merge do.
#
#   throughput  sweeps/speed.ini thinned to 400:4000:25 (145 jobs), generated from speed.ini:
#               a local `run -j 2` against the cluster as 2 tasks x 1 core and as 1 task x
#               2 cores, wall from calling submit.sh until the merge job has ended; jobs/s per
#               core and the ratio to the local run; the configurations rotate from repeat to
#               repeat; medians over the repeats.
#   overhead    a 7202-unit sweep of very short jobs: speed_both.ini's 3601 speeds x up/down
#               with its 17 Poincaré points a unit (so journal and merge handle the amount of
#               data of an overnight run), but torque_fluct = 0 and 2 + 16 mesh periods a job.
#               Run on the cluster as 2 tasks x 1 core (a chain each), then:
#                 bookkeeping per unit  (task wall − Σ job wall_s) / units (journal record with
#                                       fsync, dispatch, final files)
#                 restart               `run --resume` of a finished 3601-unit shard (what a
#                                       requeued task costs before its first new job)
#                 merge                 `gearsweep merge` of the 2 shards (7202 units)
#                 queue latency         submit -> first task start, last task end -> merge start
#                                       (scontrol times, 1 s resolution)
# The 1-minute load average before every measurement goes into the CSV.
#
# Usage: scripts/bench_slurm.sh [--reps N] [--csv FILE] [--build DIR]   (default 3 repeats)
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
reps=3 csv=results/bench/slurm.csv build=build
while [ $# -gt 0 ]; do
  case $1 in
    --reps) reps=$2; shift 2 ;;
    --csv) csv=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) echo "usage: scripts/bench_slurm.sh [--reps N] [--csv FILE] [--build DIR]" >&2; exit 2 ;;
  esac
done
export GEARSWEEP=$repo/$build/gearsweep
G=$GEARSWEEP
[ -x "$G" ] || { echo "bench_slurm.sh: $G not built (make)" >&2; exit 2; }
T=$(mktemp -d /tmp/gs_bench_slurm.XXXXXX)
. tests/slurm/cluster.inc
trap 'cluster_stop; rm -rf "$T"' EXIT
trap 'exit 130' INT TERM
cluster_start "$T/cluster" >&2 || { echo "bench_slurm.sh: cannot start the SLURM cluster" >&2; exit 1; }
cores=$(nproc)

now() { date +%s.%N; }
calc() { awk "BEGIN {printf \"%.6f\\n\", $*}"; }
load1() { cut -d' ' -f1 /proc/loadavg; }
median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2)}'; }
finished() { [ -z "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]; }
field() { scontrol -o show job "$1" | tr ' ' '\n' | sed -n "s/^$2=//p" | head -1; }
epoch() { date -d "$1" +%s; }
# cluster_run SPEC OUT N C: submit.sh, wait for the merge; prints the wall time
cluster_run() {
  local t0 line array merge
  t0=$(now)
  line=$(scripts/slurm/submit.sh "$@")
  array=$(sed -n 's/^array job \([0-9]*\) .*/\1/p' <<< "$line")
  merge=$(sed -n 's/.* merge job \([0-9]*\) .*/\1/p' <<< "$line")
  wait_for 3600 finished "$merge"
  calc "$(now) - $t0"
  [ "$(field "$merge" ExitCode)" = 0:0 ] || { echo "bench_slurm.sh: merge job $merge: $(cat "$2/logs/merge.out")" >&2; exit 1; }
  echo "$array $merge" > "$2/jobids"
}

# ---- throughput
sed 's/^speed_rpm = 400:4000:1$/speed_rpm = 400:4000:25/' sweeps/speed.ini > "$T/tp.ini"
cmp -s sweeps/speed.ini "$T/tp.ini" && { echo "bench_slurm.sh: speed.ini's speed axis changed; update the sed" >&2; exit 1; }
jobs=$("$G" expand "$T/tp.ini" 2>/dev/null | tail -n +2 | wc -l)
configs=(local slurm_2x1 slurm_1x2)
declare -A walls loads
for ((r = 0; r < reps; r++)); do
  for ((i = 0; i < ${#configs[@]}; i++)); do
    c=${configs[(i + r) % ${#configs[@]}]}
    out=$T/tp_${c}_$r
    l=$(load1)
    case $c in
      local) t0=$(now); "$G" run "$T/tp.ini" -o "$out" -j "$cores" --quiet; w=$(calc "$(now) - $t0") ;;
      slurm_2x1) w=$(cluster_run "$T/tp.ini" "$out" "$cores" 1) ;;
      slurm_1x2) w=$(cluster_run "$T/tp.ini" "$out" 1 "$cores") ;;
    esac
    [ "$c" = local ] && sum=$out || sum=$out/all
    cmp -s "$T/tp_local_0/summary.csv" "$sum/summary.csv" 2>/dev/null || [ ! -e "$T/tp_local_0" ] ||
      { echo "bench_slurm.sh: $c summary.csv differs from the local run's" >&2; exit 1; }
    walls[$c]+="$w "; loads[$c]+="$l "
    printf '%s rep %d: %.2f s (load %s)\n' "$c" "$r" "$w" "$l" >&2
  done
done
{
  echo "metric,config,tasks,cpus_per_task,units,reps,value,unit,load1,detail"
  med_local=$(tr ' ' '\n' <<< "${walls[local]}" | grep . | median)
  for c in "${configs[@]}"; do
    med=$(tr ' ' '\n' <<< "${walls[$c]}" | grep . | median)
    case $c in local) tk=1 cp=$cores ;; slurm_2x1) tk=$cores cp=1 ;; slurm_1x2) tk=1 cp=$cores ;; esac
    echo "wall,$c,$tk,$cp,$jobs,$reps,$(printf %.2f "$med"),s,$(tr ' ' '\n' <<< "${loads[$c]}" | grep . | median),\"runs ${walls[$c]% }\""
    echo "jobs_per_s_per_core,$c,$tk,$cp,$jobs,$reps,$(calc "$jobs / $med / $cores" | xargs printf %.3f),1/s,,"
    [ "$c" = local ] || echo "throughput_vs_local,$c,$tk,$cp,$jobs,$reps,$(calc "$med_local / $med" | xargs printf %.3f),ratio,,\"local run -j $cores wall / this wall\""
  done
} > "$T/tp.csv"

# ---- overhead: 7202 short units as 2 shards
printf '[model]\ntorque_fluct = 0\n[run]\ncontinuation = both\ntransient_periods = 2\nrecord_periods = 16\n[sweep]\n%s\n' \
  "$(grep '^speed_rpm' sweeps/speed_both.ini)" > "$T/oh.ini"
units=$(( 2 * $("$G" expand "$T/oh.ini" 2>/dev/null | tail -n +2 | wc -l) ))
l=$(load1)
cluster_run "$T/oh.ini" "$T/oh" 2 1 > "$T/oh.wall"
read -r array merge < "$T/oh/jobids"
bk=() lat_start=() 
for k in 1 2; do
  task=${array}_$k
  tw=$(( $(epoch "$(field "$task" EndTime)") - $(epoch "$(field "$task" StartTime)") ))
  sum=$(awk -F, 'NR > 1 {s += $NF} END {print s}' "$T/oh/shard_$k/timing.csv")
  n=$(( $(wc -l < "$T/oh/shard_$k/timing.csv") - 1 ))
  bk+=("$(calc "($tw - $sum) / $n * 1000")")
  echo "shard $k: task wall $tw s, jobs $sum s, $n units" >&2
done
first_start=$(( $(epoch "$(field "${array}_1" StartTime)") < $(epoch "$(field "${array}_2" StartTime)") ? 1 : 2 ))
submit_lat=$(( $(epoch "$(field "${array}_$first_start" StartTime)") - $(epoch "$(field "${array}_1" SubmitTime)") ))
last_end=$(( $(epoch "$(field "${array}_1" EndTime)") > $(epoch "$(field "${array}_2" EndTime)") ? $(epoch "$(field "${array}_1" EndTime)") : $(epoch "$(field "${array}_2" EndTime)") ))
merge_lat=$(( $(epoch "$(field "$merge" StartTime)") - last_end ))
restart=() merges=()
for ((r = 0; r < reps + 2; r++)); do
  t0=$(now); "$G" run "$T/oh.ini" -o "$T/oh/shard_1" --shard 1/2 --resume --quiet; restart+=("$(calc "$(now) - $t0")")
  t0=$(now); "$G" merge "$T/oh/shard_1" "$T/oh/shard_2" -o "$T/oh/m$r" 2>/dev/null; merges+=("$(calc "$(now) - $t0")")
  cmp -s "$T/oh/all/poincare.npy" "$T/oh/m$r/poincare.npy" || { echo "bench_slurm.sh: merge $r differs" >&2; exit 1; }
  rm -rf "$T/oh/m$r"
done
jsize=$(( $(stat -c %s "$T/oh/shard_1/journal.bin") + $(stat -c %s "$T/oh/shard_2/journal.bin") ))
{
  echo "bookkeeping_per_unit,overhead_2x1,2,1,$units,1,$(printf '%s\n' "${bk[@]}" | median | xargs printf %.2f),ms,$l,\"shards $(printf '%.2f ' "${bk[@]}")ms: (task wall - sum of job wall_s) / units\""
  echo "restart_resume_finished_shard,overhead_2x1,1,1,$((units / 2)),$((reps + 2)),$(printf '%s\n' "${restart[@]}" | median | xargs printf %.3f),s,,\"runs $(printf '%.3f ' "${restart[@]}")\""
  echo "merge,overhead_2x1,2,1,$units,$((reps + 2)),$(printf '%s\n' "${merges[@]}" | median | xargs printf %.3f),s,,\"runs $(printf '%.3f ' "${merges[@]}"); journals $((jsize / 1000000)) MB\""
  echo "queue_submit_to_start,overhead_2x1,2,1,$units,1,$submit_lat,s,,scontrol SubmitTime to first StartTime"
  echo "queue_tasks_end_to_merge_start,overhead_2x1,2,1,$units,1,$merge_lat,s,,scontrol last task EndTime to merge StartTime"
} > "$T/oh.csv"
mkdir -p "$(dirname "$csv")"
cat "$T/tp.csv" "$T/oh.csv" > "$csv"
cat "$csv"
