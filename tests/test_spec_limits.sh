#!/usr/bin/env bash
# tier: fast
# test_spec_limits.sh — inputs are bounded before anything runs: a spec larger than 8 MiB
# (/dev/zero, /dev/urandom, a data file) and a spec that is a directory are refused at once
# (exit 2, a clear message), and every length key is checked against what it allocates
# (stroboscopic points, time-history samples) or runs (mesh periods and Lyapunov intervals
# against max_steps) before any job starts: exit 2, the key named, nothing written.
. "$(dirname "$0")/sweep_common.inc"

# (within 60 s: a reader without a bound never ends on them)
for src in /dev/zero /dev/urandom; do
  too_big="$src: more than 8388608 bytes (8 MiB), not a spec file"
  expect_refused "expand $src" "$too_big" timeout 60 "$G" expand "$src"
  expect_refused "run $src" "$too_big" timeout 60 "$G" run "$src" -o "$T/o"
  expect_refused "sim $src" "$too_big" timeout 60 "$G" sim "$src" -o "$T/o"
  expect_refused "hbm $src" "$too_big" timeout 60 "$G" hbm "$src" -o "$T/o"
done
# a spec of comments past the limit, and one below it
tiny_spec "$T/base.ini"
awk 'BEGIN { for (i = 0; i < 90000; i++) printf "; %097d\n", i }' > "$T/comments"
cat "$T/base.ini" "$T/comments" > "$T/big.ini"                                   # 9 MB
head -c 1000000 "$T/comments" | cat "$T/base.ini" - > "$T/fine.ini"              # 1 MB
expect_refused "a 9 MB spec" "big.ini: more than 8388608 bytes" "$G" expand "$T/big.ini"
"$G" expand "$T/fine.ini" > /dev/null 2>&1 || fail "a 1 MB spec (comments) refused"
mkdir "$T/dir"
for cmd in expand params; do expect_refused "$cmd DIR" "$T/dir: a directory, not a spec file" "$G" $cmd "$T/dir"; done
expect_refused "run DIR" "$T/dir: a directory, not a spec file" "$G" run "$T/dir" -o "$T/o"
expect_refused "hbm DIR" "$T/dir: a directory, not a spec file" "$G" hbm "$T/dir" -o "$T/o"
expect_refused "sim DIR" "$T/dir: a directory, not a spec file" "$G" sim "$T/dir" -o "$T/o"
[ -e "$T/o" ] && fail "a refused command created $T/o"
ok "specs past 8 MiB (/dev/zero, /dev/urandom, 9 MB of comments) and directories refused at once, exit 2"

# lengths: the spec of a sweep of one job at 900 r/min, τ = 0 (the common period is the mesh period)
len_spec() { # len_spec FILE [run] lines...
  { printf '[model]\ntorque_fluct = 0\n[run]\n'; printf '%s\n' "${@:2}"; printf '[sweep]\nspeed_rpm = 900\n'; } > "$1"
}
refused_everywhere() { # refused_everywhere NAME PATTERN [run] lines...: by expand, run and sim --job
  local name=$1 pat=$2; shift 2
  len_spec "$T/l.ini" "$@"
  expect_refused "$name (expand)" "$pat" "$G" expand "$T/l.ini"
  expect_refused "$name (run)" "$pat" "$G" run "$T/l.ini" -o "$T/o" --quiet
  expect_refused "$name (sim --job)" "$pat" "$G" sim "$T/l.ini" --job 0 -o "$T/o"
  [ -e "$T/o" ] && fail "$name: a refused command created $T/o"
  return 0
}
refused_everywhere "aperiodic_periods = 1e9" "l.ini:6: aperiodic_periods: a window of" \
  "transient = auto" "record_periods = 10" "aperiodic_periods = 1e9"
grep -qF "holds 1000000001 stroboscopic points (one per 0.00148148 s), more than the 10000000 a job keeps" "$T/err" ||
  fail "aperiodic_periods: the count and the limit: $(cat "$T/err")"
refused_everywhere "lyapunov_periods = 1e9" "l.ini:5: lyapunov_periods: up to 1000000000 stroboscopic periods (lyapunov_periods, lyapunov_min_s, lyapunov_max_s) are 1000000001 mesh periods" \
  "record_periods = 10" "lyapunov_periods = 1e9"
refused_everywhere "record_periods = 1e8" "l.ini:4: record_periods: a window of" "record_periods = 1e8"
refused_everywhere "transient_periods = 1e9" "l.ini:5: transient_periods: the integration runs to t = " \
  "record_periods = 10" "transient_periods = 1e9"
grep -qF "1000000010 mesh periods of at least one step each: more than max_steps = 100000000" "$T/err" ||
  fail "transient_periods: the count and the limit: $(cat "$T/err")"
refused_everywhere "settle_min_periods = 1e9" "l.ini:6: settle_min_periods: the integration runs" \
  "transient = auto" "record_periods = 10" "settle_min_periods = 1e9"
refused_everywhere "t_end = 1e6 s" "l.ini:4: t_end: a window of 999997 s holds 674998009 stroboscopic points" "t_end = 1e6"
refused_everywhere "t_end = 2e5 s" "l.ini:4: t_end: the integration runs to t = 200000 s at least, 135000000 mesh periods" \
  "t_end = 2e5" "record_from = 199999"
ok "aperiodic_periods, lyapunov_periods, record_periods, transient_periods, settle_min_periods, t_end past what a job allocates or runs: refused up front"

# the limits are where they are said to be: 10^7 points in, 10^7 + 1 out; max_steps moves the other
len_spec "$T/l.ini" "record_periods = 9999999"
"$G" expand "$T/l.ini" > /dev/null 2> "$T/err" || fail "10^7 stroboscopic points refused: $(cat "$T/err")"
len_spec "$T/l.ini" "record_periods = 10000000"
expect_refused "10^7 + 1 points" "holds 10000001 stroboscopic points" "$G" expand "$T/l.ini"
len_spec "$T/l.ini" "record_periods = 10" "transient_periods = 1e9" "max_steps = 1e11"
"$G" expand "$T/l.ini" > /dev/null 2> "$T/err" || fail "transient_periods = 1e9 with max_steps = 1e11 refused: $(cat "$T/err")"
# a time history is the window's samples: sim keeps one, a sweep only for keep_timeseries
len_spec "$T/l.ini" "record_periods = 1e6"
"$G" expand "$T/l.ini" > /dev/null 2>&1 || fail "a window of 10^6 periods without a time history refused"
expect_refused "sim of 6.4e7 samples" "l.ini:4: record_periods: a window of 1481.48 s at samples_per_period = 64 holds" \
  "$G" sim "$T/l.ini" --job 0 -o "$T/o"
printf '[output]\nkeep_timeseries = 0\n' >> "$T/l.ini"
expect_refused "keep_timeseries of 6.4e7 samples" "time-history samples, more than the 50000000" \
  "$G" expand "$T/l.ini"
[ -e "$T/o" ] && fail "a refused sim created $T/o"
ok "the limits sit where stated (10^7 points, max_steps, 5·10^7 samples of a kept history)"
echo "PASS: specs and their lengths are bounded before anything runs"
