#!/usr/bin/env bash
# tier: fast
# test_cli_errors.sh — `gearsweep sim` on bad input: every case must exit 2 and print a
# message naming where the problem is (FILE:LINE: KEY for a spec file, the --set
# option for an override), and must not create the output directory.  Bad arguments get
# the same message from every command.  An existing
# non-empty output directory is refused without --force and left untouched.
#
# Prints one line per check; exits non-zero if any check fails.
# Usage: GEARSWEEP=build/gearsweep bash tests/test_cli_errors.sh
set -u
G=${GEARSWEEP:-build/gearsweep}
if [ ! -x "$G" ]; then
  echo "FAIL: $G is not an executable (set GEARSWEEP)"
  exit 1
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
passed=0 failed=0

ok() { passed=$((passed + 1)); echo "ok   $1"; }
bad() { failed=$((failed + 1)); echo "FAIL $1: $2"; }

# run NAME EXPECTED_RC FRAGMENT OUTDIR -- ARGS...: run the binary, check the exit code,
# that stderr contains FRAGMENT (fixed string) and that OUTDIR was not created.
run() {
  local name=$1 want_rc=$2 frag=$3 outdir=$4
  shift 5
  "$G" "$@" >"$tmp/stdout" 2>"$tmp/stderr"
  local rc=$?
  local msg
  msg=$(head -c 300 "$tmp/stderr" | tr '\n' ' ')
  if [ "$rc" -ne "$want_rc" ]; then
    bad "$name" "exit $rc, expected $want_rc (stderr: $msg)"
  elif ! grep -qF -- "$frag" "$tmp/stderr"; then
    bad "$name" "stderr lacks '$frag' (stderr: $msg)"
  elif [ -n "$outdir" ] && [ -e "$outdir" ]; then
    bad "$name" "the output directory $outdir was created"
  else
    ok "$name  ($msg)"
  fi
}

# spec NAME LINE KEY CONTENT: a spec file whose line LINE (key KEY) is bad
spec() {
  local name=$1 line=$2 key=$3 content=$4
  local f="$tmp/$name.ini"
  printf '%b' "$content" >"$f"
  local frag="$f:$line:"
  [ -n "$key" ] && frag="$f:$line: $key"
  run "$name" 2 "$frag" "$tmp/out_$name" -- sim "$f" -o "$tmp/out_$name"
}

spec unknown_key            2 foo                "[model]\nfoo = 1\n"
spec unknown_key_in_run     3 speed_rpm          "[run]\nrtol = 1e-8\nspeed_rpm = 900\n"
spec not_a_number           2 mass_pinion        "[model]\nmass_pinion = abc\n"
spec empty_value            2 mass_gear          "[model]\nmass_gear =\n"
spec negative_mass          3 mass_pinion        "[model]\nmass_gear = 1.3\nmass_pinion = -1\n"
spec zero_inertia           2 inertia_gear       "[model]\ninertia_gear = 0\n"
spec zero_mesh_stiffness    2 mesh_k             "[model]\nmesh_k = 0\n"
spec zero_bearing_stiffness 2 bearing_k_axial    "[model]\nbearing_k_axial = 0\n"
spec zero_teeth             2 teeth_pinion       "[model]\nteeth_pinion = 0\n"
spec fractional_teeth       2 teeth_gear         "[model]\nteeth_gear = 60.5\n"
spec gear_not_above_pinion  3 teeth_gear         "[model]\nteeth_pinion = 60\nteeth_gear = 60\n"
spec gear_below_pinion_default_gear 2 teeth_pinion "[model]\nteeth_pinion = 70\n"
spec nan_value              2 te_um              "[model]\nte_um = nan\n"
spec inf_value              2 torque_Nm          "[model]\ntorque_Nm = inf\n"
spec overflow_value         2 mesh_k             "[model]\nmesh_k = 1e999\n"
spec unknown_section        2 bar                "[foo]\nbar = 1\n"
spec key_outside_section    1 speed_rpm          "speed_rpm = 900\n"
spec malformed_line         2 ""                 "[model]\nthis is not a key\n"
spec unit_slip              2 speed_rpm          "[model]\nspeed_rpm = 1000rpm\n"
spec unit_slip_um           2 backlash_um        "[model]\nbacklash_um = 10 um\n"
spec bad_enum               2 mesh_k_shape       "[model]\nmesh_k_shape = square\n"
spec bad_axial_force        2 axial_force        "[model]\naxial_force = torque\n"
spec indented_key           3 mass_pinion        "[model]\nmass_pinion = 1.3\n  mass_gear = 2\n"
spec indented_section       3 rtol               "[run]\nrtol = 1e-9\n  [model]\nmass_gear = 2\n"
spec long_line              2 ""                 "[model]\n; $(printf '%0.s-' $(seq 1 230))\nmass_pinion = -1\n"
spec line_after_long_comment 3 mass_pinion       "[model]\n; $(printf '%0.s-' $(seq 1 190))\nmass_pinion = -1\n"
spec record_from_at_t_end   2 record_from        "[run]\nrecord_from = 3\nt_end = 3\n"
spec record_from_after_t_end 3 record_from       "[run]\nt_end = 2\nrecord_from = 2.5\n"
spec t_end_before_default_record_from 2 t_end    "[run]\nt_end = 2\n"

run missing_spec_file        2 "$tmp/none.ini"  "$tmp/out_missing" -- sim "$tmp/none.ini" -o "$tmp/out_missing"
run unknown_option           2 "unknown option '--bogus'" "$tmp/out_opt" -- sim --bogus -o "$tmp/out_opt"
run set_without_equals       2 "--set mass_pinion: expected KEY=VALUE" "$tmp/out_set1" -- sim --set mass_pinion -o "$tmp/out_set1"
run set_missing_argument     2 "--set needs KEY=VALUE" "$tmp/out_set2" -- sim -o "$tmp/out_set2" --set
run set_out_of_range         2 "--set mass_pinion=-1: mass_pinion" "$tmp/out_set3" -- sim --set mass_pinion=-1 -o "$tmp/out_set3"
run set_unknown_key          2 "--set foo=1: foo" "$tmp/out_set4" -- sim --set foo=1 -o "$tmp/out_set4"
run set_nan                  2 "--set rtol=nan: rtol" "$tmp/out_set5" -- sim --set rtol=nan -o "$tmp/out_set5"
run set_wrong_section        2 "--set model.rtol=1e-9: rtol" "$tmp/out_set6" -- sim --set model.rtol=1e-9 -o "$tmp/out_set6"
run set_cross_key            2 "--set teeth_pinion=70: " "$tmp/out_set7" -- sim --set teeth_pinion=70 -o "$tmp/out_set7"
run sim_without_output       2 "-o DIR is required" "" -- sim

# One parser for every command (cli_options.h): the same mistake gets the same words.
for c in params sim hbm expand run merge attractors; do
  run "unknown_option_$c" 2 "gearsweep $c: unknown option '--bogus'" "" -- $c --bogus
done
for c in expand run merge attractors; do
  run "max_jobs_without_value_$c" 2 "gearsweep $c: --max-jobs needs a job count from 1 to 1000000000" "" -- $c x --max-jobs
  run "max_jobs_zero_$c" 2 "gearsweep $c: --max-jobs needs a job count from 1 to 1000000000, not '0'" "" -- $c x --max-jobs 0
done
for c in sim hbm run merge; do
  run "output_without_value_$c" 2 "gearsweep $c: -o needs a directory" "" -- $c x -o
  run "output_missing_$c" 2 "gearsweep $c: -o DIR is required; usage: gearsweep $c " "" -- $c x
done
for c in params sim hbm; do
  run "set_without_value_$c" 2 "gearsweep $c: --set needs KEY=VALUE" "" -- $c --set
done

# An existing, non-empty output directory: refused without --force, contents untouched.
keep="$tmp/results"
mkdir -p "$keep"
printf 'earlier results\n' >"$keep/summary.csv"
cp "$keep/summary.csv" "$tmp/summary.before"
touch -d '2001-01-01 00:00:00' "$keep/summary.csv"
run existing_dir_refused 2 "$keep" "" -- sim --set t_end=0.05 --set record_from=0.04 -o "$keep"
if cmp -s "$keep/summary.csv" "$tmp/summary.before" && [ "$(ls -A "$keep" | wc -l)" -eq 1 ] &&
   [ "$(stat -c %Y "$keep/summary.csv")" = "$(date -d '2001-01-01 00:00:00' +%s)" ]; then
  ok "existing_dir_untouched"
else
  bad "existing_dir_untouched" "contents of $keep changed: $(ls -A "$keep" | tr '\n' ' ')"
fi
# the same directory with --force is accepted (so the refusal above is about the contents)
if "$G" sim --set t_end=0.05 --set record_from=0.04 -o "$keep" --force >"$tmp/stdout" 2>"$tmp/stderr" &&
   [ -s "$keep/summary.csv" ] && ! cmp -s "$keep/summary.csv" "$tmp/summary.before"; then
  ok "existing_dir_with_force_overwritten"
else
  bad "existing_dir_with_force_overwritten" "$(head -c 300 "$tmp/stderr")"
fi

echo "cli_errors: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
