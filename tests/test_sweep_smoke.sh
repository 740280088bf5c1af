#!/usr/bin/env bash
# tier: fast, threads=2
# test_sweep_smoke.sh — CI's smoke sweep: sweeps/smoke.ini with -j 2, every job ok, under 60 s
# (the time limit is not checked in the sanitizer pass, GS_SANITIZE=1, which is slower).
. "$(dirname "$0")/sweep_common.inc"
spec="$(dirname "$0")/../sweeps/smoke.ini"
start=$(date +%s.%N)
"$G" run "$spec" -o "$T/smoke" -j 2 --quiet || fail "smoke sweep failed"
wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
n=$("$G" expand "$spec" 2>/dev/null | tail -n +2 | wc -l)
[ "$(tail -n +2 "$T/smoke/summary.csv" | wc -l)" -eq "$n" ] || fail "summary.csv does not hold the $n jobs"
[ "$(tail -n +2 "$T/smoke/summary.csv" | cut -d, -f4 | sort -u)" = ok ] || fail "a smoke job failed"
if [ "${GS_SANITIZE:-0}" != 1 ]; then
  awk -v w="$wall" 'BEGIN { exit !(w < 60) }' || fail "smoke sweep took $wall s (limit 60 s)"
fi
ok "sweeps/smoke.ini: $n jobs with -j 2 in $wall s"
