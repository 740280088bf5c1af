#!/usr/bin/env bash
# Run every test program in BUILD/tests and every tests/test_*.sh; print one closing line
# "N passed, N failed" (CI reads it) and exit non-zero if anything failed.
# A test that reports a skip (a line starting "SKIP", or cmocka's "[  SKIPPED ]") counts as
# failed: on a machine `make test` set up, every test runs.
# Usage: scripts/run_tests.sh BUILD_DIR
set -u
build=${1:-build}
export GEARSWEEP="$build/gearsweep"
passed=0 failed=0 failures=()
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for t in "$build"/tests/test_* tests/test_*.sh; do
  [ -x "$t" ] || [ "${t%.sh}" != "$t" ] || continue
  [ -e "$t" ] || continue
  echo "=== $t"
  if [ "${t%.sh}" != "$t" ]; then bash "$t"; else "$t"; fi 2>&1 | tee "$out"
  rc=${PIPESTATUS[0]}
  if [ "$rc" -eq 0 ] && grep -qE '^(SKIP|\[  SKIPPED \])' "$out"; then
    echo "FAIL: $t skipped a test (every test must run)"; rc=1
  fi
  if [ "$rc" -eq 0 ]; then passed=$((passed + 1)); else failed=$((failed + 1)); failures+=("$t"); fi
done
echo
[ ${#failures[@]} -gt 0 ] && printf 'failed: %s\n' "${failures[@]}"
echo "test programs: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
