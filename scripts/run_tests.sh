#!/usr/bin/env bash
# run_tests.sh — run the test programs of one tier, several at once; print each test's log
# whole when it ends, then one closing line "test programs: N passed, N failed" (CI and
# scripts/fresh_check.sh read it); exit 1 if anything failed.
#
# The test programs are tests/test_*.c (run as BUILD/tests/test_*), tests/test_*.sh (bash)
# and tests/test_*.py (/usr/bin/python3).  Each states how it runs in one line of its
# opening comment (tests/README.md):
#   tier: fast                  the fast tier (make check)
#   tier: slow                  the slow tier (make check-slow)
#   tier: fast, slow            both: the test reads GS_TIER (fast or slow) and sizes itself
#   tier: ci                    CI only (make check-ci): it needs root, the network, minutes
#   tier: manual                in no tier: runs only when named (a check not yet within any
#                               tier's budget; tests/README.md says which and why)
#   ..., threads=2              it keeps 2 CPUs busy (gearsweep run -j 2): it gets 2 slots
#   ..., serial                 it needs the tree to itself: run alone, after the others
# A test without that line fails.  A test that reports a skip (a line starting "SKIP", or
# cmocka's "[  SKIPPED ]") counts as failed: on a machine `make test` set up, every test runs.
#
# Scheduling: JOBS slots; a test takes min(threads, JOBS) of them and starts when they are
# free (those at their slow size first, then the multi-threaded ones, so that none waits
# behind the rest).  When JOBS is at
# most the number of CPUs this process may use, each slot is one CPU and a test runs pinned
# to its slots' CPUs (taskset), so no test can use more than its share: `gearsweep run`
# without -j then uses as many threads as the test has CPUs (omp_get_num_procs).
#
# Usage: scripts/run_tests.sh [-j N] [-t fast|slow|all|ci] [-l] [BUILD_DIR] [TEST...]
#   -j N     tests at once (default: $JOBS, else the CPUs this process may use)
#   -t TIER  fast (default), slow, all (fast and slow, each test once: one in both tiers at its
#            slow size) or ci
#   -l       list the tests it would run, with their tier lines, and run none
#   TEST     run only these, whatever their tier (a name such as test_hbm, or a path);
#            a test in both tiers runs at the size of -t's tier (fast without -t)
# Exported to each test: GEARSWEEP=BUILD_DIR/gearsweep and GS_TIER (the size it runs at).
# Per-test wall times go to BUILD_DIR/test_times.txt.
set -u
{ # read whole before it runs, so that editing this file meanwhile cannot break a run

usage() { echo "usage: scripts/run_tests.sh [-j N] [-t fast|slow|all|ci] [-l] [BUILD_DIR] [TEST...]" >&2; exit 2; }
jobs=${JOBS:-} tier=fast
listing=0
while getopts 'j:t:lh' o; do
  case $o in
    j) jobs=$OPTARG ;;
    t) tier=$OPTARG ;;
    l) listing=1 ;;
    *) usage ;;
  esac
done
shift $((OPTIND - 1))
case $tier in fast | slow | all | ci) ;; *) echo "run_tests: -t $tier: fast, slow, all or ci" >&2; exit 2 ;; esac
build=build
if [ $# -gt 0 ] && [ -d "$1" ]; then build=${1%/}; shift; fi
wanted=("$@")
export GEARSWEEP="$build/gearsweep"
py=/usr/bin/python3

# the CPUs this process may use: "0-3,6" -> 0 1 2 3 6
cpus=()
list=$(awk '/^Cpus_allowed_list:/ { print $2 }' /proc/self/status 2>/dev/null)
for r in ${list//,/ }; do
  if [[ $r == *-* ]]; then for ((c = ${r%-*}; c <= ${r#*-}; c++)); do cpus+=("$c"); done
  else cpus+=("$r"); fi
done
[ ${#cpus[@]} -gt 0 ] || cpus=($(seq 0 $(($(nproc) - 1))))
[ -n "$jobs" ] || jobs=${#cpus[@]}
case $jobs in '' | *[!0-9]* | 0) echo "run_tests: -j $jobs: a positive integer" >&2; exit 2 ;; esac
pin=0
[ "$jobs" -le ${#cpus[@]} ] && command -v taskset >/dev/null && pin=1

# ---- the tests and their tier lines ----
names=() cmds=() srcs=() threads=() serial=() sizes=() bad=() lines=()
tier_line() { # the text after "tier:" in the first 40 lines of FILE, without a closing */
  head -n 40 "$1" | sed -n -E 's/^[[:space:]]*(#|\/\/|\/\*|\*)[[:space:]]*tier:[[:space:]]*//p' | head -n 1 | sed 's|[[:space:]]*\*/.*||'
}
add() { # add NAME SOURCE COMMAND...
  local name=$1 src=$2 line w in_fast=0 in_slow=0 in_ci=0 in_manual=0 nthreads=1 alone=0 err=
  shift 2
  line=$(tier_line "$src")
  [ -n "$line" ] || err="$src has no 'tier:' line (tests/README.md)"
  for w in ${line//,/ }; do
    case $w in
      fast) in_fast=1 ;;
      slow) in_slow=1 ;;
      ci) in_ci=1 ;;
      manual) in_manual=1 ;;
      threads=[1-9] | threads=[1-9][0-9]) nthreads=${w#threads=} ;;
      serial) alone=1 ;;
      *) err="$src: tier line '$line': unknown word '$w'" ;;
    esac
  done
  [ -n "$err" ] || [ $((in_fast + in_slow + in_ci + in_manual)) -gt 0 ] || err="$src: tier line '$line' names no tier (fast, slow, ci, manual)"
  [ -n "$err" ] || [ "$1" = bash ] || [ "$1" = "$py" ] || [ -x "$1" ] || err="$1 is not built (make check builds it)"
  # which tier it runs in here, if any
  local size=
  if [ ${#wanted[@]} -gt 0 ]; then
    local t hit=0
    for t in "${wanted[@]}"; do
      [ "$t" = "$name" ] || [ "$t" = "$src" ] || [ "$t" = "$build/tests/$name" ] || [ "${t##*/}" = "$name" ] ||
        [ "${t##*/}" = "${src##*/}" ] || continue
      hit=1
    done
    [ $hit = 1 ] || return 0
    if [ $in_ci = 1 ]; then size=ci
    elif [ $in_manual = 1 ]; then size=slow
    elif [ $in_slow = 1 ] && { [ $in_fast = 0 ] || [ "$tier" != fast ]; }; then size=slow; else size=fast; fi
  else
    case $tier in
      fast) [ $in_fast = 1 ] && size=fast ;;
      slow) [ $in_slow = 1 ] && size=slow ;;
      ci) [ $in_ci = 1 ] && size=ci ;;
      all) if [ $in_slow = 1 ]; then size=slow; elif [ $in_fast = 1 ]; then size=fast; fi ;;
    esac
    [ -n "$err" ] && size=fast   # a test whose line is wrong is reported, whatever the tier
    [ -n "$size" ] || return 0
  fi
  names+=("$name") srcs+=("$src") sizes+=("$size") threads+=("$nthreads") serial+=("$alone") bad+=("$err")
  lines+=("${line:-(none)}")
  cmds+=("$(printf '%q ' "$@")")
}
for src in tests/test_*.c; do
  [ -e "$src" ] || continue
  n=$(basename "$src" .c)
  add "$n" "$src" "$build/tests/$n"
done
for src in tests/test_*.sh; do [ -e "$src" ] && add "$(basename "$src" .sh)" "$src" bash "$src"; done
for src in tests/test_*.py; do [ -e "$src" ] && add "$(basename "$src" .py)" "$src" "$py" "$src"; done
if [ ${#wanted[@]} -gt 0 ] && [ ${#names[@]} -ne ${#wanted[@]} ]; then
  echo "run_tests: of ${wanted[*]}, found ${names[*]:-none} (tests/test_*.{c,sh,py})" >&2
  exit 2
fi

if [ $listing = 1 ]; then
  for i in "${!names[@]}"; do printf '%-42s tier: %s\n' "${srcs[$i]}" "${lines[$i]}"; done
  exit 0
fi

# ---- running them ----
logs=$(mktemp -d "${TMPDIR:-/tmp}/gs_run_tests.XXXXXX")
declare -A pid_of=() slot_cpus=() start_of=()   # by test: its process group, CPUs, start
free=()          # free slots: CPU ids when pinned, else slot numbers
if [ $pin = 1 ]; then free=("${cpus[@]:0:$jobs}"); else for ((s = 0; s < jobs; s++)); do free+=("$s"); done; fi
passed=0 failed=0 failures=() t0=$EPOCHREALTIME
: > "$logs/times"

stop_all() { # SIGTERM to every running test's process group, SIGKILL to what is left after 2 s
  local p i left
  for p in "${pid_of[@]}"; do kill -TERM -- "-$p" 2>/dev/null; done
  for ((i = 0; i < 20; i++)); do
    left=0
    for p in "${pid_of[@]}"; do kill -0 -- "-$p" 2>/dev/null && left=1; done
    [ $left = 0 ] && return
    sleep 0.1
  done
  for p in "${pid_of[@]}"; do kill -KILL -- "-$p" 2>/dev/null; done
}
trap 'echo "run_tests: interrupted: stopping the running tests" >&2; stop_all; rm -rf "$logs"; exit 130' INT
trap 'stop_all; rm -rf "$logs"; exit 143' TERM HUP
trap 'rm -rf "$logs"' EXIT

need_of() { local w=${threads[$1]}; [ "${serial[$1]}" = 1 ] && w=$jobs; [ "$w" -gt "$jobs" ] && w=$jobs; echo "$w"; }

start() { # start I: take its slots, run it in a session of its own
  local i=$1 w s mine=() pre=()
  w=$(need_of "$i")
  mine=("${free[@]:0:$w}")
  free=("${free[@]:$w}")
  slot_cpus[$i]="${mine[*]}"
  if [ $pin = 1 ]; then s=${mine[*]}; pre=(taskset -c "${s// /,}"); fi
  start_of[$i]=$EPOCHREALTIME
  if [ -n "${bad[$i]}" ]; then
    ( echo "FAIL: ${bad[$i]}"; exit 1 ) > "$logs/$i" 2>&1 &
  else
    local cmd
    eval "cmd=(${cmds[$i]})"
    # a simple command in the background: its pid is setsid's, which is the session's and the
    # process group's (the runner has no job control, so the child leads no group yet)
    GS_TIER=${sizes[$i]} setsid "${pre[@]}" "${cmd[@]}" < /dev/null > "$logs/$i" 2>&1 &
  fi
  pid_of[$i]=$!
}

finish() { # finish I RC: print its log and verdict, give back its slots
  local i=$1 rc=$2 secs
  secs=$(awk -v a="${start_of[$i]}" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }')
  unset "pid_of[$i]"
  free+=(${slot_cpus[$i]})
  echo "=== ${srcs[$i]} (${sizes[$i]}, $(need_of "$i") of $jobs slots): ${secs} s"
  cat "$logs/$i"
  if [ "$rc" -eq 0 ] && grep -qE '^(SKIP|\[  SKIPPED \])' "$logs/$i"; then
    echo "FAIL: ${srcs[$i]} skipped a test (every test must run)"; rc=1
  fi
  if [ "$rc" -eq 0 ]; then passed=$((passed + 1))
  else failed=$((failed + 1)); failures+=("${srcs[$i]}"); echo "FAIL: ${srcs[$i]} exited $rc"; fi
  printf '%s %s %s %s\n' "$secs" "${srcs[$i]}" "${sizes[$i]}" "$(need_of "$i")" >> "$logs/times"
}

wait_one() { # wait for any running test to end and finish it
  local p rc i
  wait -n -p p; rc=$?
  for i in "${!pid_of[@]}"; do [ "${pid_of[$i]}" = "$p" ] && { finish "$i" "$rc"; return; }; done
}

# the order: the tests run at their slow size first (the long ones: none is left to end
# alone on one CPU while the other idles), then the rest; within each, multi-threaded
# first, then one-slot, each group in name order; serial ones last
order=()
for pass in slow-many slow-one many one alone; do
  for i in "${!names[@]}"; do
    group=one
    if [ "${serial[$i]}" = 1 ]; then group=alone
    elif [ "${threads[$i]}" -gt 1 ]; then group=many; fi
    [ "${sizes[$i]}" = slow ] && [ $group != alone ] && group=slow-$group
    [ $pass = $group ] && order+=("$i")
  done
done
echo "run_tests: ${#order[@]} test programs (tier $tier) in $build, $jobs at once$([ $pin = 1 ] && echo ", pinned to CPUs ${cpus[*]:0:$jobs}")"
pending=("${order[@]}")
while [ ${#pending[@]} -gt 0 ] || [ ${#pid_of[@]} -gt 0 ]; do
  started=0
  for k in "${!pending[@]}"; do
    i=${pending[$k]}
    # a serial test starts only when nothing else runs; nothing starts beside it
    if [ "${serial[$i]}" = 1 ]; then [ ${#pid_of[@]} -eq 0 ] || break; fi
    [ "$(need_of "$i")" -le ${#free[@]} ] || continue
    start "$i"; unset "pending[$k]"; started=1
    [ "${serial[$i]}" = 1 ] && break
  done
  pending=("${pending[@]}")
  if [ ${#pid_of[@]} -gt 0 ]; then wait_one
  elif [ ${#pending[@]} -gt 0 ]; then echo "run_tests: cannot schedule ${pending[*]}" >&2; exit 2; fi
done

sort -rn "$logs/times" > "$build/test_times.txt" 2>/dev/null
echo
# slot-seconds: each test's wall time × its slots, summed; over the slots, the least wall
# time any schedule of these tests could take
echo "run_tests: tier $tier, $jobs at once: $(awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.0f", b - a }') s wall, $(awk '{ s += $1 * $4 } END { printf "%.0f", s }' "$logs/times") slot-s; longest: $(sort -rn "$logs/times" | head -n 3 | awk '{ printf "%s%s %s s", (NR > 1 ? ", " : ""), $2, $1 }')"
[ ${#failures[@]} -gt 0 ] && printf 'failed: %s\n' "${failures[@]}"
echo "test programs: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
exit
}
