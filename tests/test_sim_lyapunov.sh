#!/usr/bin/env bash
# tier: fast
# test_sim_lyapunov.sh — `gearsweep sim --set lyapunov=K`: the exponents follow the job's own
# output (which they leave unchanged), one line per exponent with its error and the dynamics
# verdict; k = 10 also
# prints the sum beside −tr(M⁻¹C); a bad lyapunov or lyapunov_periods exits 2 naming the
# key (and the spec file's line).
set -u
G=${GEARSWEEP:-build/gearsweep}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
pass() { echo "PASS: $1"; }
short=(--set t_end=0.2 --set record_from=0.19 --set speed_rpm=1500)

# the job alone, then with λ₁ and λ₂: the job's files are the same byte for byte
"$G" sim "${short[@]}" -o "$tmp/plain" >"$tmp/plain.out" 2>&1 || fail "plain sim failed: $(cat "$tmp/plain.out")"
if "$G" sim "${short[@]}" --set lyapunov=2 --set lyapunov_periods=3 -o "$tmp/l2" >"$tmp/l2.out" 2>"$tmp/l2.err"; then
  n=$(grep -cE '^    lambda_[12] +[-+][0-9.]+ /s  ± [0-9.]+ ' "$tmp/l2.out")
  if [ "$n" -eq 2 ] && grep -q 'Lyapunov exponents' "$tmp/l2.out" && ! grep -q 'lambda_3' "$tmp/l2.out" &&
     grep -qE '^  dynamics +(periodic|quasiperiodic|chaotic|undetermined) ' "$tmp/l2.out"; then
    pass "lyapunov=2 prints lambda_1 and lambda_2 with errors, and the dynamics verdict"
  else
    fail "lyapunov=2 output: $(cat "$tmp/l2.out")"
  fi
  for f in summary.csv timeseries.npy spectrum.csv; do
    cmp -s "$tmp/plain/$f" "$tmp/l2/$f" || fail "$f differs with lyapunov=2"
  done
else
  fail "lyapunov=2: exit $?: $(cat "$tmp/l2.err")"
fi

# the full spectrum: the sum is printed beside −tr(M⁻¹C) and agrees with it (at the job's
# rtol: lyapunov_rtol = 0)
if "$G" sim "${short[@]}" --set lyapunov=10 --set lyapunov_periods=2 --set lyapunov_rtol=0 -o "$tmp/l10" >"$tmp/l10.out" 2>&1; then
  line=$(grep '^    sum ' "$tmp/l10.out")
  sum=$(echo "$line" | awk '{print $2}')
  tr=$(echo "$line" | sed 's/.*-tr M^-1 C = \([-+0-9.]*\) .*/\1/')
  if [ -n "$sum" ] && awk -v a="$sum" -v b="$tr" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-5 * (b < 0 ? -b : b)) }'; then
    pass "lyapunov=10: sum $sum /s, -tr M^-1 C $tr /s"
  else
    fail "lyapunov=10 sum line: '$line'"
  fi
else
  fail "lyapunov=10: $(cat "$tmp/l10.out")"
fi

# bad values: exit 2, the key named, no output directory
expect_bad() {
  local name=$1 pat=$2
  shift 2
  "$G" sim "$@" -o "$tmp/bad_$name" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ $rc -eq 2 ] && grep -q -- "$pat" "$tmp/err" && [ ! -e "$tmp/bad_$name" ]; then
    pass "$name: $(cat "$tmp/err")"
  else
    fail "$name: exit $rc (want 2), stderr: $(cat "$tmp/err")"
  fi
}
expect_bad k11 "lyapunov" --set lyapunov=11
expect_bad kneg "lyapunov" --set lyapunov=-1
expect_bad periods "lyapunov_periods" --set lyapunov=1 --set lyapunov_periods=1
printf '[run]\nlyapunov = 1\nlyapunov_periods = 0.5\n' >"$tmp/bad.ini"
expect_bad spec_line "bad.ini:3: lyapunov_periods" "$tmp/bad.ini"

[ $fails -eq 0 ] && echo "sim_lyapunov: all passed" || echo "sim_lyapunov: $fails failed"
[ $fails -eq 0 ]
