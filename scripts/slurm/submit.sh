#!/bin/bash
# submit.sh — a sweep on SLURM in one line: N array tasks of C cores each, then the merge.
#   scripts/slurm/submit.sh SPEC OUTDIR [N [C [TASKS]]]     (defaults: 16 shards of 8 cores)
# prints both job ids; logs go to OUTDIR/logs/, the merged sweep to OUTDIR/all.  TASKS (a
# SLURM --array list such as 3,7) runs only those shards again — they resume — then merges.
# More sbatch options go in its variables, e.g. SBATCH_PARTITION=long SBATCH_TIMELIMIT=12:00:00.
set -euo pipefail
usage="usage: submit.sh SPEC OUTDIR [N [C [TASKS]]]"
[ $# -ge 2 ] && [ $# -le 5 ] || { echo "submit.sh: $usage" >&2; exit 2; }
spec=$(realpath "$1")
out=$(realpath -m "$2")
n=${3:-16}
cpus=${4:-8}
tasks=${5:-1-$n}
# N and C as written: decimal digits, at most 10 of them (no wrap in the shell's arithmetic)
for v in "N=$n" "C=$cpus"; do
  [[ ${v#*=} =~ ^[1-9][0-9]{0,9}$ ]] || { echo "submit.sh: ${v%%=*} = '${v#*=}' is not a whole number from 1; $usage" >&2; exit 2; }
done
here=$(dirname "$(realpath "$0")")

mkdir -p "$out/logs"
array=$(sbatch --parsable --array="$tasks" --cpus-per-task="$cpus" --output="$out/logs/shard_%a.out" \
               "$here/sweep_array.sh" "$spec" "$out" "$n")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterany:$array" --output="$out/logs/merge.out" --open-mode=append \
               "$here/sweep_merge.sh" "$out" "$n")
merge=${merge%%;*}
echo "array job $array (tasks $tasks of $n shards, $cpus cpus per task), merge job $merge -> $out/all"
