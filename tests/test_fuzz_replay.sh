#!/usr/bin/env bash
# tier: fast
# test_fuzz_replay.sh — every kept fuzz input through the fuzz targets' own entry functions, built
# by the ordinary compiler (BUILD/fuzz/replay_TARGET, no clang needed): the regression
# inputs of tests/fuzz/regress/TARGET/ (crashes and broken properties, once fixed) and the
# seed corpus tests/fuzz/corpus/TARGET/.  A broken property aborts the driver.
set -u
G=${GEARSWEEP:-build/gearsweep}
B=$(dirname "$G")
fail() { echo "FAIL: $*" >&2; exit 1; }
for t in journal spec; do
  for d in tests/fuzz/regress/$t tests/fuzz/corpus/$t; do
    n=$(find "$d" -maxdepth 1 -type f | wc -l)
    [ "$n" -gt 0 ] || fail "$d holds no inputs"
  done
  [ -x "$B/fuzz/replay_$t" ] || fail "$B/fuzz/replay_$t not built (make check builds it)"
  out=$("$B/fuzz/replay_$t" "tests/fuzz/regress/$t" "tests/fuzz/corpus/$t" 2>&1) || fail "$t: $out"
  echo "ok: $t: $out"
done
