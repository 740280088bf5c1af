#!/usr/bin/env bash
# tier: fast, threads=2
# test_sim_job.sh — `gearsweep sim SPEC --job N` re-runs job N of a sweep: its summary row equals
# the sweep's row for that job byte for byte (found by its key columns in the sweep's
# summary.csv), its time history equals the one the sweep kept; with continuation the start
# state comes from the run directory's journal (`--from RUNDIR`, or RUNDIR as SPEC), so that
# every job of both chains is reproduced.  Bad uses are refused with exit 2.
. "$(dirname "$0")/sweep_common.inc"

# row_of SUMMARY JOB [DIRECTION]: the sweep's row whose job (and direction) column match
row_of() {
  awk -F, -v j="$2" -v d="${3:-}" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "direction") dc = i; next }
    $1 == j && (d == "" || $dc == d)' "$1"
}
check_job() { # check_job NAME SWEEPDIR JOB DIRECTION SIMDIR: sim's row is the sweep's row
  local got want
  got=$(tail -n +2 "$5/summary.csv")
  want=$(row_of "$2/summary.csv" "$3" "$4")
  [ -n "$want" ] || fail "$1: no row for job $3 $4 in $2/summary.csv"
  [ "$got" = "$want" ] || fail "$1: job $3 $4: sim's row differs from the sweep's:
    sim:   $got
    sweep: $want"
  [ "$(head -1 "$5/summary.csv")" = "$(head -1 "$2/summary.csv")" ] || fail "$1: header differs"
}

# a plain grid sweep: every job alone equals its row
{ printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 60\nrecord_periods = 10\n'
  printf '[sweep]\nspeed_rpm = 800:1300:100\nbearing_clearance_um = 0, 20\n[output]\nkeep_timeseries = 3\n'; } > "$T/plain.ini"
"$G" run "$T/plain.ini" -o "$T/plain" -j 2 --quiet || fail "run plain"
n=$("$G" expand "$T/plain.ini" 2>/dev/null | tail -n +2 | wc -l)
for j in 0 3 $((n - 1)); do
  "$G" sim "$T/plain.ini" --job $j -o "$T/p$j" > "$T/out" || fail "sim --job $j: $(cat "$T/out")"
  check_job "plain" "$T/plain" $j "" "$T/p$j"
done
cmp -s "$T/p3/timeseries.npy" "$T/plain/timeseries_3.npy" || fail "job 3's time history differs from the kept one"
ok "plain sweep: jobs 0, 3, $((n - 1)) re-run equal their rows; job 3's time history equals the kept one"

# continuation = both: from the journal every unit of both chains is reproduced
{ printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 60\nrecord_periods = 10\ncontinuation = both\n'
  printf '[sweep]\nspeed_rpm = 800:1100:100\nbearing_clearance_um = 0, 20\n[output]\nkeep_timeseries = 5\n'; } > "$T/both.ini"
"$G" run "$T/both.ini" -o "$T/both" -j 2 --quiet || fail "run both"
n=$("$G" expand "$T/both.ini" 2>/dev/null | tail -n +2 | wc -l)
for j in $(seq 0 $((n - 1))); do
  for d in up down; do
    "$G" sim "$T/both" --job $j --direction $d -o "$T/b${j}$d" > "$T/out" || fail "sim RUNDIR --job $j $d: $(cat "$T/out")"
    check_job "both" "$T/both" $j $d "$T/b${j}$d"
  done
done
cmp -s "$T/b5up/timeseries.npy" "$T/both/timeseries_5_up.npy" || fail "job 5 up: time history differs from the kept one"
cmp -s "$T/b5down/timeseries.npy" "$T/both/timeseries_5_down.npy" || fail "job 5 down: time history differs"
ok "continuation = both: all $n jobs × 2 directions re-run from the journal equal their rows"
# the same with SPEC and --from
"$G" sim "$T/both.ini" --job 3 --direction down --from "$T/both" -o "$T/f3" > "$T/out" || fail "sim SPEC --from"
grep -q "starts from the final state of job 5 down" "$T/out" || fail "sim --from: the chain's state: $(cat "$T/out")"
check_job "--from" "$T/both" 3 down "$T/f3"
# without the run directory a job inside its chain starts from rest, and says so
"$G" sim "$T/both.ini" --job 3 --direction up -o "$T/r3" > /dev/null 2> "$T/err" || fail "sim --job from rest"
grep -qF "warning: job 3 runs from rest" "$T/err" || fail "no warning of a start from rest: $(cat "$T/err")"
ok "sim SPEC --job --from RUNDIR equals the row; without --from a warning"

expect_refused() {
  local name=$1 pat=$2; shift 2
  "$@" > "$T/out" 2> "$T/err"; local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2 ($(cat "$T/err"))"
  grep -qF -- "$pat" "$T/err" || fail "$name: message lacks '$pat': $(cat "$T/err")"
}
expect_refused "job out of range" "--job $n: " "$G" sim "$T/both.ini" --job $n --direction up -o "$T/x1"
expect_refused "both without --direction" "say --direction up or --direction down" "$G" sim "$T/both.ini" --job 1 -o "$T/x2"
expect_refused "--direction without both" "only for a sweep with continuation = both" \
  "$G" sim "$T/plain.ini" --job 1 --direction up -o "$T/x3"
expect_refused "--from of another sweep" "journal of another spec" \
  "$G" sim "$T/both.ini" --job 3 --direction up --from "$T/plain" -o "$T/x4"
expect_refused "--direction without --job" "needs --job N" "$G" sim --direction up -o "$T/x5"
expect_refused "a sweep spec without --job" "--job N" "$G" sim "$T/plain.ini" -o "$T/x6"
expect_refused "a run directory without --job" "sim RUNDIR --job N" "$G" sim "$T/plain" -o "$T/x6"
# a journal that lacks the job before this one: its start state is unknown
cp -r "$T/both" "$T/cut" && truncate -s 40 "$T/cut/journal.bin"
expect_refused "journal without the predecessor" "is not in the journal" "$G" sim "$T/cut" --job 3 --direction up -o "$T/x7"
for x in 1 2 3 4 5 6 7; do [ -e "$T/x$x" ] && fail "a refused sim created $T/x$x"; done
ok "bad uses of --job refused (exit 2), no directory created"
echo "PASS: sim --job N re-runs a sweep's job"
