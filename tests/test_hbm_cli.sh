#!/usr/bin/env bash
# tier: fast
# `gearsweep hbm`: bad input exits 2 with a message naming the key; a good
# single point and a short continuation write frf.csv and coeffs.npy; a continuation
# prints each bifurcation frf.csv holds.
set -u
bin=${GEARSWEEP:-build/gearsweep}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
base=(--set torque_fluct=0 --set bearing_clearance_um=0)

# expect_fail NAME PATTERN ARGS...: exit code 2 and PATTERN in stderr
expect_fail() {
  local name=$1 pat=$2
  shift 2
  "$bin" hbm "$@" -o "$tmp/$name" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ $rc -ne 2 ] || ! grep -q -- "$pat" "$tmp/err"; then
    echo "FAIL: $name: exit $rc (want 2), stderr: $(cat "$tmp/err")"
    fails=$((fails + 1))
  else
    echo "PASS: $name: $(cat "$tmp/err")"
  fi
}

expect_fail h0 "harmonics: 0 is out of range" "${base[@]}" --set harmonics=0
expect_fail samples "samples: 8 is below 2·harmonics + 1 = 9" "${base[@]}" --set harmonics=4 --set samples=8
expect_fail tau "torque_fluct: 0.05 makes the response shaft-periodic.*base = shaft.*gearsweep run" --set bearing_clearance_um=0
expect_fail range0 "to: the range 1000 to 1000 has zero length" "${base[@]}" --set from=1000 --set to=1000
expect_fail half_range "to: a range needs both from and to" "${base[@]}" --set from=1000
expect_fail subh "harmonics: 1 is below 2" "${base[@]}" --set subharmonic=2 --set harmonics=1
expect_fail param "param: 'rtol' is not one of" "${base[@]}" --set hbm.param=rtol
expect_fail subh_shaft "subharmonic: 2 applies to base = mesh" "${base[@]}" --set base=shaft --set subharmonic=2 --set harmonics=90

# the spec file's line is named
printf '[hbm]\nharmonics = 3\nsamples = 4\n' >"$tmp/bad.ini"
expect_fail spec_line "bad.ini:3: samples" "$tmp/bad.ini" "${base[@]}"

# good runs
if "$bin" hbm "${base[@]}" --set harmonics=8 -o "$tmp/one" >"$tmp/out" 2>"$tmp/err" &&
   [ "$(wc -l <"$tmp/one/frf.csv")" -eq 2 ] && [ -s "$tmp/one/coeffs.npy" ] && [ -s "$tmp/one/orbit.npy" ] &&
   head -1 "$tmp/one/frf.csv" | grep -q '^speed_rpm,omega_m,y_p_p2p_um,y_p_mean_um,.*delta_y_h4_um,stable,max_multiplier,bifurcation,bifurcation_at,newton_iters,residual$'; then
  echo "PASS: single point: $(tail -1 "$tmp/one/frf.csv" | cut -d, -f1-3)"
else
  echo "FAIL: single point: $(cat "$tmp/err")"; fails=$((fails + 1))
fi
if "$bin" hbm "${base[@]}" --set harmonics=8 --set from=1000 --set to=1100 -o "$tmp/curve" >"$tmp/out" 2>"$tmp/err" &&
   [ "$(wc -l <"$tmp/curve/frf.csv")" -ge 4 ] && tail -1 "$tmp/curve/frf.csv" | grep -q '^1100,' &&
   [ ! -e "$tmp/curve/orbit.npy" ]; then
  echo "PASS: continuation 1000 to 1100: $(($(wc -l <"$tmp/curve/frf.csv") - 1)) points"
else
  echo "FAIL: continuation: $(cat "$tmp/err") $(cat "$tmp/curve/frf.csv" 2>/dev/null | tail -2)"; fails=$((fails + 1))
fi

# a period-2 branch from the integrator's orbit (start = integrate) against `sim` itself
if "$bin" hbm "${base[@]}" --set speed_rpm=2600 --set subharmonic=2 --set harmonics=32 --set start=integrate \
     -o "$tmp/sub" >"$tmp/out" 2>"$tmp/err" &&
   "$bin" sim "${base[@]}" --set speed_rpm=2600 --set transient_periods=3000 --set record_periods=40 \
     -o "$tmp/sim" >/dev/null 2>>"$tmp/err"; then
  hb=$(tail -1 "$tmp/sub/frf.csv" | cut -d, -f3)
  si=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "y_p_p2p_um") c = i } NR == 2 { print $c }' "$tmp/sim/summary.csv")
  if awk -v a="$hb" -v b="$si" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-3 * b) }'; then
    echo "PASS: period 2 at 2600 r/min: hbm y_p p2p $hb um, sim $si um"
  else
    echo "FAIL: period 2 at 2600 r/min: hbm y_p p2p $hb um, sim $si um"; fails=$((fails + 1))
  fi
else
  echo "FAIL: period 2 at 2600 r/min: $(cat "$tmp/err")"; fails=$((fails + 1))
fi

# folds (the test_hbm.c case with two turning points): bifurcation_at is the turning
# point, the extreme parameter of the points around the label (the curve may stop later,
# at a grazing corner above both folds: exit 1 with the curve written)
"$bin" hbm --set torque_fluct=0 --set bearing_clearance_um=0 --set mesh_c=519 --set bearing_c_radial=541 \
  --set bearing_c_axial=392 --set te_um=5 --set harmonics=20 --set from=1000 --set to=2000 --set max_points=200 \
  -o "$tmp/folds" >"$tmp/out" 2>"$tmp/err"
if [ -s "$tmp/folds/frf.csv" ] &&
   awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
            { p[NR] = $1; b[NR] = $c["bifurcation"]; at[NR] = $c["bifurcation_at"] }
            END { n = 0
                  for (r in b) if (b[r] == "fold") {
                    n++; lo = 1e300; hi = -1e300
                    for (q = r - 3; q <= r + 3; q++) if (q in p) { if (p[q] < lo) lo = p[q]; if (p[q] > hi) hi = p[q] }
                    if (at[r] != lo && at[r] != hi) exit 1 }
                  exit !(n == 2) }' "$tmp/folds/frf.csv"; then
  echo "PASS: folds at $(awk -F, '$0 ~ /,fold,/ { printf "%s ", $(NF - 2) }' "$tmp/folds/frf.csv")r/min (turning points)"
else
  echo "FAIL: folds: $(cat "$tmp/err") $(grep fold "$tmp/folds/frf.csv" 2>/dev/null)"; fails=$((fails + 1))
fi

# the default step control finds, over the README's 400-4000 r/min, every change of
# stability that 1 r/min steps find where they cluster (the narrow period-2 window near
# 900 r/min; the Neimark-Sacker pair and period doublings near 1860-1920 r/min): same
# kind, within 0.5 r/min
bifs() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
                  $c["bifurcation"] != "" { print $c["bifurcation"], $c["bifurcation_at"] }' "$1"; }
"$bin" hbm "${base[@]}" --set from=400 --set to=4000 -o "$tmp/readme" >"$tmp/readme.out" 2>"$tmp/err"
rc_readme=$?
# hbm prints what it found: one line per bifurcation of frf.csv, with its kind and where
n_said=$(grep -c '^    speed_rpm = ' "$tmp/readme.out")
unsaid=""
while read -r kind at; do
  case $kind in fold) word="fold" ;; pd) word="period doubling" ;; ns) word="Neimark-Sacker" ;; *) word=$kind ;; esac
  grep -q "speed_rpm = $(printf '%-12.6g' "$at") $word" "$tmp/readme.out" || unsaid="$unsaid $kind@$at"
done < <(bifs "$tmp/readme/frf.csv")
if [ -z "$unsaid" ] && [ "$n_said" -eq "$(bifs "$tmp/readme/frf.csv" | wc -l)" ] && [ "$n_said" -gt 0 ]; then
  echo "PASS: hbm prints its $n_said bifurcations: $(grep -A2 '^  bifurcations' "$tmp/readme.out" | tail -2 | tr -s ' ')"
else
  echo "FAIL: hbm's bifurcation lines ($n_said) miss$unsaid: $(cat "$tmp/readme.out")"; fails=$((fails + 1))
fi
missing=""
for r in "850 1000" "1820 1960"; do
  set -- $r
  "$bin" hbm "${base[@]}" --set from=$1 --set to=$2 --set step=1 -o "$tmp/fine_$1" >"$tmp/out" 2>>"$tmp/err"
  while read -r kind at; do
    bifs "$tmp/readme/frf.csv" | awk -v k="$kind" -v a="$at" '$1 == k { d = $2 - a; if (d < 0) d = -d; if (d <= 0.5) f = 1 }
                                                         END { exit !f }' || missing="$missing $kind@$at"
  done < <(bifs "$tmp/fine_$1/frf.csv")
done
n_fine=$(cat "$tmp"/fine_*/frf.csv | awk -F, '$0 ~ /,(pd|ns|fold),/' | wc -l)
if [ $rc_readme -eq 0 ] && [ -z "$missing" ] && [ "$n_fine" -ge 6 ]; then
  echo "PASS: README continuation: $(($(wc -l <"$tmp/readme/frf.csv") - 1)) points; $(bifs "$tmp/readme/frf.csv" | tr '\n' ' ')"
else
  echo "FAIL: README continuation (exit $rc_readme) misses$missing of the $n_fine found with 1 r/min steps: $(cat "$tmp/err")"
  fails=$((fails + 1))
fi

# the defaults' clearances (b_b = 20 um: the axial pair floats, MODEL.md §6), from the
# linear guess and from the integrator: the axial means are centred (z_p = -z_g)
for start in auto integrate; do
  if "$bin" hbm --set torque_fluct=0 --set harmonics=16 --set speed_rpm=600 --set start=$start -o "$tmp/def_$start" \
       >"$tmp/out" 2>"$tmp/err" &&
     awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i }
              NR == 2 { zp = $c["z_p_mean_um"]; zg = $c["z_g_mean_um"]; d = zp + zg; if (d < 0) d = -d
                        exit !(zp > 0 && d <= 1e-9 * zp && $c["stable"] == 1) }' "$tmp/def_$start/frf.csv"; then
    echo "PASS: defaults at 600 r/min, start = $start: $(tail -1 "$tmp/def_$start/frf.csv" | cut -d, -f1-6)"
  else
    echo "FAIL: defaults at 600 r/min, start = $start: $(cat "$tmp/err")"; fails=$((fails + 1))
  fi
done
# where no solution is found, or none is unique, one plain sentence names the parameter
# (exit 1, the directory left empty) and no solver code
expect_plain() {
  local name=$1 pat=$2
  shift 2
  "$bin" hbm "$@" -o "$tmp/$name" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ $rc -eq 1 ] && grep -q -- "$pat" "$tmp/err" && ! grep -q 'KIN' "$tmp/err" && [ ! -e "$tmp/$name/frf.csv" ]; then
    echo "PASS: $name: $(cat "$tmp/err")"
  else
    echo "FAIL: $name: exit $rc (want 1), stderr: $(cat "$tmp/err")"; fails=$((fails + 1))
  fi
}
# the paper's base case (b_b = 20 um, 1000 r/min, tau = 0): the integration from rest does not
# settle there, so a converged balance is an unstable orbit (largest multiplier > 1), axially
# centred (mean z_p + z_g = 0)
if "$bin" hbm --set torque_fluct=0 --set harmonics=16 -o "$tmp/def_1000" >"$tmp/out" 2>"$tmp/err" &&
   awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i }
            NR == 2 { zp = $c["z_p_mean_um"]; d = zp + $c["z_g_mean_um"]; if (d < 0) d = -d
                      exit !($c["residual"] + 0 <= 1e-10 && d <= 1e-9 * (zp < 0 ? -zp : zp) &&
                             $c["stable"] == 0 && $c["max_multiplier"] > 1) }' "$tmp/def_1000/frf.csv"; then
  echo "PASS: defaults at 1000 r/min: an unstable orbit, $(tail -1 "$tmp/def_1000/frf.csv" | cut -d, -f1-4)"
else
  echo "FAIL: defaults at 1000 r/min: $(cat "$tmp/err")"; fails=$((fails + 1))
fi
# with no torque both gears float; which of them the last Newton iterate leaves untouched
# depends on the path Newton takes (a fresh Debian 12 root and this machine disagree), so either
# name is right as long as the sentence names the clearance
expect_plain floating_gear "stays inside its radial bearing clearance (bearing_clearance_um = 20)" \
  --set torque_fluct=0 --set harmonics=8 --set torque_Nm=0

[ $fails -eq 0 ]
