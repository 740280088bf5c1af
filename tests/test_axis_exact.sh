#!/usr/bin/env bash
# tier: fast
# test_axis_exact.sh — an axis value is kept exactly: the text in the plan (expand), in
# summary.csv and in the manifests reads back as the value the job ran with, so values that
# differ in the 13th–17th digit stay apart; two values that configure the same job (1000,
# 1e3, 1000.0) are refused (exit 2, nothing written).  Short decimals keep the text they had
# (%.12g), so the shipped sweeps' columns are unchanged.
. "$(dirname "$0")/sweep_common.inc"

axis_spec() { # axis_spec FILE AXIS-LINES...
  { printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 60\nrecord_periods = 10\n[sweep]\n'
    printf '%s\n' "${@:2}"; } > "$1"
}

axis_spec "$T/s.ini" "speed_rpm = 1000.1234567890123, 1000.1234567890124"
"$G" expand "$T/s.ini" > "$T/s.csv" 2> /dev/null || fail "expand"
[ "$(cut -d, -f2 "$T/s.csv" | tail -n +2 | tr '\n' ' ')" = "1000.1234567890123 1000.1234567890124 " ] ||
  fail "expand rounds the speeds: $(cat "$T/s.csv")"
"$G" run "$T/s.ini" -o "$T/S" --quiet || fail "run"
[ "$(cut -d, -f2 "$T/S/summary.csv" | tail -n +2 | tr '\n' ' ')" = "1000.1234567890123 1000.1234567890124 " ] ||
  fail "summary.csv rounds the speeds: $(cut -d, -f1-3 "$T/S/summary.csv")"
grep -qF '"values": [1000.1234567890123, 1000.1234567890124]' "$T/S/manifest.json" ||
  fail "the manifest rounds the speeds: $(grep values "$T/S/manifest.json")"
"$G" sim "$T/s.ini" --job 1 -o "$T/j1" > /dev/null || fail "sim --job 1"
grep -qF '"speed_rpm": 1000.1234567890124' "$T/j1/manifest.json" || fail "sim's manifest: $(grep -o '"speed_rpm": [^,]*' "$T/j1/manifest.json")"
[ "$(tail -n +2 "$T/j1/summary.csv")" = "$(sed -n 3p "$T/S/summary.csv")" ] || fail "sim --job 1's row differs"
ok "speeds 1000.1234567890123 and ...124: two jobs, exact in expand, summary.csv, both manifests"

axis_spec "$T/k.ini" "mesh_k = 123456789012345, 123456789012349"
"$G" expand "$T/k.ini" 2> /dev/null | tail -n +2 | cut -d, -f2 > "$T/k.csv" || fail "expand mesh_k"
[ "$(tr '\n' ' ' < "$T/k.csv")" = "123456789012345 123456789012349 " ] || fail "mesh_k rounded: $(cat "$T/k.csv")"
# a range's points as meant, however many digits: 1e14 + i exactly
axis_spec "$T/r.ini" "mesh_k = 100000000000000:100000000000003:1"
[ "$("$G" expand "$T/r.ini" 2> /dev/null | tail -n +2 | cut -d, -f2 | tr '\n' ' ')" = \
  "1e+14 100000000000001 100000000000002 100000000000003 " ] || fail "a range of 15-digit values merged"
ok "15-digit stiffnesses stay apart, listed or as a range"

# the same value twice, however written: refused, nothing written
for line in "speed_rpm = 1000, 1e3, 1000.0" "speed_rpm = lin(900, 900, 3)" "mesh_k_shape = harmonic, harmonic" \
            "switch_roots = true, 1"; do
  axis_spec "$T/d.ini" "$line"
  expect_refused "$line" "d.ini:7: " "$G" expand "$T/d.ini"
  grep -qF "again: an axis lists each value once" "$T/err" || fail "$line: $(cat "$T/err")"
  expect_refused "$line (run)" "again: an axis lists each value once" "$G" run "$T/d.ini" -o "$T/D" --quiet
  [ -e "$T/D" ] && fail "$line: a refused run created $T/D"
done
axis_spec "$T/d.ini" "speed_rpm = 1000, 1e3, 1000.0"
expect_refused "1000, 1e3" "speed_rpm: value 2 ('1e3') is value 1 ('1000') again" "$G" expand "$T/d.ini"
ok "repeated values (1000, 1e3, 1000.0; lin(900, 900, 3); an enum or a bool twice) refused"

# mode = zip: an axis may repeat a value beside another axis that differs; only a job listed
# twice (every axis alike) is refused
axis_spec "$T/z.ini" "speed_rpm = 800, 900, 1000, 1100" "max_steps = 1e8, 1e8, 2e8, 1e8" "mode = zip"
[ "$("$G" expand "$T/z.ini" 2> /dev/null | tail -n +2 | cut -d, -f3 | tr '\n' ' ')" = \
  "100000000 100000000 200000000 100000000 " ] || fail "zip with max_steps 1e8 thrice: $("$G" expand "$T/z.ini" 2>&1)"
axis_spec "$T/z.ini" "speed_rpm = 800, 900, 800.0, 1100" "max_steps = 1e8, 1e8, 1e8, 50" "mode = zip"
expect_refused "zip job twice" "mode = zip: job 2 sets every axis as job 0 does" "$G" expand "$T/z.ini"
ok "mode = zip: a value repeated on one axis runs; a job repeated on every axis is refused"

# short decimals: the text %.12g gave them, so the shipped sweeps' columns are what they were
axis_spec "$T/f.ini" "te_um = 0.1:0.3:0.1" "torque_Nm = 0:2:0.1" "backlash_um = lin(0.1, 0.9, 9)"
"$G" expand "$T/f.ini" 2> /dev/null | tail -n +2 | cut -d, -f2-4 > "$T/f.csv" || fail "expand decimal ranges"
awk 'BEGIN { for (i = 0; i <= 2; i++) for (j = 0; j <= 20; j++) for (k = 0; k < 9; k++)
             printf "%.12g,%.12g,%.12g\n", 0.1 + i * 0.1, j * 0.1, 0.1 + 0.8 * k / 8 }' > "$T/f.want"
cmp -s "$T/f.csv" "$T/f.want" || fail "decimal ranges: $(diff "$T/f.csv" "$T/f.want" | head -5)"
for spec in sweeps/*.ini sweeps/paper/*.ini; do
  "$G" expand "$spec" 2> /dev/null | tail -n +2 | awk -F, -v s="$spec" '{ for (i = 2; i <= NF; i++) if ($i != "" && sprintf("%.12g", $i) != $i) { print s ": " $i; exit 1 } }' ||
    fail "a shipped axis value is not %.12g's text"
done
ok "decimal ranges and every shipped sweep's values keep %.12g's text"
echo "PASS: axis values are exact and each is given once"
