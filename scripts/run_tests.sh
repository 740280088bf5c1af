#!/usr/bin/env bash
# Run every test program in BUILD/tests and every tests/*.sh; print one closing line
# "N passed, N failed" (CI reads it) and exit non-zero if anything failed.
# Usage: scripts/run_tests.sh BUILD_DIR
set -u
build=${1:-build}
export GEARSWEEP="$build/gearsweep"
passed=0 failed=0 failures=()
for t in "$build"/tests/test_* tests/*.sh; do
  [ -x "$t" ] || [ "${t%.sh}" != "$t" ] || continue
  [ -e "$t" ] || continue
  echo "=== $t"
  if [ "${t%.sh}" != "$t" ]; then bash "$t"; else "$t"; fi
  if [ $? -eq 0 ]; then passed=$((passed + 1)); else failed=$((failed + 1)); failures+=("$t"); fi
done
echo
[ ${#failures[@]} -gt 0 ] && printf 'failed: %s\n' "${failures[@]}"
echo "test programs: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
