#!/usr/bin/env bash
# tier: fast
# test_sweep_hostile.sh — hostile inputs to `run`, `merge` and the spec reader are refused with a
# clear message and exit 2, and nothing already written is damaged: another sweep's journal,
# a corrupt journal header, a directory that holds no sweep, a spec on a pipe, repeated keys
# and sections, malformed section lines, over-long paths and lines.
. "$(dirname "$0")/sweep_common.inc"

small_spec() { # small_spec FILE SPEEDS [extra [run] lines]
  {
    printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 60\nrecord_periods = 10\n'
    [ $# -gt 2 ] && printf '%s\n' "${@:3}"
    printf '[sweep]\nspeed_rpm = %s\n' "$2"
  } > "$1"
}
# expect_refused NAME PATTERN CMD...: exit 2 and PATTERN in the message
expect_refused() {
  local name=$1 pat=$2; shift 2
  "$@" > "$T/out" 2> "$T/err"; local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2 ($(cat "$T/err"))"
  grep -q -- "$pat" "$T/err" || fail "$name: message lacks '$pat': $(cat "$T/err")"
}

# another sweep's journal copied in (a larger sweep): refused before any record is used,
# with and without continuation (which also carries each unit's final state)
for cont in none both; do
  small_spec "$T/a_$cont.ini" "800, 900" "continuation = $cont"
  small_spec "$T/b_$cont.ini" "800:1300:100" "continuation = $cont"
  "$G" run "$T/a_$cont.ini" -o "$T/A_$cont" --quiet || fail "run A ($cont)"
  "$G" run "$T/b_$cont.ini" -o "$T/B_$cont" --quiet || fail "run B ($cont)"
  cp "$T/A_$cont/summary.csv" "$T/A_$cont.summary"
  cp "$T/B_$cont/journal.bin" "$T/A_$cont/"
  expect_refused "another sweep's journal ($cont)" "journal belongs to another spec" \
    "$G" run "$T/a_$cont.ini" -o "$T/A_$cont" --resume --quiet
  cmp -s "$T/A_$cont/summary.csv" "$T/A_$cont.summary" || fail "refused resume changed summary.csv ($cont)"
done
ok "another sweep's journal: refused (journal belongs to another spec), exit 2"

# one corrupted header byte: a corrupt journal, not another shard or spec
small_spec "$T/c.ini" "800, 900"
"$G" run "$T/c.ini" -o "$T/C" --quiet || fail "run C"
for at in 8 16 24 28 32 36; do
  cp -r "$T/C" "$T/C$at"
  printf '\376' | dd of="$T/C$at/journal.bin" bs=1 seek=$at conv=notrunc status=none
  expect_refused "header byte $at corrupted" "corrupt journal" "$G" run "$T/c.ini" -o "$T/C$at" --resume --quiet
  expect_refused "header byte $at corrupted, merge" "corrupt journal" "$G" merge "$T/C$at" -o "$T/M$at"
done
ok "a corrupted header byte: reported as a corrupt journal"

# a spec on a pipe is read once: the text hashed and copied is the text that ran
small_spec "$T/p.ini" "800, 900"
"$G" run <(cat "$T/p.ini") -o "$T/P1" --quiet || fail "run from a pipe"
"$G" run /dev/stdin -o "$T/P2" --quiet < <(cat "$T/p.ini") || fail "run from /dev/stdin"
"$G" run "$T/p.ini" -o "$T/P3" --quiet || fail "run from the file"
for d in P1 P2; do
  cmp -s "$T/p.ini" "$T/$d/spec.ini" || fail "$d: spec.ini is not the spec given"
  same "$T/P3" "$T/$d" summary.csv poincare.npy
done
ok "a spec on a pipe or /dev/stdin: read once, runs its own jobs"

# repeated keys and sections, a section line without ']': refused with their lines
printf '[model]\nmass_pinion = 1\n[run]\nrecord_periods = 10\nrecord_periods = 12\n' > "$T/d.ini"
expect_refused "repeated [run] key (sim)" "d.ini:5: record_periods: given twice (first at line 4)" \
  "$G" sim "$T/d.ini" -o "$T/dsim"
expect_refused "repeated [run] key (run)" "d.ini:5: record_periods: given twice (first at line 4)" \
  "$G" run "$T/d.ini" -o "$T/drun"
[ ! -e "$T/drun" ] || fail "a refused spec created its output directory"
printf '[run]\nrecord_periods = 10\n[model\nmass_pinion = 1\n' > "$T/m.ini"
expect_refused "section line without ]" "m.ini:3: section line '\[model' has no closing" "$G" params "$T/m.ini"
ok "repeated keys and sections, a section line without ']': refused with FILE:LINE"

# --resume into a directory that holds no sweep: refused, and nothing in it touched
small_spec "$T/r.ini" "800, 900"
printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 60\nrecord_periods = 10\n' > "$T/sim.ini"
"$G" sim "$T/sim.ini" -o "$T/SIM" > /dev/null || fail "sim"
"$G" run "$T/b_none.ini" -o "$T/OTHER" --quiet || fail "another sweep"
rm "$T/OTHER/manifest.json" "$T/OTHER/journal.bin"
mkdir "$T/SPEC_ONLY"; cp "$T/b_none.ini" "$T/SPEC_ONLY/spec.ini"   # another spec's start
for d in SIM OTHER SPEC_ONLY; do
  (cd "$T/$d" && find . -type f -exec sha256sum {} + | sort) > "$T/$d.before"
  # a sim's directory is known by its manifest; the others hold no manifest
  pat="no manifest.json: not a directory of this sweep"
  [ $d = SIM ] && pat="holds the results of \`gearsweep sim\`, not a sweep; resuming is refused"
  expect_refused "--resume into $d" "$pat" \
    "$G" run "$T/r.ini" -o "$T/$d" --resume --quiet
  [ $d = SIM ] && expect_refused "run into $d" "holds the results of \`gearsweep sim\`" \
    "$G" run "$T/r.ini" -o "$T/$d" --quiet
  (cd "$T/$d" && find . -type f -exec sha256sum {} + | sort) > "$T/$d.after"
  cmp -s "$T/$d.before" "$T/$d.after" || fail "--resume into $d changed it: $(diff "$T/$d.before" "$T/$d.after")"
done
# what a run stopped before its manifest leaves (its own spec.ini, run.lock) is resumed
mkdir "$T/STARTED"; cp "$T/r.ini" "$T/STARTED/spec.ini"; : > "$T/STARTED/run.lock"
"$G" run "$T/r.ini" -o "$T/STARTED" --resume --quiet || fail "--resume of a run stopped before its manifest"
mkdir "$T/EMPTY"
"$G" run "$T/r.ini" -o "$T/EMPTY" --resume --quiet || fail "--resume into an empty directory"
same "$T/STARTED" "$T/EMPTY" summary.csv poincare.npy
ok "--resume into a sim's or another sweep's directory: refused, untouched; a bare start resumes"

# an output path too long for the files written into it: refused before anything is made
# (no file name cut short into a stray file such as "run.l")
long="$T/L"; while [ ${#long} -lt 4040 ]; do long="$long/$(printf 'd%.0s' {1..200})"; done
expect_refused "over-long -o (run)" "too long" "$G" run "$T/r.ini" -o "$long" --quiet
expect_refused "over-long -o (sim)" "too long" "$G" sim "$T/sim.ini" -o "$long"
expect_refused "over-long -o (merge)" "too long" "$G" merge "$T/EMPTY" -o "$long"
[ ! -e "$T/L" ] || fail "a refused over-long path created directories"
mkdir -p "$long" || fail "test set-up: mkdir -p of a ${#long}-character path"
expect_refused "over-long -o (run --resume)" "too long" "$G" run "$T/r.ini" -o "$long" --resume --quiet
[ -z "$(find "$T/L" -type f)" ] || fail "a refused over-long path left files: $(find "$T/L" -type f | head -3)"
ok "an over-long output path: refused cleanly, nothing made"

# a merge that fails midway (a shard's kept time history is missing) leaves nothing behind,
# and the same merge, run again once the file is back, succeeds
small_spec "$T/k.ini" "800, 900"
printf '[output]\nkeep_timeseries = 0, 1\n' >> "$T/k.ini"
"$G" run "$T/k.ini" -o "$T/K1" --shard 1/2 --quiet || fail "shard 1/2"
"$G" run "$T/k.ini" -o "$T/K2" --shard 2/2 --quiet || fail "shard 2/2"
"$G" run "$T/k.ini" -o "$T/KALL" --quiet || fail "unsharded run"
ts=$(cd "$T/K1" && ls timeseries_*.npy | head -1)
[ -n "$ts" ] || fail "test set-up: shard 1 kept no time history"
mv "$T/K1/$ts" "$T/$ts"
"$G" merge "$T/K1" "$T/K2" -o "$T/KM" 2> "$T/err"; rc=$?
[ $rc -ne 0 ] || fail "merge with a missing time history succeeded"
[ ! -e "$T/KM" ] || fail "a failed merge left $(ls "$T/KM" | tr '\n' ' ')"
mkdir "$T/KE"
"$G" merge "$T/K1" "$T/K2" -o "$T/KE" 2> "$T/err" && fail "merge into an empty directory succeeded"
[ -d "$T/KE" ] && [ -z "$(ls -A "$T/KE")" ] || fail "a failed merge into an empty directory left $(ls -A "$T/KE")"
mv "$T/$ts" "$T/K1/$ts"
"$G" merge "$T/K1" "$T/K2" -o "$T/KM" 2> "$T/err" || fail "retried merge: $(cat "$T/err")"
"$G" merge "$T/K1" "$T/K2" -o "$T/KE" 2> "$T/err" || fail "retried merge into the empty directory: $(cat "$T/err")"
same "$T/KALL" "$T/KM" summary.csv poincare.npy "$ts"
same "$T/KALL" "$T/KE" summary.csv poincare.npy
# a used directory is refused with a hint merge can follow (merge has no --force)
expect_refused "merge into a used directory" "merge into a new or empty directory" \
  "$G" merge "$T/K1" "$T/K2" -o "$T/KM"
grep -q -- "--force" "$T/err" && fail "merge's refusal names --force, an option merge does not have"
ok "a failed merge leaves nothing half-made; its retry works; a used directory is refused honestly"
