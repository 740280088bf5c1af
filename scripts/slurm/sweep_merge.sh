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
[ $# -eq 2 ] || { echo "sweep_merge.sh: $usage" >&2; exit 2; }
out=$1 n=$2
gearsweep=${GEARSWEEP:-gearsweep}
# N as written: decimal digits, at most 10 of them (no wrap in the shell's arithmetic)
if ! [[ $n =~ ^[1-9][0-9]{0,9}$ ]]; then
  echo "sweep_merge.sh: N = '$n' is not a shard count (a whole number from 1)" >&2
  exit 2
fi

shards=() missing=()
for ((k = 1; k <= n; k++)); do
  shards+=("$out/shard_$k")
  if ! [ -e "$out/shard_$k/journal.bin" ]; then
    missing+=("$k")
    [ ${#missing[@]} -lt 20 ] || break   # a huge N: the first 20 say enough
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  list=$(IFS=,; echo "${missing[*]}")
  [ ${#missing[@]} -lt 20 ] || list="$list,…"
  echo "sweep_merge.sh: $out: no journal of shard $list of $n (never ran): submit those tasks again (submit.sh SPEC $out $n C $list)" >&2
  exit 2
fi
rc=0
"$gearsweep" merge "${shards[@]}" -o "$out/all" || rc=$?
echo "merge job ${SLURM_JOB_ID:-}: gearsweep merge exit $rc"
exit $rc
