#!/usr/bin/env bash
# tier: fast, threads=2
# test_sweep_resume.sh — nothing lost: a run killed with SIGKILL midway and --resume'd equals an
# uninterrupted run (also along continuation chains); a torn journal tail is discarded;
# SIGINT stops cleanly with exit 130 and resumes; a changed spec or a used directory is refused.
. "$(dirname "$0")/sweep_common.inc"

# continuation = both: a resumed chain must pick up the journaled final state exactly
tiny_spec "$T/s.ini" "continuation = both"
"$G" run "$T/s.ini" -o "$T/ref" -j 2 --quiet || fail "reference run"

journal_records() { # bytes past the 40-byte header
  local n; n=$(stat -c %s "$1/journal.bin" 2>/dev/null || echo 0); echo $((n > 40 ? n - 40 : 0))
}
# start a run and kill it with signal $2 once its journal holds a record or two
run_and_kill() { # DIR SIGNAL [more signals after 50 ms]
  local dir=$1 sig=$2
  "$G" run "$T/s.ini" -o "$dir" -j 1 --quiet 2> "$dir.err" &
  local pid=$! i=0
  while [ "$(journal_records "$dir")" -lt 3000 ] && [ $i -lt 2000 ]; do sleep 0.01; i=$((i + 1)); done
  kill -"$sig" $pid 2>/dev/null
  [ $# -gt 2 ] && { sleep 0.05; kill -"$3" $pid 2>/dev/null; }
  { wait $pid; } 2>/dev/null
}

run_and_kill "$T/k" KILL; rc=$?
[ $rc -eq 137 ] || fail "kill -9: exit $rc (the run finished before it was killed?)"
[ ! -e "$T/k/summary.csv" ] || fail "killed run wrote summary.csv"
"$G" run "$T/s.ini" -o "$T/k" --resume -j 2 --quiet || fail "resume after kill -9"
same "$T/ref" "$T/k" summary.csv poincare.npy
ok "kill -9 midway, then --resume: identical to an uninterrupted run"

# a torn last record (power loss mid-write) is cut off and that unit re-run
run_and_kill "$T/t" KILL
n=$(stat -c %s "$T/t/journal.bin")
truncate -s $((n - 100)) "$T/t/journal.bin"
printf 'GJCR\377\377' >> "$T/t/journal.bin"   # and some garbage after it
"$G" run "$T/s.ini" -o "$T/t" --resume -j 2 --quiet || fail "resume after a torn record"
same "$T/ref" "$T/t" summary.csv poincare.npy
ok "torn journal tail discarded"

# SIGINT: stop dispatching, finish the running job, write what is done, exit 130
run_and_kill "$T/i" INT; rc=$?
[ $rc -eq 130 ] || fail "SIGINT: exit $rc ($(cat "$T/i.err"))"
done_rows=$(tail -n +2 "$T/i/summary.csv" | wc -l)
[ "$done_rows" -ge 1 ] && [ "$done_rows" -lt 24 ] || fail "SIGINT: summary.csv has $done_rows rows"
"$G" run "$T/s.ini" -o "$T/i" --resume --quiet || fail "resume after SIGINT"
same "$T/ref" "$T/i" summary.csv poincare.npy
ok "SIGINT: exit 130 with what is done written, resumable"

# a second signal abandons the running jobs (and still leaves a resumable directory)
run_and_kill "$T/ii" INT TERM; rc=$?
[ $rc -eq 130 ] || fail "second signal: exit $rc"
"$G" run "$T/s.ini" -o "$T/ii" --resume --quiet || fail "resume after two signals"
same "$T/ref" "$T/ii" summary.csv poincare.npy
ok "second signal: abandoned, resumable"

# resuming with a changed spec is refused; a fresh run into a used directory too
sed 's/^record_periods = 10$/record_periods = 12/' "$T/s.ini" > "$T/s2.ini"
cmp -s "$T/s.ini" "$T/s2.ini" && fail "test set-up: s2.ini unchanged"
"$G" run "$T/s2.ini" -o "$T/k" --resume --quiet 2> "$T/chg.err"; rc=$?
[ $rc -eq 2 ] && grep -q "spec changed" "$T/chg.err" || fail "changed spec: exit $rc, $(cat "$T/chg.err")"
"$G" run "$T/s.ini" -o "$T/k" --quiet 2> "$T/used.err"; rc=$?
[ $rc -eq 2 ] && grep -q -- "--resume" "$T/used.err" || fail "used directory: exit $rc, $(cat "$T/used.err")"
# resuming a finished run runs nothing and changes nothing
"$G" run "$T/s.ini" -o "$T/k" --resume --quiet || fail "resume of a finished run"
same "$T/ref" "$T/k" summary.csv poincare.npy
ok "changed spec and used directory refused"

# one run per directory: a second one (say a requeued batch task) is refused while the first works
"$G" run "$T/s.ini" -o "$T/busy" -j 1 --quiet & pid=$!
i=0; while [ "$(journal_records "$T/busy")" -lt 1 ] && [ $i -lt 2000 ]; do sleep 0.01; i=$((i + 1)); done
"$G" run "$T/s.ini" -o "$T/busy" --resume --quiet 2> "$T/busy.err"; rc=$?
kill -KILL $pid 2>/dev/null; { wait $pid; } 2>/dev/null
[ $rc -eq 2 ] && grep -q "another gearsweep run" "$T/busy.err" || fail "concurrent run: exit $rc, $(cat "$T/busy.err")"
"$G" run "$T/s.ini" -o "$T/busy" --resume --quiet || fail "resume once the other run is gone"
same "$T/ref" "$T/busy" summary.csv poincare.npy
ok "a second run in a busy directory refused"

# --resume starts a sweep whose directory does not exist yet, or holds only its start (a crash
# before anything ran), so that batch scripts can always pass it
"$G" run "$T/s.ini" -o "$T/new" --resume --quiet || fail "--resume into a new directory"
same "$T/ref" "$T/new" summary.csv poincare.npy
mkdir "$T/early"; cp "$T/s.ini" "$T/early/spec.ini"; : > "$T/early/run.lock"
"$G" run "$T/s.ini" -o "$T/early" --resume --quiet || fail "--resume after a crash before the manifest"
same "$T/ref" "$T/early" summary.csv poincare.npy
ok "--resume starts a sweep that never began"
