#!/usr/bin/env bash
# tier: fast
# test_spec_pitfalls.sh — the mistakes a new user makes in a spec get a message that names the
# likely cause: a key both set in [model] and swept, a list continued without its comma,
# an inline comment with '#', a misspelt key or section ("did you mean"), `run --set`;
# counts read in words ("1 job", "1 axis"); `sim` with transient = auto says whether it
# settled.  Every refusal exits 2.
. "$(dirname "$0")/sweep_common.inc"

# expect_refused NAME PATTERN CMD...: exit 2 and PATTERN (fixed string) in the message
expect_refused() {
  local name=$1 pat=$2; shift 2
  "$@" > "$T/out" 2> "$T/err"; local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2 ($(cat "$T/err"))"
  grep -qF -- "$pat" "$T/err" || fail "$name: message lacks '$pat': $(cat "$T/err")"
  ok "$name: $(head -c 160 "$T/err")"
}

printf '[model]\nspeed_rpm = 1000\n[run]\nrecord_periods = 2\n[sweep]\nspeed_rpm = 500, 600\n' > "$T/both.ini"
expect_refused "key in [model] and [sweep]" "$T/both.ini:6: speed_rpm: set in [model] at line 2" "$G" expand "$T/both.ini"
# the same key in [sweep] before [model]: the file is read whole before the check
printf '[sweep]\nspeed_rpm = 500, 600\n[model]\nspeed_rpm = 1000\n' > "$T/both2.ini"
expect_refused "key in [sweep] and later [model]" "at line 4" "$G" expand "$T/both2.ini"

printf '[sweep]\nspeed_rpm = 500, 600\n   700, 800\n' > "$T/comma.ini"
expect_refused "missing comma" "$T/comma.ini:3: speed_rpm: this indented line ('700, 800')" "$G" expand "$T/comma.ini"
grep -qF "trailing comma" "$T/err" || fail "missing comma: the message does not name the comma"
grep -qF "given twice" "$T/err" && fail "missing comma: still called an axis given twice"
# with the comma the same lines are one axis of four values
printf '[sweep]\nspeed_rpm = 500, 600,\n   700, 800\n' > "$T/comma_ok.ini"
[ "$("$G" expand "$T/comma_ok.ini" 2>/dev/null | tail -n +2 | wc -l)" -eq 4 ] || fail "continued list with its comma"
# an unindented second line is the axis given twice
printf '[sweep]\nspeed_rpm = 500, 600\nspeed_rpm = 700\n' > "$T/twice.ini"
expect_refused "axis given twice" "axis given twice (first at line 2)" "$G" expand "$T/twice.ini"

printf '[model]\nte_um = 5 # the amplitude\n' > "$T/hash.ini"
expect_refused "inline '#' comment" "$T/hash.ini:2: te_um: '5 # the amplitude' holds a comment mark" "$G" params "$T/hash.ini"
printf '[model]\nte_um = 5;note\n' > "$T/semi.ini"
expect_refused "';' without a blank" "comment mark" "$G" params "$T/semi.ini"
printf '[sweep]\nspeed_rpm = 500, 600 # note\n' > "$T/hash_axis.ini"
expect_refused "inline '#' on an axis" "$T/hash_axis.ini:2: speed_rpm" "$G" expand "$T/hash_axis.ini"
# a blank then ';' is a comment: the value before it is taken
printf '[model]\nte_um = 7.5   ; the amplitude\n' > "$T/semi_ok.ini"
"$G" params "$T/semi_ok.ini" > "$T/out" 2>&1 || fail "a ' ;' comment refused: $(cat "$T/out")"
grep -Eq '^  te_um +=  *7\.5 ' "$T/out" || fail "a ' ;' comment: te_um is not 7.5: $(grep te_um "$T/out")"
ok "a blank then ';' starts a comment (te_um = 7.5)"

# "did you mean": the nearest key by edit distance, for spec lines, axes and --set
expect_refused "misspelt key" "speed_rmp: unknown parameter; did you mean speed_rpm?" \
  "$G" sim --set speed_rmp=900 -o "$T/none"
printf '[model]\nbaklash_um = 5\n' > "$T/typo.ini"
expect_refused "misspelt key in a spec" "$T/typo.ini:2: baklash_um: unknown parameter; did you mean backlash_um?" \
  "$G" params "$T/typo.ini"
printf '[sweep]\nbearing_clearence_um = 0, 10\n' > "$T/typo_axis.ini"
expect_refused "misspelt axis" "did you mean bearing_clearance_um?" "$G" expand "$T/typo_axis.ini"
printf '[modle]\nte_um = 5\n' > "$T/typo_sec.ini"
expect_refused "misspelt section" "did you mean [model]?" "$G" params "$T/typo_sec.ini"
expect_refused "unrelated key" "unknown parameter" "$G" sim --set zzzzzz=1 -o "$T/none"
grep -qF "did you mean" "$T/err" && fail "a suggestion for an unrelated name: $(cat "$T/err")"
[ -e "$T/none" ] && fail "a refused sim created its output directory"

# run and expand take no --set, and say why
tiny_spec "$T/tiny.ini"
expect_refused "run --set" "put the key into the spec" "$G" run "$T/tiny.ini" --set te_um=5 -o "$T/r"
grep -qF "manifest" "$T/err" || fail "run --set: the message does not say why (the manifest's hash)"
[ -e "$T/r" ] && fail "run --set created the output directory"

# counts in words
printf '[sweep]\nspeed_rpm = 500, 600\n' > "$T/one_axis.ini"
"$G" expand "$T/one_axis.ini" 2> "$T/err" > /dev/null
grep -qF "2 jobs (grid of 1 axis)" "$T/err" || fail "one axis: $(cat "$T/err")"
printf '[run]\nrecord_periods = 2\n' > "$T/no_axis.ini"
"$G" expand "$T/no_axis.ini" 2> "$T/err" > /dev/null
grep -qF "1 job " "$T/err" && ! grep -qE "1 jobs|0 axes" "$T/err" || fail "no axis: $(cat "$T/err")"
ok "counts in words: $(cat "$T/err")"

# sim with transient = auto says whether it settled, from when, and the period found
"$G" sim --set torque_fluct=0 --set bearing_clearance_um=0 --set transient=auto --set record_periods=4 \
  -o "$T/auto" > "$T/out" || fail "sim transient = auto"
grep -qE "transient = auto +settled: window from t = [0-9.e-]+ s " "$T/out" &&
  grep -qE "^  window +period 1 at the [0-9.e-]+ s stroboscope" "$T/out" ||
  fail "sim auto, settled: $(cat "$T/out")"
"$G" sim --set transient=auto --set record_periods=2 --set t_end=0.05 -o "$T/auto2" > "$T/out" || fail "sim auto 2"
grep -qF "not settled before t_end = 0.05 s" "$T/out" || fail "sim auto, not settled: $(cat "$T/out")"
ok "sim transient = auto reports settling: $(grep -h 'transient = auto' "$T/out")"
# continuation whose first job records from rest: warned before anything runs (run, expand)
printf '[model]\ntorque_fluct = 0\n[run]\ncontinuation = both\nrecord_periods = 4\n[sweep]\nspeed_rpm = 900, 1000\n' > "$T/rest.ini"
"$G" run "$T/rest.ini" -o "$T/rest" --quiet 2> "$T/err" || fail "run rest.ini: $(cat "$T/err")"
grep -qF "warning: job 0 starts its continuation chain from rest" "$T/err" || fail "no warning of a window at rest: $(cat "$T/err")"
"$G" expand "$T/rest.ini" 2> "$T/err" > /dev/null
grep -qF "starts its continuation chain from rest" "$T/err" || fail "expand: no warning of a window at rest"
# continuation = down: the chain starts at the last value
sed 's/both/down/' "$T/rest.ini" > "$T/rest_down.ini"
"$G" expand "$T/rest_down.ini" 2> "$T/err" > /dev/null
grep -qF "warning: job 1 starts" "$T/err" || fail "continuation = down: the warning names another job: $(cat "$T/err")"
for fix in "transient = auto" "transient_periods = 50"; do
  sed "s/^record_periods = 4/record_periods = 4\n$fix/" "$T/rest.ini" > "$T/fixed.ini"
  "$G" expand "$T/fixed.ini" 2> "$T/err" > /dev/null || fail "expand with $fix"
  grep -q "warning" "$T/err" && fail "a warning with $fix: $(cat "$T/err")"
done
sed 's/both/none/' "$T/rest.ini" > "$T/rest_none.ini"
"$G" expand "$T/rest_none.ini" 2> "$T/err" > /dev/null
grep -q "warning" "$T/err" && fail "a warning without continuation: $(cat "$T/err")"
ok "a continuation chain recorded from rest is warned of (run, expand), not with a transient or without continuation"
echo "PASS: spec pitfalls"
