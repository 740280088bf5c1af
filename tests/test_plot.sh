#!/usr/bin/env bash
# scripts/plot.py draws every kind of figure from real and synthetic result directories:
# each PNG has the pixel size its --size × --dpi promise and is not blank; the numbers behind
# the figures are checked against known answers (tests/plot_selftest.py); bad input gives a
# one-line message and exit 2, never a traceback.  Skipped (exit 0, "SKIP") where
# /usr/bin/python3 lacks numpy or matplotlib.
# Data: tests/plot_synth.py (a 1-axis up/down sweep, a 2-axis sweep with periods), a short
# `gearsweep sim`, and a tiny `gearsweep run` once the sweep engine exists.
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${GEARSWEEP:-build/gearsweep}
case "$bin" in /*) ;; *) bin="$PWD/$bin" ;; esac
cd "$root" || exit 1
py=/usr/bin/python3
plot="$py $root/scripts/plot.py"

if ! [ -x "$py" ] || ! "$py" -c 'import numpy, matplotlib' 2>/dev/null; then
  echo "SKIP: $py has no numpy/matplotlib (scripts/install_deps.sh plot installs them)"
  exit 0
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0 passes=0
pass() { passes=$((passes + 1)); echo "PASS: $*"; }
fail() { fails=$((fails + 1)); echo "FAIL: $*"; }

# check_png FILE W H DPI — via plot_check.py (IHDR size, not blank)
check_png() {
  if out=$("$py" tests/plot_check.py png "$@"); then passes=$((passes + 1)); echo "$out"; else fails=$((fails + 1)); echo "$out"; fi
}

# draw NAME EXPECTED_FILE W H DPI -- plot.py arguments: runs plot.py, checks exit 0, that it
# printed the file it wrote, and the PNG.
draw() {
  local name=$1 file=$2 w=$3 h=$4 dpi=$5
  shift 6
  local log="$tmp/log.$passes.$fails"
  if ! $plot "$@" >"$log" 2>&1; then
    fail "$name: plot.py $* exited non-zero:"; sed 's/^/    /' "$log"; return
  fi
  if ! grep -qxF "$file" "$log"; then
    fail "$name: plot.py did not report writing $file:"; sed 's/^/    /' "$log"; return
  fi
  check_png "$file" "$w" "$h" "$dpi"
}

# refuse NAME PATTERN -- plot.py arguments: must exit 2 with a message matching PATTERN and
# no Python traceback.
refuse() {
  local name=$1 pat=$2
  shift 2
  local err="$tmp/err"
  $plot "$@" >/dev/null 2>"$err"
  local rc=$?
  if [ $rc -ne 2 ]; then fail "$name: exit $rc, expected 2"; sed 's/^/    /' "$err"; return; fi
  if grep -q Traceback "$err"; then fail "$name: traceback instead of a message"; sed 's/^/    /' "$err"; return; fi
  if ! grep -qE -e "$pat" "$err"; then fail "$name: message does not match /$pat/"; sed 's/^/    /' "$err"; return; fi
  pass "$name: exit 2: $(head -1 "$err")"
}

# --- synthetic run directories -----------------------------------------------------------
# sweep1: the sweep engine's layout (shared job ids, direction column, 15-column poincare.npy,
# timeseries_<job>_<dir>.npy); sweep1b: the same in issue 3's wording (distinct ids per branch).
s1="$tmp/sweep1" s2="$tmp/sweep2" s1b="$tmp/sweep1b"
"$py" tests/plot_synth.py "$s1" "$s2" "$s1b" || { echo "FAIL: plot_synth.py"; exit 1; }

# Default size (8x5 in at 100 dpi) and non-default ones, so that the size really follows.
draw "bifurcation y_p (up/down)" "$s1/bifurcation_y_p.png" 8 5 100 -- bifurcation "$s1"
draw "bifurcation z_p, 6x4 at 50 dpi" "$tmp/b.png" 6 4 50 -- bifurcation "$s1" --coord z_p -o "$tmp/b.png" --size 6x4 --dpi 50
draw "bifurcation, up branch only" "$tmp/bu.png" 8 5 100 -- bifurcation "$s1" --where direction=up -o "$tmp/bu.png"
draw "amplitude p2p" "$s1/amplitude_p2p_y_p_z_p.png" 8 5 100 -- amplitude "$s1"
draw "amplitude rms + force ratio" "$tmp/a.png" 7 7 80 -- amplitude "$s1" --stat rms --obs y_p,x,force_ratio -o "$tmp/a.png" --size 7x7 --dpi 80
draw "time history job 3 (up by default)" "$tmp/out/time_job3_up_y_p_z_p.png" 8 5 100 -- time "$s1" --job 3 --out-dir "$tmp/out"
draw "time history job 3 down" "$tmp/out/time_job3_down_y_p_z_p.png" 8 5 100 -- time "$s1" --job 3 --direction down --out-dir "$tmp/out"
draw "spectrum job 10" "$tmp/sp.png" 10 4 72 -- spectrum "$s1" --job 10 --obs y_p,x,delta_y -o "$tmp/sp.png" --size 10x4 --dpi 72
draw "phase job 3 down" "$tmp/ph.png" 5 5 120 -- phase "$s1" --job 3 --direction down -o "$tmp/ph.png" --size 5x5 --dpi 120
draw "issue-3 layout: bifurcation" "$s1b/bifurcation_y_p.png" 8 5 100 -- bifurcation "$s1b"
draw "issue-3 layout: phase job 20 (a down row)" "$s1b/phase_job20_down_y_p.png" 8 5 100 -- phase "$s1b" --job 20
draw "map period + p2p" "$s2/map_speed_rpm_bearing_clearance_um.png" 8 5 100 -- map "$s2"
draw "map with swapped axes, rms of x" "$tmp/m.png" 9 4 100 -- map "$s2" --axis bearing_clearance_um --coord x --stat rms -o "$tmp/m.png" --size 9x4
draw "bifurcation of a 2-axis sweep (one panel per clearance)" "$tmp/b2.png" 8 10 60 -- bifurcation "$s2" -o "$tmp/b2.png" --size 8x10 --dpi 60
draw "amplitude of a 2-axis sweep at one clearance" "$tmp/a2.png" 8 5 100 -- amplitude "$s2" --where bearing_clearance_um=20 -o "$tmp/a2.png"

# `all` writes every kind the directory supports.
rm -rf "$tmp/all1" "$tmp/all2"
if $plot all "$s1" --out-dir "$tmp/all1" >"$tmp/all1.log" 2>&1; then
  for f in bifurcation_y_p bifurcation_z_p amplitude_p2p_y_p_z_p time_job3_up_y_p_z_p spectrum_job3_up_y_p_z_p \
           phase_job3_up_y_p time_job3_down_y_p_z_p spectrum_job3_down_y_p_z_p phase_job3_down_y_p \
           time_job10_up_y_p_z_p spectrum_job10_up_y_p_z_p phase_job10_up_y_p; do
    check_png "$tmp/all1/$f.png" 8 5 100
  done
else
  fail "plot.py all sweep1:"; sed 's/^/    /' "$tmp/all1.log"
fi
if $plot all "$s2" --out-dir "$tmp/all2" --dpi 50 >"$tmp/all2.log" 2>&1; then
  for f in map_speed_rpm_bearing_clearance_um bifurcation_y_p amplitude_p2p_y_p_z_p time_job0_y_p_z_p; do
    check_png "$tmp/all2/$f.png" 8 5 50
  done
else
  fail "plot.py all sweep2:"; sed 's/^/    /' "$tmp/all2.log"
fi

# Vector formats.
for fmt in svg pdf; do
  if $plot bifurcation "$s1" --format $fmt --out-dir "$tmp/vec" >/dev/null 2>"$tmp/err" &&
     out=$("$py" tests/plot_check.py $fmt "$tmp/vec/bifurcation_y_p.$fmt"); then pass "$out"
  else fail "--format $fmt"; cat "$tmp/err"; fi
done

# --- a real `gearsweep sim` --------------------------------------------------------------
sim="$tmp/sim"
if [ ! -x "$bin" ]; then
  fail "$bin: not built (make)"
elif ! "$bin" sim --set t_end=0.2 --set record_from=0.15 -o "$sim" --force >"$tmp/sim.log" 2>&1; then
  fail "gearsweep sim:"; sed 's/^/    /' "$tmp/sim.log"
else
  draw "sim time history" "$sim/time_y_p_z_p.png" 8 5 100 -- time "$sim"
  draw "sim spectrum (spectrum.csv)" "$sim/spectrum_y_p_z_p.png" 8 5 100 -- spectrum "$sim"
  draw "sim spectrum to order 12, F_y from the time series" "$tmp/sim_sp.png" 6 3 100 -- spectrum "$sim" --obs y_p,F_y --max-order 12 -o "$tmp/sim_sp.png" --size 6x3
  draw "sim phase portrait" "$sim/phase_y_p.png" 8 5 100 -- phase "$sim"
  draw "sim phase portrait of x, shaft strobe" "$tmp/sim_ph.png" 4 4 100 -- phase "$sim" --coord x --strobe shaft -o "$tmp/sim_ph.png" --size 4x4
  if $plot all "$sim" --out-dir "$tmp/simall" --size 6.4x4.8 --dpi 50 >"$tmp/simall.log" 2>&1; then
    for f in time_y_p_z_p spectrum_y_p_z_p phase_y_p; do check_png "$tmp/simall/$f.png" 6.4 4.8 50; done
  else fail "plot.py all on a sim directory:"; sed 's/^/    /' "$tmp/simall.log"; fi
  # The numbers behind the figures.
  if "$py" tests/plot_selftest.py "$sim" "$s1" "$s2" >"$tmp/self.log" 2>&1; then
    pass "plot_selftest.py ($(grep -c '^PASS' "$tmp/self.log") checks)"
  else fail "plot_selftest.py:"; sed 's/^/    /' "$tmp/self.log"; fi
  refuse "sim dir has no axes for a bifurcation diagram" "no swept axis" bifurcation "$sim"
  refuse "sim dir has no poincare for --job" "timeseries_5.npy|no such job" time "$sim" --job 5
fi

# --- user errors: exit 2, one line, no traceback -------------------------------------------
refuse "missing directory" "no such directory" bifurcation "$tmp/nonexistent"
mkdir -p "$tmp/empty"
refuse "directory without summary.csv" "summary.csv: no such file" amplitude "$tmp/empty"
mkdir -p "$tmp/bad" && printf 'a,b,c\n1,2,3\n' >"$tmp/bad/summary.csv"
refuse "summary with the wrong header" "not a gearsweep summary" amplitude "$tmp/bad"
cp -r "$s1" "$tmp/short" && sed -i '3s/,[^,]*$//' "$tmp/short/summary.csv"
refuse "summary row with a missing field" "summary.csv:3: .* fields" amplitude "$tmp/short"
cp -r "$s1" "$tmp/nopc" && rm "$tmp/nopc/poincare.npy"
refuse "bifurcation without poincare.npy" "poincare.npy: no such file" bifurcation "$tmp/nopc"
cp -r "$s1" "$tmp/badpc" && "$py" -c "import numpy as np; np.save('$tmp/badpc/poincare.npy', np.zeros((4, 7)))"
refuse "poincare.npy with the wrong column count" "expected a 2-D array of 14 columns" bifurcation "$tmp/badpc"
printf 'not npy' >"$tmp/badpc/poincare.npy"
refuse "poincare.npy that is not .npy" "not a readable .npy" bifurcation "$tmp/badpc"
refuse "unknown coordinate" "--coord q_p: unknown" bifurcation "$s1" --coord q_p
refuse "unknown axis" "--axis torque_Nm: not a swept axis" amplitude "$s1" --axis torque_Nm
refuse "unknown observable" "--obs foo" amplitude "$s1" --obs y_p,foo
refuse "--where with a value no job has" "no job has that value" amplitude "$s1" --where speed_rpm=123
refuse "--where on a non-axis" "not a swept axis" amplitude "$s1" --where torque_Nm=10
refuse "job without a kept time series" "timeseries_4.npy: no such file.*kept: 3 up, 3 down, 10 up" time "$s1" --job 4
refuse "branch without a kept time series" "timeseries_10_down.npy: no such file" time "$s1" --job 10 --direction down
refuse "issue-3 layout: job without a kept time series" "timeseries_4.npy: no such file.*kept: 3, 20" time "$s1b" --job 4
refuse "job that does not exist" "--job 999: no such job" spectrum "$s1" --job 999
refuse "run dir without --job" "choose the job with --job" phase "$s1"
refuse "map of a 1-axis sweep" "a map needs a two-parameter sweep" map "$s1"
refuse "bad --size" "expected WIDTHxHEIGHT" bifurcation "$s1" --size 8by5
refuse "unknown format" "invalid choice" bifurcation "$s1" --format gif
refuse "unknown kind" "invalid choice" histogram "$s1"

# --- a real tiny sweep, once `gearsweep run` exists ----------------------------------------
if [ -x "$bin" ] && ! "$bin" run 2>&1 | grep -q "unknown command 'run'"; then
  spec=sweeps/smoke.ini
  if [ ! -f "$spec" ]; then
    spec="$tmp/tiny.ini"
    printf '[model]\nbearing_clearance_um = 0\ntorque_fluct = 0\n[sweep]\nspeed_rpm = 900, 1000, 1100\n[run]\ntransient_periods = 100\nrecord_periods = 20\ncontinuation = both\n[output]\nkeep_timeseries = 0\n' >"$spec"
  fi
  if "$bin" run "$spec" -o "$tmp/run" -j 2 --quiet >"$tmp/run.log" 2>&1; then
    if $plot all "$tmp/run" --out-dir "$tmp/runfig" >"$tmp/runfig.log" 2>"$tmp/runfig.err"; then
      n=0
      while read -r f; do check_png "$f" 8 5 100; n=$((n + 1)); done <"$tmp/runfig.log"
      [ "$n" -ge 2 ] && pass "plot.py all on gearsweep run $spec: $n figures" || fail "plot.py all on $spec wrote $n figures"
      grep -q '^.*bifurcation_y_p.png$' "$tmp/runfig.log" && pass "real sweep: bifurcation diagram drawn" ||
        fail "real sweep: no bifurcation diagram"
    else
      fail "plot.py all on gearsweep run $spec:"; sed 's/^/    /' "$tmp/runfig.err"
    fi
  else
    fail "gearsweep run $spec:"; sed 's/^/    /' "$tmp/run.log" | head -20
  fi
else
  echo "NOTE: $bin has no 'run' command yet: real-sweep part not exercised"
fi

echo "plot: $passes passed, $fails failed"
[ "$fails" -eq 0 ]
