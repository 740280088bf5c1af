#!/usr/bin/env bash
# tier: fast, threads=2
# test_basins_convergence.sh — basin fractions converge: two independent samples of random starts
# at 900 r/min (200 with seed 1, 800 with seed 2; the box and protocol of
# sweeps/basin_fractions.ini) give fractions that agree within 3 combined standard errors for
# every attractor, and every attractor one sample finds the other finds too
# (scripts/bench_basins.sh, which exits 1 otherwise).  In the sanitizer pass (GS_SANITIZE=1,
# several times slower) 50 and 200 starts.
. "$(dirname "$0")/sweep_common.inc"
have_numpy || fail "needs $NUMPY with numpy (make test-deps)"
n1=200 n2=800
[ "${GS_SANITIZE:-0}" = 1 ] && n1=50 n2=200
GEARSWEEP=$G bash "$(dirname "$0")/../scripts/bench_basins.sh" --n1 $n1 --n2 $n2 --csv "$T/basins.csv" > "$T/out.txt" 2>&1 ||
  fail "fractions of $n1 and $n2 starts at 900 r/min disagree (or the runs failed): $(cat "$T/out.txt")"
grep -c ': agree$' "$T/out.txt" | grep -qv '^0$' || fail "no attractor compared: $(cat "$T/out.txt")"
sed 's/^/    /' "$T/out.txt" | grep -v wrote
ok "basin fractions at 900 r/min: $n1 and $n2 random starts agree within 3 standard errors"
