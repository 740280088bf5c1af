#!/usr/bin/env bash
# tier: fast
# test_integers.sh — every whole number of a command line or a spec is read without wrapping:
# a value past its limit is refused (exit 2) with a message that names the limit, and
# nothing is written; the SLURM scripts check their N and task id and pass no wrapped
# value on.  The values are those that wrapped a 32-bit or 64-bit parse.
. "$(dirname "$0")/sweep_common.inc"


tiny_spec "$T/s.ini"
shard_limit="--shard needs K/N with 1 ≤ K ≤ N ≤ 2147483647"
for v in 1/4294967297 2/4294967298 1/99999999999 1/18446744073709551617 3/2 0/1 1/0 1/ /1 1/2/3 a/b 1.5/2; do
  expect_refused "--shard $v" "$shard_limit, not '$v'" "$G" run "$T/s.ini" -o "$T/o" --shard "$v" --quiet
  [ -e "$T/o" ] && fail "--shard $v: $T/o was created"
done
ok "--shard K/N past 2^31 - 1 (or not K ≤ N) refused, nothing written"

expect_refused "--max-jobs 99999999999999" "--max-jobs needs a job count from 1 to 1000000000, not '99999999999999'" \
  "$G" expand "$T/s.ini" --max-jobs 99999999999999
expect_refused "-j 5000" "-j needs a thread count from 1 to 4096, not '5000'" "$G" run "$T/s.ini" -o "$T/o" -j 5000
expect_refused "-j 4294967297" "-j needs a thread count from 1 to 4096, not '4294967297'" \
  "$G" run "$T/s.ini" -o "$T/o" -j 4294967297
expect_refused "--job 2^64 + 1" "--job needs a job id from 0 to 999999999, not '18446744073709551617'" \
  "$G" sim "$T/s.ini" --job 18446744073709551617 -o "$T/o"
expect_refused "--job 2^32" "--job needs a job id from 0 to 999999999, not '4294967296'" \
  "$G" sim "$T/s.ini" --job 4294967296 -o "$T/o"
expect_refused "--job past the sweep" "--job 12: $T/s.ini has jobs 0–11" "$G" sim "$T/s.ini" --job 12 -o "$T/o"
expect_refused "attractors --max-jobs 2^64" "--max-jobs needs a job count from 1 to 1000000000, not '18446744073709551616'" \
  "$G" attractors "$T" --max-jobs 18446744073709551616
[ -e "$T/o" ] && fail "a refused command created $T/o"
ok "--max-jobs, -j, --job past their limits refused with the limit named"

# spec integers: [basins] counts and seed, keep_timeseries, lin's n, the [run] counts
one() { # one NAME PATTERN SPEC-LINES...: the spec refused by expand with PATTERN
  local name=$1 pat=$2; shift 2
  printf '%s\n' "$@" > "$T/b.ini"
  expect_refused "$name" "$pat" "$G" expand "$T/b.ini"
}
one "grid = 1e12" "b.ini:5: grid: '1e12' is out of range (points per varied coordinate: 1 … 1000000000)" \
  "[sweep]" "speed_rpm = 900" "[basins]" "y_p = -1, 1" "grid = 1e12"
one "grid = 2^64 + 1" "grid: '18446744073709551617' is out of range (points per varied coordinate: 1 … 1000000000)" \
  "[sweep]" "speed_rpm = 900" "[basins]" "y_p = -1, 1" "grid = 18446744073709551617"
one "grid of 3 coordinates" "b.ini:7: grid: a grid varies one or two coordinates, not 3" \
  "[sweep]" "speed_rpm = 900" "[basins]" "y_p = -1, 1" "x = -1, 1" "v_x = -1, 1" "grid = 2, 2, 2"
one "random = 4294967297" "random: '4294967297' is out of range (starts per sweep point: 1 … 1000000000)" \
  "[sweep]" "speed_rpm = 900" "[basins]" "y_p = -1, 1" "random = 4294967297"
one "seed = 2^64" "seed: '18446744073709551616' is out of range (the random states' seed: 0 … 9007199254740992)" \
  "[sweep]" "speed_rpm = 900" "[basins]" "y_p = -1, 1" "random = 2" "seed = 18446744073709551616"
one "keep_timeseries = 2^64" "b.ini:4: keep_timeseries: job 18446744073709551616 does not exist (jobs 0–1)" \
  "[sweep]" "speed_rpm = 900, 1000" "[output]" "keep_timeseries = 18446744073709551616"
one "lin n = 2^64 + 2" "speed_rpm: 'lin(900, 1000, 18446744073709551618)': 18446744073709551618 values, more than --max-jobs" \
  "[sweep]" "speed_rpm = lin(900, 1000, 18446744073709551618)"
one "samples_per_period = 2^32 + 64" "b.ini:2: samples_per_period: 4294967360 is out of range [4, 100000]" \
  "[run]" "samples_per_period = 4294967360"
one "lyapunov = 2^64 + 1" "b.ini:2: lyapunov: 18446744073709551617 is out of range [0, 10]" \
  "[run]" "lyapunov = 18446744073709551617"
ok "spec counts, seeds, ids past their limits refused with the limit named"

# the SLURM scripts: N and the task id checked before anything runs; a fake srun runs
# the step here as srun would (its own options dropped)
mkdir "$T/bin"
printf '#!/bin/bash\nwhile [[ $1 == --* ]]; do shift; done\nexec "$@"\n' > "$T/bin/srun"
chmod +x "$T/bin/srun"
array() { # array TASK ARGS...: sweep_array.sh as task TASK of an array
  env PATH="$T/bin:$PATH" GEARSWEEP="$G" SLURM_ARRAY_TASK_ID="$1" SLURM_ARRAY_JOB_ID=7 SLURM_JOB_ID=8 \
    bash scripts/slurm/sweep_array.sh "${@:2}"
}
expect_refused "sweep_array.sh N = 2^32 + 2" "$shard_limit, not '2/4294967298'" array 2 "$T/s.ini" "$T/A" 4294967298
expect_refused "sweep_array.sh N = 2^64 + 2" "N = '18446744073709551618' is not a shard count" \
  array 2 "$T/s.ini" "$T/A" 18446744073709551618
for n in abc 0 -1 1.5 ""; do
  expect_refused "sweep_array.sh N = '$n'" "N = '$n' is not a shard count" array 1 "$T/s.ini" "$T/A" "$n"
done
expect_refused "sweep_array.sh task 4294967299 of 3" "array task '4294967299' outside 1-3" array 4294967299 "$T/s.ini" "$T/A" 3
expect_refused "sweep_array.sh task 0" "array task '0' outside 1-3" array 0 "$T/s.ini" "$T/A" 3
expect_refused "sweep_array.sh without N" "usage:" array 1 "$T/s.ini" "$T/A"
[ -e "$T/A" ] && fail "a refused sweep_array.sh wrote $T/A"
array 1 "$T/s.ini" "$T/A" 2 > /dev/null 2>&1 || fail "sweep_array.sh task 1 of 2 failed"
array 2 "$T/s.ini" "$T/A" 2 > /dev/null 2>&1 || fail "sweep_array.sh task 2 of 2 failed"
merge() { env GEARSWEEP="$G" bash scripts/slurm/sweep_merge.sh "$@"; }
for n in abc 0 -1 1.5 "" 99999999999; do
  expect_refused "sweep_merge.sh N = '$n'" "N = '$n' is not a shard count" merge "$T/A" "$n"
done
expect_refused "sweep_merge.sh without N" "usage:" merge "$T/A"
expect_refused "sweep_merge.sh N = 3 of 2 shards" "no journal of shard 3 of 3" merge "$T/A" 3
[ -e "$T/A/all" ] && fail "a refused sweep_merge.sh wrote $T/A/all"
merge "$T/A" 2 > /dev/null 2>&1 || fail "sweep_merge.sh of 2 shards failed"
"$G" run "$T/s.ini" -o "$T/whole" --quiet || fail "run whole"
same "$T/whole" "$T/A/all" summary.csv poincare.npy
ok "sweep_array.sh and sweep_merge.sh: bad N or task refused (exit 2), two shards merge to the whole run"
echo "PASS: whole numbers are read without wrapping"
