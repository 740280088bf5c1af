#!/bin/bash
# sweep_array.sh — one shard of a gearsweep sweep per task of a SLURM job array.
#   sbatch --array=1-N --cpus-per-task=C sweep_array.sh SPEC OUTDIR N
# Task K runs shard K/N into OUTDIR/shard_K; sweep_merge.sh joins them (submit.sh does both).
# N is an argument, not the array's size, so that a subset can run again: --array=3,7.
# The #SBATCH lines are defaults: the sbatch command line wins over them.
#SBATCH --job-name=gearsweep
#SBATCH --cpus-per-task=8
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
# --requeue: a preempted task (or one on a failed node) goes back to the queue, and
# --resume below makes the next attempt run only what its shard's journal lacks (it also
# starts a shard whose directory is new); --open-mode=append keeps every attempt in the log.
set -euo pipefail
usage="usage: sbatch --array=1-N sweep_array.sh SPEC OUTDIR N"
[ $# -eq 3 ] || { echo "sweep_array.sh: $usage" >&2; exit 2; }
spec=$1 out=$2 n=$3
gearsweep=${GEARSWEEP:-gearsweep}   # the program, if it is not on the PATH of the nodes

# N and the task id as written: decimal digits, at most 10 of them, so that the shell
# compares them without wrapping (gearsweep refuses a shard count above 2^31 - 1 itself)
if ! [[ $n =~ ^[1-9][0-9]{0,9}$ ]]; then
  echo "sweep_array.sh: N = '$n' is not a shard count (a whole number from 1)" >&2
  exit 2
fi
k=${SLURM_ARRAY_TASK_ID:-}
cpus=${SLURM_CPUS_PER_TASK:-1}
if ! [[ $k =~ ^[1-9][0-9]{0,9}$ ]] || [ "$k" -gt "$n" ]; then
  echo "sweep_array.sh: array task '$k' outside 1-$n (SLURM_ARRAY_TASK_ID; $usage)" >&2
  exit 2
fi
echo "task ${SLURM_ARRAY_JOB_ID}_$k (job $SLURM_JOB_ID) attempt $((${SLURM_RESTART_COUNT:-0} + 1)) on $(hostname):" \
     "shard $k/$n of $spec, $cpus cpus -> $out/shard_$k"
# srun is given the cores: Slurm 22.05 steps do not inherit --cpus-per-task
rc=0
srun --ntasks=1 --cpus-per-task="$cpus" "$gearsweep" run "$spec" -o "$out/shard_$k" \
     -j "$cpus" --shard "$k/$n" --resume --quiet || rc=$?
echo "task ${SLURM_ARRAY_JOB_ID}_$k: gearsweep run exit $rc"   # 0 ok, 3 some jobs failed, 130 stopped
exit $rc
