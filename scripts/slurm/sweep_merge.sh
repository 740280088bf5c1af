#!/bin/bash
# sweep_merge.sh — the step after the array: join OUTDIR/shard_1 … shard_N into OUTDIR/all.
#   sbatch --dependency=afterany:ARRAY_JOB_ID sweep_merge.sh OUTDIR N
# afterany: it runs once every task has ended, however it ended, and says what came of it:
#   0  OUTDIR/all holds the sweep, every job ok
#   3  OUTDIR/all is complete, some jobs failed (status and message in summary.csv)
#   2  refused, OUTDIR/all not written: a shard never ran or is unfinished — run those
#      tasks again (submit.sh SPEC OUTDIR N C TASKS), which resumes them and merges again
#SBATCH --job-name=gearsweep-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
set -euo pipefail
usage="usage: sbatch sweep_merge.sh OUTDIR N"
out=${1:?$usage}
n=${2:?$usage}
gearsweep=${GEARSWEEP:-gearsweep}

shards=() missing=()
for k in $(seq 1 "$n"); do
  shards+=("$out/shard_$k")
  [ -e "$out/shard_$k/journal.bin" ] || missing+=("$k")
done
if [ ${#missing[@]} -gt 0 ]; then
  list=$(IFS=,; echo "${missing[*]}")
  echo "sweep_merge.sh: $out: no journal of shard $list of $n (never ran): submit those tasks again (submit.sh SPEC $out $n C $list)" >&2
  exit 2
fi
rc=0
"$gearsweep" merge "${shards[@]}" -o "$out/all" || rc=$?
echo "merge job ${SLURM_JOB_ID:-}: gearsweep merge exit $rc"
exit $rc
