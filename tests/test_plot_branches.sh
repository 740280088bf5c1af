#!/usr/bin/env bash
# tier: fast
# scripts/plot.py bifurcation RUNDIR --branches SHOOTDIR, the branch overlay (results/shoot/
# README.md), read from the figure plot.py laid out (plot.Out.inspect).  At b_b = 0, τ = 0
# over 880–935 r/min the period-1 orbit grazes the back flank near 893.2 r/min, loses its
# stability at a doubling near 893.3 and regains it at one near 927.1 (a few CPU-s):
#  - the branch is solid where branch.csv says stable and dashed where not: the dashed
#    lines span the unstable points' speeds;
#  - every located bifurcation is marked, and labelled with its kind and parameter as in
#    bifurcations.csv;
#  - a kind with more than 12 points is marked without labels (here 13 grazings written
#    into a copy of the run), the other kinds keep theirs;
#  - --branches of a two-parameter run, or of a run in another parameter, is refused.
source "$(dirname "$0")/shoot_common.inc"
"$bin" shoot "${base[@]}" --set speed_rpm=880 --set from=880 --set to=935 --set step=2 -o "$tmp/shoot" \
  >"$tmp/shoot.out" 2>&1 || fail "the shoot run: $(tail -n 3 "$tmp/shoot.out")"
shot_spec "$tmp/run.ini" $'t_end = 0.5\nrecord_periods = 8\nlyapunov = 0' 'speed_rpm = 880:935:5'
"$bin" run "$tmp/run.ini" -o "$tmp/run" --quiet >/dev/null 2>&1 || fail "the brute-force run did not run"
# a copy whose bifurcations.csv holds 13 grazings: the first one's row, its speed moved
cp -r "$tmp/shoot" "$tmp/many"
"$py" - "$tmp/many/bifurcations.csv" <<'PY'
import csv, sys
p = sys.argv[1]
rows = list(csv.DictReader(open(p)))
g = next(r for r in rows if r["kind"] == "graze")
extra = []
for i in range(13 - sum(r["kind"] == "graze" for r in rows)):
    r = dict(g)
    r["speed_rpm"] = "%.7f" % (float(g["speed_rpm"]) + 0.5 * (i + 1))
    extra.append(r)
with open(p, "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
    w.writeheader()
    w.writerows(rows + extra)
PY

"$py" - "$tmp" <<'PY' || fails=$((fails + 1))
import contextlib, csv, importlib.util, io, sys
tmp = sys.argv[1]
spec = importlib.util.spec_from_file_location("plot", "scripts/plot.py")
plot = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot)
bad = 0
def check(ok, what):
    global bad
    print(("PASS: " if ok else "FAIL: ") + what)
    bad += not ok
def draw(shoot, name):
    figs = []
    plot.Out.inspect = lambda fig, path: figs.append(fig)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            rc = plot.main(["bifurcation", tmp + "/run", "--branches", shoot, "-o", "%s/%s.png" % (tmp, name)])
        except SystemExit as e:
            rc = e.code
    return rc, figs, err.getvalue()
rc, figs, _ = draw(tmp + "/shoot", "one")
check(rc == 0 and len(figs) == 1, "the overlay is drawn (exit %s)" % rc)
ax = figs[0].axes[0] if figs else None
lines = ax.get_lines() if ax else []
pts = list(csv.DictReader(open(tmp + "/shoot/branch.csv")))
unstable = [float(r["speed_rpm"]) for r in pts if r["stable"] == "0"]
dashed = [l for l in lines if l.get_gid() == "branch-unstable"]
solid = [l for l in lines if l.get_gid() == "branch-stable"]
check(all(l.get_linestyle() == "--" for l in dashed) and all(l.get_linestyle() == "-" for l in solid) and solid,
      "stable stretches solid (%d lines), unstable dashed (%d)" % (len(solid), len(dashed)))
if unstable and dashed:
    lo = min(min(l.get_xdata()) for l in dashed)
    hi = max(max(l.get_xdata()) for l in dashed)
    # each dashed run is drawn on to the next point, so it reaches the first stable one after it
    speeds = [float(r["speed_rpm"]) for r in pts]
    last = max(i for i, r in enumerate(pts) if r["stable"] == "0")
    end = speeds[min(last + 1, len(pts) - 1)]
    check(abs(lo - min(unstable)) < 1e-6 and abs(hi - end) < 1e-6,
          "the dashed lines span the unstable points: %.4f–%.4f r/min, the unstable points %.4f–%.4f and the "
          "next one %.4f" % (lo, hi, min(unstable), max(unstable), end))
else:
    check(False, "branch.csv has %d unstable points, the figure %d dashed lines" % (len(unstable), len(dashed)))
bifs = [r for r in csv.DictReader(open(tmp + "/shoot/bifurcations.csv")) if r["speed_rpm"]]
short = {"fold": "F", "pd": "PD", "ns": "NS", "graze": "G", "bp": "BP"}
want = sorted("%s %.6g" % (short[r["kind"]], float(r["speed_rpm"])) for r in bifs)
texts = sorted(t.get_text() for t in ax.texts if t.get_gid() == "branch-bifurcation") if ax else []
markers = [l for l in lines if l.get_gid() == "branch-marker"]
check(len(markers) == len(bifs) and texts == want and any(t.startswith("PD") for t in texts),
      "every bifurcation marked and labelled: %s (bifurcations.csv: %s)" % (texts, want))
rc, figs, _ = draw(tmp + "/many", "many")
ax = figs[0].axes[0] if figs else None
texts = [t.get_text() for t in ax.texts if t.get_gid() == "branch-bifurcation"] if ax else []
markers = [l for l in ax.get_lines() if l.get_gid() == "branch-marker"] if ax else []
n_pd = sum(r["kind"] == "pd" for r in bifs)
check(rc == 0 and len(markers) == 13 + n_pd and not any(t.startswith("G ") for t in texts)
      and sum(t.startswith("PD ") for t in texts) == n_pd,
      "13 grazings: all marked, none labelled, the %d doublings still labelled (%d markers, labels %s)"
      % (n_pd, len(markers), texts))
sys.exit(1 if bad else 0)
PY

# refusals: a two-parameter run, and a run in another parameter
"$bin" shoot "${base[@]}" --set speed_rpm=920 --set from=920 --set to=930 --set step=5 --set curve_param=backlash_um \
  --set curve_from=20 --set curve_to=22 --set curve_step=2 --set curve_refine=0 -o "$tmp/curves" >/dev/null 2>&1 ||
  fail "the two-parameter run"
"$py" scripts/plot.py bifurcation "$tmp/run" --branches "$tmp/curves" -o "$tmp/no.png" >"$tmp/out" 2>&1
rc=$?
[ $rc -eq 2 ] && grep -q "two-parameter run" "$tmp/out" && echo "PASS: --branches of a two-parameter run: exit 2" ||
  fail "--branches of a two-parameter run: exit $rc, $(cat "$tmp/out")"
"$bin" shoot "${base[@]}" --set param=backlash_um --set backlash_um=10 --set speed_rpm=900 --set from=9 --set to=11 \
  -o "$tmp/inb" >/dev/null 2>&1 || fail "the run in backlash_um"
"$py" scripts/plot.py bifurcation "$tmp/run" --branches "$tmp/inb" -o "$tmp/no.png" >"$tmp/out" 2>&1
rc=$?
[ $rc -eq 2 ] && grep -q "its branches are in backlash_um" "$tmp/out" &&
  echo "PASS: --branches of a run in another parameter: exit 2" ||
  fail "--branches of a run in another parameter: exit $rc, $(cat "$tmp/out")"
[ "$fails" -eq 0 ]
