#!/usr/bin/env bash
# test_slurm.sh — the shipped scripts/slurm/ files on a real one-node SLURM cluster (munged,
# slurmctld, slurmd on this host, everything under one temporary directory):
#   1. a 40-job sweep with continuation as a 4-task array, then the dependent merge:
#      summary.csv and poincare.npy byte-identical to one local `gearsweep run`;
#   2. a task requeued mid-shard (scontrol requeue: SIGTERM, SIGKILL after KillWait) resumes
#      from its journal; the merge is still byte-identical and the shard's journal holds
#      every one of its jobs exactly once;
#   3. a shard with a job that hits max_steps: that task exits 3, the merge writes complete
#      files and exits 3 with the failed count (sweeps/README.md, "What a run writes");
#   4. a task cancelled before it ran, another cancelled mid-shard: the merge refuses
#      (exit 2, writes nothing) until both are submitted again, then is byte-identical.
# On exit, also on failure: the jobs left are cancelled, the daemons stopped by pid, and it
# fails if a process of the cluster is still alive or anything changed in the system's
# SLURM and munge directories.  Exits non-zero, saying why, if this host cannot run slurmd.
# Usage: tests/slurm/test_slurm.sh [BUILD_DIR]     (make test-slurm)
set -u
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-build}
case "$build" in /*) ;; *) build="$repo/$build" ;; esac
G=$build/gearsweep
export GEARSWEEP=$G             # sweep_array.sh and sweep_merge.sh run this program
SLURM_DIR=$repo/scripts/slurm
if [ "${GS_SLURM_CHECKS:-}" = 1 ]; then T=$GS_SLURM_DIR; else T=$(mktemp -d /tmp/gs_slurm.XXXXXX); fi
. "$repo/tests/slurm/cluster.inc"

fail() { echo "FAIL: $*" >&2; exit 1; }
ok() { echo "ok: $*"; }
log() { cluster_log "$@"; }
[ -x "$G" ] || fail "$G not built"
if [ "$(id -u)" -ne 0 ]; then
  echo "test-slurm: NOT RUN — slurmd and slurmctld need root here (uid $(id -u)); run it as root" >&2
  rm -rf "$T"; exit 1
fi

# where SLURM and munge keep things by default: none of it may change
system_paths=(/etc/slurm /etc/munge /var/spool/slurm /var/spool/slurmd /var/spool/slurmctld /var/spool/slurm-llnl
              /var/log/slurm /var/log/slurm-llnl /var/log/munge /var/lib/munge /run/munge /var/run/munge
              /run/slurm /run/slurmctld /run/slurmd /var/run/slurm /var/lib/slurm /var/lib/slurm-llnl)
system_state() {
  local p
  for p in "${system_paths[@]}"; do
    if [ -e "$p" ]; then find "$p" -printf '%p %y %s %T@\n'; else echo "$p absent"; fi
  done | sort
}
repo_state() { (cd "$repo" && git status --porcelain --untracked-files=all 2>/dev/null | grep -v '^?? build/'); }

finish() {
  local rc=$? pids
  trap - EXIT INT TERM
  cluster_stop
  pids=$(leftover_processes "$T/cluster")
  if [ -n "$pids" ]; then
    echo "FAIL: processes of the cluster still running after shutdown:" >&2
    ps -o pid,ppid,cmd -p $pids >&2
    kill -KILL $pids 2>/dev/null
    rc=1
  else
    log "shutdown: no process of the cluster left"
  fi
  system_state > "$T/system.after"
  if ! cmp -s "$T/system.before" "$T/system.after"; then
    echo "FAIL: the test changed files outside $T:" >&2
    diff "$T/system.before" "$T/system.after" >&2
    rc=1
  fi
  repo_state > "$T/repo.after"
  if ! cmp -s "$T/repo.before" "$T/repo.after"; then
    echo "FAIL: the test changed the working tree:" >&2
    diff "$T/repo.before" "$T/repo.after" >&2
    rc=1
  fi
  [ $rc -eq 0 ] && log "nothing written outside $T"
  if [ $rc -ne 0 ] && [ -d "$T/cluster/log" ]; then
    echo "--- last lines of the daemons' logs" >&2
    tail -n 15 "$T"/cluster/log/*.log >&2
  fi
  rm -rf "$T"
  exit $rc
}
if [ "${GS_SLURM_CHECKS:-}" != 1 ]; then
  system_state > "$T/system.before"
  repo_state > "$T/repo.before"
  trap finish EXIT
  cluster_start "$T/cluster" || { echo "test-slurm: NOT RUN — this host cannot run the SLURM test cluster" >&2; exit 1; }
  # the checks run in a child, so that a signal finds this shell waiting (and the trap safe)
  GS_SLURM_CHECKS=1 GS_SLURM_DIR=$T bash "$0" "$build" &
  checks=$!
  descendants() { local c; for c in $(ps -o pid= --ppid "$1"); do echo "$c"; descendants "$c"; done; }
  # on a signal: the checks and what they run stop first; the jobs go with cluster_stop
  trap 'kill -TERM $checks $(descendants $checks) 2>/dev/null; wait $checks; exit 130' INT TERM
  wait $checks
  exit $?
fi

cluster_owner=$PPID   # the shell that owns the cluster: without it, stop waiting
mkdir "$T/work"
cd "$T/work" || fail "cd $T/work"

# submit.sh SPEC OUT N 1 → array and merge job ids in $array, $merge
submit() {
  local line
  line=$("$SLURM_DIR/submit.sh" "$@") || fail "submit.sh $*"
  echo "$line"
  array=$(sed -n 's/^array job \([0-9]*\) .*/\1/p' <<< "$line")
  merge=$(sed -n 's/.* merge job \([0-9]*\) .*/\1/p' <<< "$line")
  [ -n "$array" ] && [ -n "$merge" ] || fail "submit.sh printed no job ids: $line"
}
finished() { [ -z "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]; }
# wait_jobs SECONDS JOBID...: until none of them is pending or running
wait_jobs() {
  local s=$1 j; shift
  for j in "$@"; do wait_for "$s" finished "$j" || { squeue; fail "job $j not done after $s s"; }; done
}
# field JOBID KEY: KEY=value from `scontrol show job` (one line per array task: use TASKID)
field() { scontrol -o show job "$1" | tr ' ' '\n' | sed -n "s/^$2=//p" | head -1; }
# report ARRAY N: state and exit code of each task
report() {
  local k state
  for k in $(seq 1 "$2"); do
    state=$(field "${1}_$k" JobState)
    if [ -z "$state" ]; then log "  task ${1}_$k: no record (cancelled while pending)"; continue; fi
    log "  task ${1}_$k: $state, exit $(field "${1}_$k" ExitCode), restarts $(field "${1}_$k" Restarts)"
  done
}
# compare DIR_A DIR_B FILE...: byte for byte, logged
compare() {
  local a=$1 b=$2 f; shift 2
  for f in "$@"; do
    [ -f "$a/$f" ] && [ -f "$b/$f" ] || fail "compare: $a/$f or $b/$f missing"
    cmp "$a/$f" "$b/$f" || fail "$b/$f differs from $a/$f"
    log "  cmp $f: byte-identical ($(stat -c %s "$b/$f") bytes, sha256 $(sha256sum < "$b/$f" | cut -c1-16))"
  done
}
records() { /usr/bin/python3 "$repo/tests/slurm/journal_units.py" "$1" 2>/dev/null | wc -l; }

# ---- 1. array + merge = one run, with continuation chains
cat > A.ini <<'EOF'
[model]
torque_fluct = 0
[run]
transient_periods = 60
record_periods = 10
continuation = both
[sweep]
speed_rpm = 800:1700:100
bearing_clearance_um = 0, 10, 20, 40
EOF
"$G" run A.ini -o A.local -j 2 --quiet || fail "local run of A.ini"
log "1. A.ini (40 jobs, continuation both, 8 chains) as 4 shards"
submit A.ini A 4 1
wait_jobs 120 "$array" "$merge"
report "$array" 4
log "  merge job $merge: $(field "$merge" JobState), exit $(field "$merge" ExitCode)"
for k in 1 2 3 4; do [ "$(field "${array}_$k" ExitCode)" = 0:0 ] || fail "task ${array}_$k: $(cat A/logs/shard_$k.out)"; done
[ "$(field "$merge" ExitCode)" = 0:0 ] || fail "merge: $(cat A/logs/merge.out)"
sed 's/^/  | /' A/logs/merge.out
compare A.local A/all summary.csv poincare.npy
ok "4-task array then merge: byte-identical to one local run"

# ---- 2. a task requeued mid-shard resumes from its journal
cat > B.ini <<'EOF'
[run]
transient_periods = 30
record_periods = 8
[sweep]
speed_rpm = 600:1300:100
bearing_clearance_um = 0, 10, 20
EOF
"$G" run B.ini -o B.local -j 2 --quiet || fail "local run of B.ini"
per_shard=$(( $("$G" expand B.ini 2>/dev/null | tail -n +2 | wc -l) / 4 ))
log "2. B.ini (24 jobs, $per_shard a shard) as 4 shards; task 2 requeued once its journal holds a job"
submit B.ini B 4 1
task=${array}_2
running_with_record() { [ "$(field "$task" JobState)" = RUNNING ] && [ "$(records B/shard_2)" -ge 1 ]; }
wait_for 60 running_with_record || fail "task $task never ran with a journaled job ($(field "$task" JobState); B/shard_2: $(/usr/bin/python3 "$repo/tests/slurm/journal_units.py" B/shard_2 2>&1 | tail -1))"
log "  task $task RUNNING with $(records B/shard_2) of $per_shard jobs journaled: scontrol requeue $task"
scontrol requeue "$task" || fail "scontrol requeue $task"
left_running() { [ "$(field "$task" JobState)" = PENDING ]; }
wait_for 30 left_running || fail "task $task still running after requeue"
# the first attempt has stopped (its gearsweep is gone once slurmd has ended the job)
at_kill=$(records B/shard_2)
log "  task $task: $(field "$task" JobState), restarts $(field "$task" Restarts), $at_kill of $per_shard jobs journaled"
[ "$at_kill" -lt "$per_shard" ] || fail "the requeue came too late: the shard had finished"
wait_jobs 180 "$array" "$merge"
report "$array" 4
log "  merge job $merge: $(field "$merge" JobState), exit $(field "$merge" ExitCode)"
[ "$(field "$task" Restarts)" = 1 ] || fail "task $task restarts $(field "$task" Restarts), expected 1"
[ "$(grep -c ' attempt ' B/logs/shard_2.out)" = 2 ] && grep -q ' attempt 2 ' B/logs/shard_2.out ||
  fail "task $task log does not show two attempts: $(cat B/logs/shard_2.out)"
sed 's/^/  | /' B/logs/shard_2.out
for k in 1 2 3 4; do [ "$(field "${array}_$k" ExitCode)" = 0:0 ] || fail "task ${array}_$k: $(cat B/logs/shard_$k.out)"; done
[ "$(field "$merge" ExitCode)" = 0:0 ] || fail "merge: $(cat B/logs/merge.out)"
/usr/bin/python3 "$repo/tests/slurm/journal_units.py" B/shard_2 > B.units || fail "B/shard_2/journal.bin: $(cat B.units)"
sort -n B.units > B.units.sorted
seq 1 4 23 > B.units.want      # shard 2/4: jobs j with j mod 4 = 1
cmp -s B.units.sorted B.units.want ||
  fail "B/shard_2/journal.bin holds units $(tr '\n' ' ' < B.units), expected each of $(tr '\n' ' ' < B.units.want) once"
log "  B/shard_2/journal.bin: units $(tr '\n' ' ' < B.units)— each of the shard's $per_shard jobs once ($at_kill before the requeue)"
compare B.local B/all summary.csv poincare.npy
ok "requeued mid-shard: resumed from the journal, no job run twice, merge byte-identical"

# ---- 3. a shard with a failed job: the task exits 3, the merge exits 3 with complete files
cat > C.ini <<'EOF'
[model]
torque_fluct = 0
[run]
transient_periods = 20
record_periods = 10
lyapunov = 0
[sweep]
speed_rpm = 800, 900, 1000, 1100
max_steps = 1e8, 1e8, 50, 1e8
mode = zip
EOF
"$G" run C.ini -o C.local -j 2 --quiet 2> C.local.err; rc=$?
[ $rc -eq 3 ] || fail "local run of C.ini: exit $rc, expected 3 ($(cat C.local.err))"
log "3. C.ini (4 jobs, job 2 with max_steps = 50, in shard 3) as 4 shards"
submit C.ini C 4 1
wait_jobs 60 "$array" "$merge"
report "$array" 4
log "  merge job $merge: $(field "$merge" JobState), exit $(field "$merge" ExitCode)"
for k in 1 2 4; do [ "$(field "${array}_$k" ExitCode)" = 0:0 ] || fail "task ${array}_$k: $(cat C/logs/shard_$k.out)"; done
[ "$(field "${array}_3" ExitCode)" = 3:0 ] || fail "task ${array}_3: exit $(field "${array}_3" ExitCode), expected 3"
grep -q "1 of 1 job failed" C/logs/shard_3.out || fail "task ${array}_3 log: $(cat C/logs/shard_3.out)"
[ "$(field "$merge" ExitCode)" = 3:0 ] || fail "merge exit $(field "$merge" ExitCode), expected 3: $(cat C/logs/merge.out)"
grep -q "gearsweep merge: 4 shards, 4 jobs (1 failed)" C/logs/merge.out || fail "merge log: $(cat C/logs/merge.out)"
sed 's/^/  | /' C/logs/shard_3.out C/logs/merge.out
[ "$(tail -n +2 C/all/summary.csv | cut -d, -f4 | tr '\n' ' ')" = "ok ok step_limit ok " ] ||
  fail "merged statuses: $(cut -d, -f1-4 C/all/summary.csv)"
compare C.local C/all summary.csv poincare.npy
ok "failed job: its task exits 3, the merge exits 3 with the complete files of one run"

# ---- 4. shards that never ran or did not finish: the merge refuses; run again, they resume
log "4. B.ini as 4 shards on a drained node: task 1 cancelled while pending, node resumed, task 4 cancelled mid-shard"
node=$(hostname -s)
scontrol update NodeName="$node" State=DRAIN Reason=gearsweep-test || fail "drain $node"
submit B.ini D 4 1
scancel "${array}_1" || fail "scancel ${array}_1"
scontrol update NodeName="$node" State=RESUME || fail "resume $node"
task=${array}_4
running_with_record() { [ "$(field "$task" JobState)" = RUNNING ] && [ "$(records D/shard_4)" -ge 1 ]; }
wait_for 60 running_with_record || fail "task $task never ran with a journaled job ($(field "$task" JobState); D/shard_4: $(/usr/bin/python3 "$repo/tests/slurm/journal_units.py" D/shard_4 2>&1 | tail -1))"
scancel "$task" || fail "scancel $task"
log "  scancel $task with $(records D/shard_4) of $per_shard jobs journaled"
wait_jobs 120 "$array" "$merge"
report "$array" 4
log "  merge job $merge: $(field "$merge" JobState), exit $(field "$merge" ExitCode)"
[ ! -e D/shard_1 ] || fail "task ${array}_1 ran"
[ "$(field "$task" JobState)" = CANCELLED ] || fail "task $task: $(field "$task" JobState)"
[ "$(field "$merge" ExitCode)" = 2:0 ] || fail "merge exit $(field "$merge" ExitCode), expected 2: $(cat D/logs/merge.out)"
grep -q "no journal of shard 1 of 4 (never ran)" D/logs/merge.out || fail "merge log: $(cat D/logs/merge.out)"
[ ! -e D/all ] || fail "the refused merge created D/all"
sed 's/^/  | /' D/logs/merge.out
ok "a shard that never ran: the merge refuses (exit 2), names the task, writes nothing"

submit B.ini D 4 1 1
wait_jobs 120 "$array" "$merge"
log "  task ${array}_1: $(field "${array}_1" JobState), exit $(field "${array}_1" ExitCode); merge job $merge: exit $(field "$merge" ExitCode)"
[ "$(field "${array}_1" ExitCode)" = 0:0 ] || fail "task ${array}_1: $(cat D/logs/shard_1.out)"
[ "$(field "$merge" ExitCode)" = 2:0 ] || fail "merge exit $(field "$merge" ExitCode), expected 2: $(cat D/logs/merge.out)"
grep -q "none of the shards" D/logs/merge.out || fail "merge log: $(cat D/logs/merge.out)"
[ ! -e D/all ] || fail "the refused merge created D/all"
tail -n 2 D/logs/merge.out | sed 's/^/  | /'
ok "an unfinished shard: the merge refuses (exit 2) and writes nothing"

submit B.ini D 4 1 4
wait_jobs 120 "$array" "$merge"
log "  task ${array}_4: $(field "${array}_4" JobState), exit $(field "${array}_4" ExitCode); merge job $merge: exit $(field "$merge" ExitCode)"
[ "$(field "${array}_4" ExitCode)" = 0:0 ] || fail "task ${array}_4: $(cat D/logs/shard_4.out)"
[ "$(field "$merge" ExitCode)" = 0:0 ] || fail "merge: $(cat D/logs/merge.out)"
/usr/bin/python3 "$repo/tests/slurm/journal_units.py" D/shard_4 | sort -n > D.units || fail "D/shard_4/journal.bin"
seq 3 4 23 | cmp -s - D.units || fail "D/shard_4/journal.bin holds units $(tr '\n' ' ' < D.units)"
tail -n 2 D/logs/merge.out | sed 's/^/  | /'
compare B.local D/all summary.csv poincare.npy
ok "the two tasks run again (one resumed): merge byte-identical to one local run"
