#!/usr/bin/env bash
# tier: fast, threads=2
# test_small_faults.sh — the small ways a command could mislead: output that did not reach
# stdout (a full disk) fails the command; SIGHUP stops a run as SIGINT and SIGTERM do (exit
# 130, resumable); temporaries a killed command left (NAME.tmp.PID of a dead PID) are removed
# when the next command writes there, a live process's are not; a shard's warnings are about
# its own jobs, and an empty shard says it is empty.
. "$(dirname "$0")/sweep_common.inc"

# ---- stdout on a full disk ----
tiny_spec "$T/s.ini"
"$G" expand "$T/s.ini" > /dev/full 2> "$T/err"; rc=$?
[ $rc -ne 0 ] || fail "expand > /dev/full: exit 0"
grep -qF "gearsweep expand: writing to standard output failed: No space left on device" "$T/err" ||
  fail "expand > /dev/full: $(cat "$T/err")"
for args in "params" "params --markdown" "--help" "run --help"; do
  "$G" $args > /dev/full 2> "$T/err" && fail "$args > /dev/full: exit 0"
  grep -qF "writing to standard output failed" "$T/err" || fail "$args > /dev/full: $(cat "$T/err")"
done
printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 60\nrecord_periods = 10\n[sweep]\nspeed_rpm = 900\n[basins]\ny_p = -30, 30\ngrid = 3\n' > "$T/b.ini"
"$G" run "$T/b.ini" -o "$T/B" --quiet || fail "run basins"
"$G" attractors "$T/B" > /dev/full 2> "$T/err" && fail "attractors > /dev/full: exit 0"
grep -qF "gearsweep attractors: writing to standard output failed" "$T/err" || fail "attractors > /dev/full: $(cat "$T/err")"
"$G" sim "$T/s.ini" --job 0 -o "$T/j0" > /dev/full 2> "$T/err" && fail "sim > /dev/full: exit 0"
"$G" expand "$T/s.ini" > "$T/table" 2> /dev/null || fail "expand to a file"
ok "expand, params, --help, attractors, sim > /dev/full: exit non-zero, saying so"

# ---- SIGHUP: as INT and TERM ----
printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 60\nrecord_periods = 10\n[sweep]\nspeed_rpm = 800:1300:20\n' > "$T/h.ini"
"$G" run "$T/h.ini" -o "$T/H" -j 1 --quiet 2> "$T/hup.err" & pid=$!
for _ in $(seq 300); do [ "$(stat -c %s "$T/H/journal.bin" 2> /dev/null || echo 0)" -gt 40 ] && break; sleep 0.1; done
kill -HUP "$pid"; wait "$pid"; rc=$?
[ $rc -eq 130 ] || fail "SIGHUP: exit $rc, expected 130 ($(cat "$T/hup.err"))"
grep -q "interrupted: .* jobs done; --resume runs the rest" "$T/hup.err" || fail "SIGHUP: $(cat "$T/hup.err")"
"$G" run "$T/h.ini" -o "$T/H" --resume -j 2 --quiet || fail "resume after SIGHUP"
"$G" run "$T/h.ini" -o "$T/H2" -j 2 --quiet || fail "run whole"
same "$T/H" "$T/H2" summary.csv poincare.npy
ok "SIGHUP stops a run with exit 130; --resume finishes it as a whole run"

# ---- temporaries of dead processes ----
sleep 0 & dead=$!; wait "$dead"
kill -0 "$dead" 2> /dev/null && fail "PID $dead still alive"
for f in attractors.csv basins.npy summary.csv; do echo half > "$T/B/$f.tmp.$dead"; done
echo live > "$T/B/poincare.npy.tmp.$$"
cp "$T/B/summary.csv" "$T/B.summary"
"$G" attractors "$T/B" > /dev/null 2>&1 || fail "attractors with stale temporaries"
ls "$T/B" | grep -q "\.tmp\.$dead\$" && fail "stale temporaries left: $(ls "$T/B")"
[ -e "$T/B/poincare.npy.tmp.$$" ] || fail "a live process's temporary was removed"
cmp -s "$T/B/summary.csv" "$T/B.summary" || fail "summary.csv changed"
rm "$T/B/poincare.npy.tmp.$$"
echo half > "$T/H/summary.csv.tmp.$dead"
"$G" run "$T/h.ini" -o "$T/H" --resume --quiet || fail "resume with a stale temporary"
[ -e "$T/H/summary.csv.tmp.$dead" ] && fail "run --resume left summary.csv.tmp.$dead"
echo half > "$T/j0/timeseries.npy.tmp.$dead"
"$G" sim "$T/s.ini" --job 0 -o "$T/j0" --force > /dev/null || fail "sim --force"
[ -e "$T/j0/timeseries.npy.tmp.$dead" ] && fail "sim --force left timeseries.npy.tmp.$dead"
ok "NAME.tmp.PID of a dead PID removed by attractors, run --resume and sim --force; a live one kept"

# ---- a shard's warnings are its own ----
printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 6\nrecord_periods = 4\ncontinuation = up\n[sweep]\nspeed_rpm = 800, 900\nbearing_clearance_um = 0, 20\n' > "$T/w.ini"
"$G" run "$T/w.ini" -o "$T/W3" --shard 3/3 --quiet 2> "$T/err" || fail "empty shard: $(cat "$T/err")"
grep -qF "shard 3/3 holds no jobs (the sweep's 2 chains go to shards 1–2)" "$T/err" || fail "empty shard: $(cat "$T/err")"
grep -q "job 0" "$T/err" && fail "an empty shard warns about job 0: $(cat "$T/err")"
"$G" run "$T/w.ini" -o "$T/W2" --shard 2/3 --quiet 2> "$T/err" || fail "shard 2/3"
grep -qF "the recording window of job 1 holds only 5 stroboscopic samples" "$T/err" || fail "shard 2/3: $(cat "$T/err")"
ok "an empty shard says it is empty; shard 2/3 warns about its own job 1"
echo "PASS: no small fault goes unsaid"
