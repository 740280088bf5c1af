#!/usr/bin/env bash
# tier: fast
# scripts/plot.py draws every kind of figure from real and synthetic result directories:
# each PNG has the pixel size its --size × --dpi promise and is not blank; the numbers behind
# the figures are checked against known answers (tests/plot_selftest.py); bad input gives a
# one-line message and exit 2, never a traceback; what the figures show (labels, spans,
# limits, legends) is read back from the figures themselves (tests/plot_inspect.py).  Fails
# where /usr/bin/python3 (or $GS_PLOT_PYTHON) lacks numpy or matplotlib: `make test` installs
# them (scripts/install_deps.sh).
# bifurcation --lyapunov is checked by tests/plot_lyapunov.py on a copy of the synthetic sweep.
# Data: tests/plot_synth.py (a 1-axis up/down sweep in the engine's layout and with distinct ids per branch,
# a 2-axis sweep with periods), a short `gearsweep sim`, and — once `gearsweep run` exists —
# a tiny continuation-both sweep, sweeps/smoke.ini, a [basins] grid and a random [basins] run
# grouped by `gearsweep attractors` (the basin image's cells checked against basins.npy) and a
# `gearsweep hbm` response curve.  The figure cases run in one Python
# process (tests/plot_batch.py); a few run as real processes to check the command line.
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${GEARSWEEP:-build/gearsweep}
case "$bin" in /*) ;; *) bin="$PWD/$bin" ;; esac
cd "$root" || exit 1
py=${GS_PLOT_PYTHON:-/usr/bin/python3}  # the Debian Python with python3-numpy/matplotlib
plot="$py $root/scripts/plot.py"

if ! [ -x "$py" ] || ! "$py" -c 'import numpy, matplotlib' 2>/dev/null; then
  echo "FAIL: $py has no numpy/matplotlib (scripts/install_deps.sh plot installs them)"
  exit 1
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0 passes=0
pass() { passes=$((passes + 1)); echo "PASS: $*"; }
fail() { fails=$((fails + 1)); echo "FAIL: $*"; }

# The figures are drawn by tests/plot_batch.py in one process (importing matplotlib once,
# not per figure); these helpers queue its cases, run_queue runs them.
queue="$tmp/cases"
: >"$queue"
q() { printf '%s\t' "$@" >>"$queue"; printf '\n' >>"$queue"; }
# draw NAME FILE W H DPI -- ARGS: exit 0, FILE reported, a W×H in PNG at DPI, not blank.
draw() { q draw "$@"; }
# refuse NAME REGEX -- ARGS: exit 2, stderr matches REGEX, no traceback.
refuse() { local name=$1 pat=$2; shift 2; q refuse "$name" "$pat" -- "$@"; }
# all_figs NAME W H DPI STEM,STEM,... -- ARGS: `plot.py all` skipped nothing, wrote those.
all_figs() { q all "$@"; }
run_queue() {
  local t0=$SECONDS
  "$py" tests/plot_batch.py "$queue" >"$tmp/batch.log" 2>&1
  grep -v '^batch: ' "$tmp/batch.log"
  passes=$((passes + $(grep -c '^PASS' "$tmp/batch.log")))
  fails=$((fails + $(grep -c '^FAIL' "$tmp/batch.log")))
  if ! grep -q '^batch: ' "$tmp/batch.log"; then fails=$((fails + 1)); echo "FAIL: plot_batch.py did not finish"; fi
  echo "($(grep -c . "$queue") plot.py cases in $((SECONDS - t0)) s)"
  : >"$queue"
}

# --- synthetic run directories -----------------------------------------------------------
# sweep1: the sweep engine's layout (shared job ids, direction column, 15-column poincare.npy,
# timeseries_<job>_<dir>.npy); sweep1b: the same with distinct ids per branch.
s1="$tmp/sweep1" s2="$tmp/sweep2" s1b="$tmp/sweep1b" s3="$tmp/sweep3"
"$py" tests/plot_synth.py "$s1" "$s2" "$s1b" "$s3" || { echo "FAIL: plot_synth.py"; exit 1; }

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
draw "distinct-id layout: bifurcation" "$s1b/bifurcation_y_p.png" 8 5 100 -- bifurcation "$s1b"
draw "distinct-id layout: phase job 20 (a down row)" "$s1b/phase_job20_down_y_p.png" 8 5 100 -- phase "$s1b" --job 20
draw "map period + p2p" "$s2/map_speed_rpm_bearing_clearance_um.png" 8 5 100 -- map "$s2"
draw "map with swapped axes, rms of x" "$tmp/m.png" 9 4 100 -- map "$s2" --axis bearing_clearance_um --coord x --stat rms -o "$tmp/m.png" --size 9x4
draw "bifurcation of a 2-axis sweep (one panel per clearance)" "$tmp/b2.png" 8 10 60 -- bifurcation "$s2" -o "$tmp/b2.png" --size 8x10 --dpi 60
draw "amplitude of a 2-axis sweep at one clearance" "$tmp/a2.png" 8 5 100 -- amplitude "$s2" --where bearing_clearance_um=20 -o "$tmp/a2.png"

# `all` writes every kind the directory supports.
all_figs "all, sweep 1" 8 5 100 bifurcation_y_p,bifurcation_z_p,amplitude_p2p_y_p_z_p,time_job3_up_y_p_z_p,spectrum_job3_up_y_p_z_p,phase_job3_up_y_p,time_job3_down_y_p_z_p,spectrum_job3_down_y_p_z_p,phase_job3_down_y_p,time_job10_up_y_p_z_p,spectrum_job10_up_y_p_z_p,phase_job10_up_y_p \
  -- all "$s1" --out-dir "$tmp/all1"
all_figs "all, sweep 2 at 50 dpi" 8 5 50 map_speed_rpm_bearing_clearance_um,bifurcation_y_p,bifurcation_z_p,amplitude_p2p_y_p_z_p,time_job0_y_p_z_p,spectrum_job0_y_p_z_p,phase_job0_y_p \
  -- all "$s2" --out-dir "$tmp/all2" --dpi 50
all_figs "all, distinct-id layout" 8 5 100 bifurcation_y_p,amplitude_p2p_y_p_z_p,time_job3_up_y_p_z_p,phase_job20_down_y_p \
  -- all "$s1b" --out-dir "$tmp/all1b"

# Vector formats.
q vector "--format svg" svg "$tmp/vec/bifurcation_y_p.svg" -- bifurcation "$s1" --format svg --out-dir "$tmp/vec"
q vector "--format pdf" pdf "$tmp/vec/map_speed_rpm_bearing_clearance_um.pdf" -- map "$s2" --format pdf --out-dir "$tmp/vec"
q vector "-o x.svg means SVG" svg "$tmp/vec/x.svg" -- phase "$s1" --job 10 -o "$tmp/vec/x.svg"
refuse "-o name and --format disagree" "the name says svg, --format says pdf" amplitude "$s1" -o "$tmp/y.svg" --format pdf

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
  draw "sim time history, 2 ms of the window" "$tmp/sim_t.png" 8 5 100 -- time "$sim" --t-range 0.16:0.162 -o "$tmp/sim_t.png"
  draw "sim phase portrait, 10 ms of the window" "$tmp/sim_p.png" 8 5 100 -- phase "$sim" --t-range 0.16:0.17 -o "$tmp/sim_p.png"
  refuse "--t-range outside the window" "--t-range 5:6: holds 0 samples" time "$sim" --t-range 5:6
  refuse "--t-range reversed" "T0 must be below T1" phase "$sim" --t-range 0.17:0.16
  draw "sim phase portrait of x, shaft strobe" "$tmp/sim_ph.png" 4 4 100 -- phase "$sim" --coord x --strobe shaft -o "$tmp/sim_ph.png" --size 4x4
  # the phase portrait's points are the job's stroboscope: the shaft period at τ ≠ 0 (this
  # sim's default), the mesh period where the manifest says τ = 0
  cp -r "$sim" "$tmp/sim_tau0"
  "$py" -c "import json,sys; p=sys.argv[1]; m=json.load(open(p)); m['parameters']['model']['torque_fluct']=0; json.dump(m,open(p,'w'))" "$tmp/sim_tau0/manifest.json"
  if "$py" - "$sim" "$tmp/sim_tau0" "$tmp/sim_strobe.png" <<'EOF' >"$tmp/strobe.log" 2>&1; then
import sys
sys.path.insert(0, "scripts")
import plot
legends = []
plot.Out.inspect = lambda fig, path: legends.append(" ".join(t.get_text() for t in fig.axes[0].get_legend().get_texts()))
for d, want in ((sys.argv[1], "every shaft period"), (sys.argv[2], "every mesh period")):
    assert plot.main(["phase", d, "-o", sys.argv[3]]) == 0
    assert want in legends[-1], (d, legends[-1])
print(" / ".join(legends))
EOF
    pass "sim phase portrait: the job's stroboscope ($(tail -1 "$tmp/strobe.log"))"
  else fail "sim phase portrait's stroboscope:"; sed 's/^/    /' "$tmp/strobe.log"; fi
  all_figs "all, sim directory" 6.4 4.8 50 time_y_p_z_p,spectrum_y_p_z_p,phase_y_p -- all "$sim" --out-dir "$tmp/simall" --size 6.4x4.8 --dpi 50
  # The numbers behind the figures.
  if "$py" tests/plot_selftest.py "$sim" "$s1" "$s2" "$s1b" >"$tmp/self.log" 2>&1; then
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
cp -r "$s1" "$tmp/notnpy" && printf 'not npy' >"$tmp/notnpy/poincare.npy"
refuse "poincare.npy that is not .npy" "not a readable .npy" bifurcation "$tmp/notnpy"
refuse "unknown coordinate" "--coord q_p: unknown" bifurcation "$s1" --coord q_p
refuse "unknown axis" "--axis torque_Nm: not a swept axis" amplitude "$s1" --axis torque_Nm
refuse "unknown observable" "--obs foo" amplitude "$s1" --obs y_p,foo
refuse "--where with a value no job has" "no job has that value" amplitude "$s1" --where speed_rpm=123
refuse "--where on a non-axis" "not a swept axis" amplitude "$s1" --where torque_Nm=10
refuse "job without a kept time series" "timeseries_4.npy: no such file.*kept: 3 up, 3 down, 10 up" time "$s1" --job 4
refuse "branch without a kept time series" "timeseries_10_down.npy: no such file" time "$s1" --job 10 --direction down
refuse "distinct-id layout: job without a kept time series" "timeseries_4.npy: no such file.*kept: 3, 20" time "$s1b" --job 4
refuse "job that does not exist" "--job 999: no such job" spectrum "$s1" --job 999
refuse "run dir without --job" "choose the job with --job" phase "$s1"
refuse "map of a 1-axis sweep" "a map needs a two-parameter sweep" map "$s1"
refuse "bad --size" "expected WIDTHxHEIGHT" bifurcation "$s1" --size 8by5
refuse "unknown format" "invalid choice" bifurcation "$s1" --format gif
refuse "unknown kind" "invalid choice" histogram "$s1"
run_queue

# bifurcation --lyapunov: the λ₁ panel and the dynamics shading, read back from the figure
if "$py" tests/plot_lyapunov.py "$tmp" "$s1" >"$tmp/lyap.log" 2>&1; then
  pass "plot_lyapunov.py ($(grep -c '^PASS' "$tmp/lyap.log") checks)"
else fail "plot_lyapunov.py:"; sed 's/^/    /' "$tmp/lyap.log"; fi

# The command line itself (the cases above ran in-process): a real process's output and
# exit status, and the message for a Python that lacks numpy.
if out=$($plot amplitude "$s1" -o "$tmp/cli.png" 2>&1) && [ "$out" = "$tmp/cli.png" ] &&
   r=$("$py" tests/plot_check.py png "$tmp/cli.png" 8 5 100); then pass "command line: $r"
else fail "command line: plot.py amplitude: $out"; fi
$plot map "$s1" >/dev/null 2>"$tmp/err"; rc=$?
if [ $rc -eq 2 ] && ! grep -q Traceback "$tmp/err" && [ "$(wc -l <"$tmp/err")" -eq 1 ]; then
  pass "command line: exit 2 with one line: $(cat "$tmp/err")"
else fail "command line: map of a 1-axis sweep: exit $rc"; sed 's/^/    /' "$tmp/err"; fi
# A Python without numpy: the same interpreter with a numpy package first on its path that
# fails to import, as a missing one does.
mkdir -p "$tmp/nonumpy/numpy"
echo 'raise ImportError("No module named numpy")' >"$tmp/nonumpy/numpy/__init__.py"
PYTHONPATH="$tmp/nonumpy" $plot amplitude "$s1" >/dev/null 2>"$tmp/err"; rc=$?
if [ $rc -eq 3 ] && grep -q "numpy is not installed" "$tmp/err" && ! grep -q Traceback "$tmp/err"; then
  pass "without numpy: exit 3: $(cat "$tmp/err")"
else fail "without numpy: exit $rc"; sed 's/^/    /' "$tmp/err"; fi

# --- real sweeps (gearsweep run) -----------------------------------------------------------
# run_and_plot NAME SPEC FIGURE... — gearsweep run SPEC, then plot.py all; every figure it
# reports is checked, and each named FIGURE (a file stem) must be among them.
run_and_plot() {
  local name=$1 spec=$2
  shift 2
  local dir="$tmp/run_$name"
  if ! "$bin" run "$spec" -o "$dir" -j 1 --quiet >"$dir.log" 2>&1; then
    fail "gearsweep run $spec:"; sed 's/^/    /' "$dir.log" | head -20; return
  fi
  local stems
  stems=$(IFS=,; echo "$*")
  all_figs "all, gearsweep run $spec" 8 5 100 "$stems" -- all "$dir" --out-dir "$dir/fig"
}
if [ ! -x "$bin" ]; then
  fail "$bin: not built: real sweeps and harmonic balance not plotted"
else
  # A tiny continuation sweep both ways (periodic: b_b = 0, τ = 0), time series of job 0.
  printf '%s\n' '[model]' 'bearing_clearance_um = 0' 'torque_fluct = 0' '[sweep]' 'speed_rpm = 900, 1000, 1100' \
    '[run]' 'transient_periods = 100' 'record_periods = 20' 'continuation = both' '[output]' 'keep_timeseries = 0' \
    >"$tmp/tiny_both.ini"
  run_and_plot both "$tmp/tiny_both.ini" bifurcation_y_p bifurcation_z_p amplitude_p2p_y_p_z_p \
    time_job0_up_y_p_z_p spectrum_job0_down_y_p_z_p phase_job0_up_y_p
  # The CI smoke sweep: two axes, so the period map is drawn from the engine's own periods;
  # job 3's time history is kept over 8 shaft periods (360 mesh periods).
  run_and_plot smoke sweeps/smoke.ini bifurcation_y_p amplitude_p2p_y_p_z_p map_speed_rpm_bearing_clearance_um \
    time_job3_y_p_z_p phase_job3_y_p
  # [basins]: a 3 × 3 grid of starts in y_p and x at two speeds, and 4 random starts, grouped
  # by `gearsweep attractors`: the basin image of each speed and the stacked fractions.
  bas="$tmp/run_basins" basr="$tmp/run_basins_r"
  printf '%s\n' '[model]' 'torque_fluct = 0' '[run]' 'transient_periods = 60' 'record_periods = 10' '[sweep]' \
    'speed_rpm = 800, 900' '[basins]' 'y_p = -30, 20' 'x = 0, 80' 'grid = 3, 3' >"$tmp/tiny_basins.ini"
  sed 's/grid = 3, 3/random = 4/' "$tmp/tiny_basins.ini" >"$tmp/tiny_basins_r.ini"
  if "$bin" run "$tmp/tiny_basins.ini" -o "$bas" -j 1 --quiet >"$tmp/bas.log" 2>&1 &&
     "$bin" attractors "$bas" >>"$tmp/bas.log" 2>&1 && "$bin" run "$tmp/tiny_basins_r.ini" -o "$basr" -j 1 --quiet \
     >>"$tmp/bas.log" 2>&1 && "$bin" attractors "$basr" >>"$tmp/bas.log" 2>&1; then
    draw "basins: a grid at two speeds" "$bas/basins_y_p_x.png" 8 5 100 -- basins "$bas"
    draw "basins: one speed, 6x6" "$tmp/bas1.png" 6 6 100 -- basins "$bas" --where speed_rpm=900 -o "$tmp/bas1.png" --size 6x6
    draw "fractions of a grid run" "$bas/fractions_speed_rpm.png" 8 5 100 -- fractions "$bas"
    draw "fractions of a random run" "$basr/fractions_speed_rpm.png" 8 5 100 -- fractions "$basr"
    refuse "basins of random starts" "needs starts on a grid of two coordinates" basins "$basr"
    # what the basin image shows is basins.npy: each cell's colour is its start's attractor
    if "$py" - "$bas" "$tmp/bas_check.png" <<'EOF' >"$tmp/bas_check.log" 2>&1; then
import csv, os, sys
import numpy as np
sys.path.insert(0, "scripts")
import plot
d, png = sys.argv[1], sys.argv[2]
shown = []
plot.Out.inspect = lambda fig, path: shown.extend(
    np.ma.filled(ax.collections[0].get_array().astype(float), np.nan) for ax in fig.axes if ax.collections)
assert plot.main(["basins", d, "-o", png]) == 0
b = np.load(os.path.join(d, "basins.npy"))
rows = list(csv.DictReader(open(os.path.join(d, "summary.csv"))))
att = [int(r["attractor"]) for r in csv.DictReader(open(os.path.join(d, "attractors.csv")))]
ids = sorted(set(att) | set(b[:, 3].astype(int).tolist()) - {-2})
assert len(shown) == 2, len(shown)
for p, img in enumerate(shown):
    sel = b[:, 1] == p
    y = np.array([float(r["start_y_p_um"]) for r in rows])[sel]
    x = np.array([float(r["start_x_um"]) for r in rows])[sel]
    order = np.lexsort((y, x))          # the image is row (x) by column (y_p)
    want = np.array([ids.index(int(a)) for a in b[sel, 3]])[order]
    assert np.array_equal(np.ravel(img), want), (p, img, want)
print("basin image = basins.npy at %d points" % len(shown))
EOF
      pass "basins: the image's cells are basins.npy's attractors ($(tail -1 "$tmp/bas_check.log"))"
    else fail "basins image check:"; sed 's/^/    /' "$tmp/bas_check.log"; fi
    refuse "fractions before gearsweep attractors" "gearsweep attractors" fractions "$tmp/run_smoke"
  else
    fail "gearsweep run/attractors of a [basins] spec:"; sed 's/^/    /' "$tmp/bas.log" | head -20
  fi
  # Harmonic balance: a response curve with period doublings (b_b = 0, τ = 0).
  hbm="$tmp/hbm"
  if "$bin" hbm --set torque_fluct=0 --set bearing_clearance_um=0 --set harmonics=8 --set from=400 --set to=4000 \
       -o "$hbm" >"$tmp/hbm.log" 2>&1; then
    all_figs "all, gearsweep hbm" 8 5 100 frf_p2p_y_p_z_p -- all "$hbm" --out-dir "$hbm/fig"
    draw "frf, δ_y harmonics, 6x4" "$tmp/frf_h.png" 6 4 100 -- frf "$hbm" --obs delta_y_h1_um,delta_y_h2_um -o "$tmp/frf_h.png" --size 6x4
    refuse "frf: unknown column" "has no column 'foo'" frf "$hbm" --obs foo
    refuse "bifurcation of an hbm directory" "a .gearsweep hbm. directory" bifurcation "$hbm"
    refuse "frf of a run directory" "frf.csv: no such file" frf "$s1"
  else
    fail "gearsweep hbm:"; sed 's/^/    /' "$tmp/hbm.log"
  fi
  run_queue
  # What the figures show, read back from them.
  if [ -d "$tmp/run_smoke" ] && [ -f "$hbm/frf.csv" ]; then
    if "$py" tests/plot_inspect.py "$tmp/inspect" "$s1" "$s2" "$tmp/run_smoke" "$hbm" "$s3" >"$tmp/inspect.log" 2>&1; then
      pass "plot_inspect.py ($(grep -c '^PASS' "$tmp/inspect.log") checks)"
    else fail "plot_inspect.py:"; sed 's/^/    /' "$tmp/inspect.log"; fi
  else
    fail "plot_inspect.py not run: the smoke sweep or the hbm curve is missing"
  fi
  # `make plot` uses the Python it finds importing numpy and matplotlib, however they were
  # installed: with dpkg reporting nothing installed (a pip install, say), apt-get is not run.
  stubs="$tmp/stubs"
  mkdir -p "$stubs"
  for c in apt-get sudo dpkg-query; do
    printf '#!/bin/sh\necho "%s $*" >>"%s/called"\nexit 1\n' "$c" "$stubs" >"$stubs/$c"
    chmod +x "$stubs/$c"
  done
  if PATH="$stubs:$PATH" make -s -C "$root" plot RUN="$tmp/run_smoke" PLOT_KIND=amplitude \
       PLOT_ARGS="-o $tmp/make_plot.png" >"$tmp/make_plot.log" 2>&1 && [ -s "$tmp/make_plot.png" ] &&
     [ ! -e "$stubs/called" ]; then
    pass "make plot with numpy and matplotlib importable: no dpkg-query, no apt-get, figure written"
  else
    fail "make plot: $(cat "$stubs/called" 2>/dev/null | tr '\n' ';') $(tail -3 "$tmp/make_plot.log")"
  fi
fi

echo "plot: $passes passed, $fails failed"
[ "$fails" -eq 0 ]
