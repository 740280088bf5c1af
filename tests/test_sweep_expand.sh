#!/usr/bin/env bash
# tier: fast
# test_sweep_expand.sh — `gearsweep expand`: the job table and count; refusals with FILE:LINE
# before anything runs (zip mismatch, empty range, more than --max-jobs).
. "$(dirname "$0")/sweep_common.inc"

printf '[sweep]\nspeed_rpm = 400:800:200\nbacklash_um = 0.1:0.3:0.1\n' > "$T/a.ini"
"$G" expand "$T/a.ini" > "$T/a.csv" 2> "$T/a.err" || fail "expand failed: $(cat "$T/a.err")"
[ "$(head -1 "$T/a.csv")" = "job,speed_rpm,backlash_um" ] || fail "header: $(head -1 "$T/a.csv")"
# 3 speeds × 3 backlash values (0.1:0.3:0.1 is three values despite rounding)
[ "$(tail -n +2 "$T/a.csv" | wc -l)" -eq 9 ] || fail "expected 9 jobs: $(cat "$T/a.csv")"
grep -q '^9 jobs\|: 9 jobs' "$T/a.err" || fail "count not printed: $(cat "$T/a.err")"
# first axis slowest: job 4 is the second speed and the second backlash value
[ "$(sed -n 6p "$T/a.csv")" = "4,600,0.2" ] || fail "job 4 row: $(sed -n 6p "$T/a.csv")"
[ "$(tail -1 "$T/a.csv")" = "8,800,0.3" ] || fail "last row: $(tail -1 "$T/a.csv")"
ok "expand table and count"

printf '[sweep]\nmode = zip\nspeed_rpm = 400, 500\n\ntorque_Nm = 1, 2, 3\n' > "$T/zip.ini"
"$G" expand "$T/zip.ini" > /dev/null 2> "$T/zip.err"; rc=$?
[ $rc -eq 2 ] || fail "zip mismatch: exit $rc"
grep -q "$T/zip.ini:5: torque_Nm" "$T/zip.err" || fail "zip mismatch message: $(cat "$T/zip.err")"
ok "zip mismatch refused at its line"

printf '[model]\ntorque_Nm = 5\n[sweep]\nspeed_rpm = 900:500:100\n' > "$T/empty.ini"
"$G" expand "$T/empty.ini" > /dev/null 2> "$T/empty.err"; rc=$?
[ $rc -eq 2 ] && grep -q "$T/empty.ini:4: speed_rpm" "$T/empty.err" || fail "empty range: exit $rc, $(cat "$T/empty.err")"
ok "empty range refused at its line"

printf '[sweep]\nspeed_rpm = 400:800:100\nbacklash_um = 0, 10\n' > "$T/big.ini"
"$G" expand "$T/big.ini" --max-jobs 6 > /dev/null 2> "$T/big.err"; rc=$?
[ $rc -eq 2 ] && grep -q "$T/big.ini:3: .*max-jobs" "$T/big.err" || fail "max-jobs (expand): exit $rc, $(cat "$T/big.err")"
"$G" run "$T/big.ini" -o "$T/big_out" --max-jobs 6 2> "$T/big2.err"; rc=$?
[ $rc -eq 2 ] || fail "max-jobs (run): exit $rc"
[ ! -e "$T/big_out" ] || fail "a refused sweep created its output directory"
"$G" expand "$T/big.ini" --max-jobs 10 > /dev/null 2>&1 || fail "10 jobs within --max-jobs 10 refused"
ok "more than --max-jobs refused before anything runs"

printf '[sweep]\nspeed_rpm = 400, -5\n' > "$T/range.ini"
"$G" run "$T/range.ini" -o "$T/range_out" 2> "$T/range.err"; rc=$?
[ $rc -eq 2 ] && grep -q "$T/range.ini:2: speed_rpm" "$T/range.err" || fail "bad axis value: exit $rc, $(cat "$T/range.err")"
ok "axis values validated like [model] values"
