#!/usr/bin/env bash
# tier: fast, threads=2
# test_run_tests.sh — scripts/run_tests.sh on throw-away tests in a scratch tree: a failing
# test fails the run and its log is shown whole; a test that reports a skip (a SKIP line, or
# cmocka's "[  SKIPPED ]") counts as failed; a test without a tier line fails; the closing
# line counts right; only the asked tier runs, with GS_TIER set; two tests run at once with
# -j 2, but a threads=2 test and a serial one run alone, and each test is pinned to as many
# CPUs as its slots; the tests at their slow size start first; SIGINT or SIGTERM stops the
# running tests at once.
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
runner=$root/scripts/run_tests.sh
T=$(mktemp -d /tmp/gs_run_tests_test.XXXXXX)
trap 'rm -rf "$T"' EXIT
fails=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAIL: $1"; fails=$((fails + 1)); fi; }
ncpu=$(nproc)
[ "$ncpu" -ge 2 ] || { echo "FAIL: this test needs 2 CPUs (it has $ncpu)"; exit 1; }

# fake NAME TIERLINE BODY: tests/NAME.sh in scratch tree $tree
fake() {
  { echo '#!/usr/bin/env bash'; [ -n "$2" ] && echo "# tier: $2"; printf '%s\n' "$3"; } > "$tree/tests/$1.sh"
}
# span NAME: the test records its start and end (seconds since the epoch, with decimals)
span='echo "$EPOCHREALTIME" > "$OUT/$(basename "$0" .sh).start"; sleep 1; echo "$EPOCHREALTIME" > "$OUT/$(basename "$0" .sh).end"'
overlap() { # overlap A B: the spans of A and B overlap (exit 2 when one did not run)
  local f
  for f in "$1.start" "$1.end" "$2.start" "$2.end"; do [ -s "$T/out/$f" ] || { echo "no $f" >&2; return 2; }; done
  awk -v a0="$(cat "$T/out/$1.start")" -v a1="$(cat "$T/out/$1.end")" -v b0="$(cat "$T/out/$2.start")" \
    -v b1="$(cat "$T/out/$2.end")" 'BEGIN { exit !(a0 < b1 && b0 < a1) }'
}
new_tree() { tree=$T/$1; rm -rf "$tree"; mkdir -p "$tree/tests" "$tree/build/tests"; rm -rf "$T/out"; mkdir "$T/out"; }
run() { # run ARGS...: the runner in $tree, its output in $T/log, exit status in rc
  (cd "$tree" && OUT=$T/out "$runner" "$@") > "$T/log" 2>&1; rc=$?
}

# ---- failures: a failing, a skipping and an untagged test among passing ones ----
new_tree a
fake test_pass fast 'echo "pass: one"'
fake test_fail fast 'echo "fail-log line 1"; sleep 0.2; echo "fail-log line 2"; exit 3'
fake test_skip fast 'echo "SKIP: not here"'
fake test_untagged '' 'echo "untagged ran"'
fake test_badword 'fast, fastest' 'echo "badword ran"'
fake test_slowonly slow 'touch "$OUT/slow ran"'
fake test_tier 'fast, slow' 'echo "$GS_TIER" > "$OUT/tier"'
fake test_cionly ci 'touch "$OUT/ci ran"'
# a cmocka program: its source holds the tier line, the build holds the program
printf '/* test_cm.c — a cmocka test\n * tier: fast */\n' > "$tree/tests/test_cm.c"
printf '#!/bin/sh\necho "[ RUN      ] t"\necho "[  SKIPPED ] t"\n' > "$tree/build/tests/test_cm"
chmod +x "$tree/build/tests/test_cm"
printf '/* test_nobin.c — never built\n * tier: fast */\n' > "$tree/tests/test_nobin.c"
run -j 2 build
check "a failing test fails the run (exit $rc)" '[ $rc -eq 1 ]'
check "the failing test's log is shown whole, in order, under its name" \
  'grep -A3 "^=== tests/test_fail.sh" "$T/log" | tr "\n" "|" | grep -q "fail-log line 1|fail-log line 2|FAIL: tests/test_fail.sh exited 3"'
check "a line starting with the skip-marker counts as failed" 'grep -q "^FAIL: tests/test_skip.sh skipped a test" "$T/log"'
check "cmocka's skipped-marker counts as failed" 'grep -q "^FAIL: tests/test_cm.c skipped a test" "$T/log"'
check "a test without a tier line fails, and is not run" \
  'grep -q "tests/test_untagged.sh has no .tier:. line" "$T/log" && ! grep -q "untagged ran" "$T/log"'
check "an unknown word in the tier line fails" 'grep -q "unknown word .fastest." "$T/log" && ! grep -q "badword ran" "$T/log"'
check "a C test that is not built fails" 'grep -q "^FAIL: build/tests/test_nobin is not built" "$T/log"'
check "the closing line: 2 passed, 6 failed" '[ "$(tail -n 1 "$T/log")" = "test programs: 2 passed, 6 failed" ]'
check "the failures are listed" '[ "$(grep -c "^failed: " "$T/log")" -eq 6 ]'
check "the fast tier leaves the slow and the ci test out" \
  '[ ! -e "$T/out/slow ran" ] && [ ! -e "$T/out/ci ran" ] && ! grep -q "test_slowonly\|test_cionly" "$T/log"'
check "a test of both tiers runs with GS_TIER=fast in the fast tier" '[ "$(cat "$T/out/tier" 2>/dev/null)" = fast ]'
rm -f "$tree"/tests/test_{fail,skip,untagged,badword,cm,nobin}.* "$tree/build/tests/test_cm"
run -j 2 -t slow build
check "-t slow: only the slow tier, and GS_TIER=slow (exit $rc)" \
  '[ $rc -eq 0 ] && [ -e "$T/out/slow ran" ] && [ "$(cat "$T/out/tier")" = slow ] && ! grep -q test_pass "$T/log" &&
   [ "$(tail -n 1 "$T/log")" = "test programs: 2 passed, 0 failed" ]'
rm -f "$T/out/"*
run -j 2 -t all build
check "-t all: the fast and the slow tier, a test of both once at GS_TIER=slow, not the ci tier (exit $rc)" \
  '[ $rc -eq 0 ] && [ -e "$T/out/slow ran" ] && [ "$(cat "$T/out/tier")" = slow ] && [ ! -e "$T/out/ci ran" ] &&
   [ "$(tail -n 1 "$T/log")" = "test programs: 3 passed, 0 failed" ]'
run -j 2 -t ci build
check "-t ci: the ci tier only (exit $rc)" \
  '[ $rc -eq 0 ] && [ -e "$T/out/ci ran" ] && [ "$(tail -n 1 "$T/log")" = "test programs: 1 passed, 0 failed" ]'
run -j 2 build test_slowonly
check "a test named on the command line runs whatever its tier (exit $rc)" \
  '[ $rc -eq 0 ] && [ "$(tail -n 1 "$T/log")" = "test programs: 1 passed, 0 failed" ]'
# a manual test: in no tier (not even all), run only when named, at GS_TIER=slow
fake test_manual manual 'echo "$GS_TIER" > "$OUT/manual ran"'
for t in fast slow all ci; do run -j 2 -t $t build; [ -e "$T/out/manual ran" ] && break; done
check "a manual test runs in no tier (fast, slow, all, ci)" '[ ! -e "$T/out/manual ran" ]'
run -j 2 build test_manual
check "a manual test runs when named, at GS_TIER=slow (exit $rc)" \
  '[ $rc -eq 0 ] && [ "$(cat "$T/out/manual ran" 2>/dev/null)" = slow ]'
rm -f "$tree/tests/test_manual.sh"
run -j 2 build test_nonesuch
check "a test name that matches nothing: exit 2 (exit $rc)" '[ $rc -eq 2 ]'

# ---- scheduling: two at once; threads=2 and serial alone; pinned to their slots ----
new_tree b
fake test_a fast "nproc > \"\$OUT/a.cpus\"; $span"
fake test_b fast "$span"
fake test_wide 'fast, threads=2' "nproc > \"\$OUT/wide.cpus\"; $span"
fake test_alone 'fast, serial' "$span"
run -l build
check "-l lists the tests with their tier lines and runs none (exit $rc)" \
  '[ $rc -eq 0 ] && grep -qx "tests/test_wide.sh *tier: fast, threads=2" "$T/log" && [ "$(wc -l < "$T/log")" -eq 4 ] &&
   [ -z "$(ls "$T/out")" ]'
run -j 2 build
check "the scheduling run passes (exit $rc)" '[ $rc -eq 0 ] && [ "$(tail -n 1 "$T/log")" = "test programs: 4 passed, 0 failed" ]'
check "two one-slot tests run at once" 'overlap test_a test_b'
apart() { overlap "$1" "$2"; [ $? -eq 1 ]; }
check "a threads=2 test runs alone with -j 2" 'apart test_wide test_a && apart test_wide test_b && apart test_wide test_alone'
check "a serial test runs alone" 'apart test_alone test_a && apart test_alone test_b'
check "a one-slot test sees 1 CPU, a threads=2 test 2" '[ "$(cat "$T/out/a.cpus")" = 1 ] && [ "$(cat "$T/out/wide.cpus")" = 2 ]'
check "each log is printed whole when its test ends" '[ "$(grep -c "^=== tests/test_" "$T/log")" -eq 4 ]'

# the order: at -j 1 the logs come in the order the tests ran: the slow-size ones first
# (multi-threaded, then one-slot), then the fast ones (multi-threaded, then one-slot), then
# the serial one
new_tree e
fake test_a_fast fast 'echo a'
fake test_b_wide 'fast, threads=2' 'echo b'
fake test_c_slow slow 'echo c'
fake test_d_both 'fast, slow, threads=2' 'echo d'
fake test_e_alone 'fast, serial' 'echo e'
run -j 1 -t all build
check "the slow-size tests first, multi-threaded before one-slot, serial last (exit $rc)" \
  '[ $rc -eq 0 ] && [ "$(grep "^=== " "$T/log" | sed -E "s|^=== tests/test_(.)_.*|\1|" | tr -d "\n")" = dcbae ]'

new_tree d
fake test_alone 'fast, serial' 'echo alone'
run -j 2 build
check "a serial test alone in its tier runs (exit $rc)" '[ $rc -eq 0 ] && [ "$(tail -n 1 "$T/log")" = "test programs: 1 passed, 0 failed" ]'

# ---- SIGINT and SIGTERM: the runner stops the tests it started, at once ----
# (env --default-signal: a background job of a shell without job control starts with SIGINT
# ignored, and a shell cannot trap a signal ignored on entry; from a terminal it is not)
new_tree c
fake test_long fast 'echo $$ > "$OUT/long.pid"; sleep 300 & echo $! > "$OUT/child.pid"; wait'
for sig in INT TERM; do
  rm -f "$T/out/"*.pid
  (cd "$tree" && OUT=$T/out exec env --default-signal=INT "$runner" -j 2 build) > "$T/log" 2>&1 &
  rpid=$!
  for _ in $(seq 100); do [ -s "$T/out/child.pid" ] && break; sleep 0.1; done
  kill -$sig $rpid
  t_sig=$EPOCHREALTIME
  wait $rpid; rc=$?
  secs=$(awk -v a="$t_sig" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }')
  want=$([ $sig = INT ] && echo 130 || echo 143)
  check "SIG$sig: the runner exits $want within 5 s (exit $rc after $secs s)" \
    '[ $rc -eq $want ] && awk -v s=$secs "BEGIN { exit !(s < 5) }"'
  gone() { ! kill -0 "$(cat "$T/out/long.pid")" 2>/dev/null && ! kill -0 "$(cat "$T/out/child.pid")" 2>/dev/null; }
  for _ in $(seq 20); do gone && break; sleep 0.1; done   # init reaps them
  check "SIG$sig: the test and the process it started are gone" '[ -s "$T/out/child.pid" ] && gone'
  kill "$(cat "$T/out/child.pid" 2>/dev/null)" 2>/dev/null
done

[ "$fails" -eq 0 ]
