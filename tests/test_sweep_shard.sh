#!/usr/bin/env bash
# tier: fast, threads=2
# test_sweep_shard.sh — `run --shard K/N` and `merge`: 3 shards merged are byte-identical to one
# run (without and with continuation chains); gaps, overlaps and different specs refused.
. "$(dirname "$0")/sweep_common.inc"

for variant in plain both; do
  if [ $variant = both ]; then tiny_spec "$T/$variant.ini" "continuation = both"; else tiny_spec "$T/$variant.ini"; fi
  printf '[output]\nkeep_timeseries = 1\n' >> "$T/$variant.ini"
  "$G" run "$T/$variant.ini" -o "$T/$variant.one" -j 2 --quiet || fail "$variant: single run"
  for k in 1 2 3; do
    "$G" run "$T/$variant.ini" -o "$T/$variant.s$k" --shard $k/3 -j 1 --quiet || fail "$variant: shard $k/3"
  done
  # each shard holds only its part
  rows=0
  for k in 1 2 3; do rows=$((rows + $(tail -n +2 "$T/$variant.s$k/summary.csv" | wc -l))); done
  total=$(tail -n +2 "$T/$variant.one/summary.csv" | wc -l)
  [ $rows -eq "$total" ] || fail "$variant: shards hold $rows rows, one run $total"
  "$G" merge "$T/$variant.s3" "$T/$variant.s1" "$T/$variant.s2" -o "$T/$variant.m" 2> "$T/merge.err" ||
    fail "$variant: merge: $(cat "$T/merge.err")"
  same "$T/$variant.one" "$T/$variant.m" summary.csv poincare.npy
  if [ $variant = both ]; then same "$T/$variant.one" "$T/$variant.m" timeseries_1_up.npy timeseries_1_down.npy
  else same "$T/$variant.one" "$T/$variant.m" timeseries_1.npy; fi
  ok "$variant: 3 shards merged = one run"
done

"$G" merge "$T/plain.s1" "$T/plain.s2" -o "$T/gap" 2> "$T/gap.err"; rc=$?
[ $rc -eq 2 ] && grep -q "none of the shards" "$T/gap.err" || fail "gap: exit $rc, $(cat "$T/gap.err")"
[ ! -e "$T/gap" ] || fail "a refused merge created its output"
"$G" merge "$T/plain.s1" "$T/plain.s2" "$T/plain.s3" "$T/plain.s2" -o "$T/ovl" 2> "$T/ovl.err"; rc=$?
[ $rc -eq 2 ] && grep -q "overlap" "$T/ovl.err" || fail "overlap: exit $rc, $(cat "$T/ovl.err")"
"$G" merge "$T/plain.s1" "$T/plain.s2" "$T/both.s3" -o "$T/mix" 2> "$T/mix.err"; rc=$?
[ $rc -eq 2 ] && grep -q "different specs" "$T/mix.err" || fail "different specs: exit $rc, $(cat "$T/mix.err")"
# a shard resumed must be the same shard
"$G" run "$T/plain.ini" -o "$T/plain.s1" --shard 2/3 --resume --quiet 2> "$T/sh.err"; rc=$?
[ $rc -eq 2 ] && grep -q "shard 1/3" "$T/sh.err" || fail "resume as another shard: exit $rc, $(cat "$T/sh.err")"
ok "gaps, overlaps, different specs and shard mix-ups refused"

# shards holding failed jobs: each shard and the merge finish, and exit 3 like one run
printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 20\nrecord_periods = 10\nlyapunov = 0\n[sweep]\nmax_steps = 1e8, 50\nspeed_rpm = 900, 1000\n' > "$T/f.ini"
for k in 1 2; do
  "$G" run "$T/f.ini" -o "$T/f.s$k" --shard $k/2 -j 1 --quiet; rc=$?
  [ $rc -eq 3 ] || fail "shard $k/2 with a failed job: exit $rc, expected 3"
done
"$G" merge "$T/f.s1" "$T/f.s2" -o "$T/f.m" 2> "$T/fm.err"; rc=$?
[ $rc -eq 3 ] && grep -q "(2 failed)" "$T/fm.err" || fail "merge with failed jobs: exit $rc, $(cat "$T/fm.err")"
[ "$(tail -n +2 "$T/f.m/summary.csv" | cut -d, -f4 | tr '\n' ' ')" = "ok ok step_limit step_limit " ] ||
  fail "merged statuses: $(cut -d, -f1-4 "$T/f.m/summary.csv")"
ok "failed jobs: shards and merge exit 3 with complete files"
