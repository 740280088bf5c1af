#!/usr/bin/env bash
# tier: fast, slow, threads=2
# test_basins_convergence.sh — basin fractions converge: two independent samples of random
# starts at 900 r/min (seed 1 and seed 2; the box and protocol of sweeps/basin_fractions.ini)
# give fractions that agree within 3 combined standard errors for every attractor, and every
# attractor one sample finds the other finds too (scripts/bench_basins.sh, which exits 1
# otherwise).  Slow tier (GS_TIER=slow): 200 and 800 starts, where 3 standard errors are
# about 0.11, so the agreement is a real test of the fractions.  Fast tier: 20 and 40 starts
# (3 standard errors about 0.38): the same runs, grouping, pairing and comparison, where only
# a gross error (an attractor one sample misses, fractions that do not sum) fails.  The runs
# leave λ₁ out (--lyapunov 0): it enters no grouping, and at 900 r/min no window either
# (scripts/bench_basins.sh says why); it would cost a sixth of every start.
. "$(dirname "$0")/sweep_common.inc"
have_numpy || fail "needs $NUMPY with numpy (make test-deps)"
n1=20 n2=40
[ "${GS_TIER:-fast}" = slow ] && n1=200 n2=800
GEARSWEEP=$G bash "$(dirname "$0")/../scripts/bench_basins.sh" --n1 $n1 --n2 $n2 --lyapunov 0 --csv "$T/basins.csv" > "$T/out.txt" 2>&1 ||
  fail "fractions of $n1 and $n2 starts at 900 r/min disagree (or the runs failed): $(cat "$T/out.txt")"
grep -c ': agree$' "$T/out.txt" | grep -qv '^0$' || fail "no attractor compared: $(cat "$T/out.txt")"
sed 's/^/    /' "$T/out.txt" | grep -v wrote
ok "basin fractions at 900 r/min: $n1 and $n2 random starts agree within 3 standard errors"
