#!/usr/bin/env bash
# tier: fast, threads=2
# `gearsweep shoot` with curve_param: bifurcation curves in two parameters (bifcurves.h,
# results/shoot/README.md "Two parameters"), at b_b = 0, τ = 0 over speed 920–960 r/min ×
# backlash 2b = 20–24 μm, where the period-1 orbit's two period doublings (about 927 and
# 950 r/min at 20 μm) move towards each other and meet between 22.5 and 23 μm (a few CPU-s):
#  - the doublings of all slices are joined into one curve that turns: both ends on the
#    first slice, the backlash rising to a vertex and falling again, the speed rising
#    throughout; the vertex lies between the last slice with doublings and the first
#    without, and the turn was refined by curve_refine bisections there (slices.csv);
#  - a curve's point on a slice is that slice's continuation's own located bifurcation: the
#    slice at 20 μm gives the same doublings as a plain `shoot` at backlash_um = 20;
#  - the grazing of the back flank is one open curve with one point per slice, in order;
#  - -j 1 and -j 2 write the same files (the slices run in parallel);
#  - scripts/plot.py curves draws them over a sweep's dynamics map, a line per curve and per
#    slice a line over the speeds its continuation covered, and refuses a map without the
#    curves' axes and a shoot directory without curves.
source "$(dirname "$0")/shoot_common.inc"
range=("${base[@]}" --set speed_rpm=920 --set from=920 --set to=960 --set step=2)
curves=("${range[@]}" --set curve_param=backlash_um --set curve_from=20 --set curve_to=24 --set curve_step=2
  --set curve_refine=2)

for j in 1 2; do
  if "$bin" shoot "${curves[@]}" -j $j -o "$tmp/c$j" >"$tmp/c$j.out" 2>&1; then
    pass "the curves with -j $j: exit 0 ($(grep -c '^  curve ' "$tmp/c$j.out") curves)"
  else
    fail "the curves with -j $j: exit $? ($(tail -n 3 "$tmp/c$j.out"))"
  fi
done
same=1
for f in bifurcation_curves.csv slices.csv branch.csv bifurcations.csv branches.csv states.npy; do
  cmp -s "$tmp/c1/$f" "$tmp/c2/$f" || { same=0; fail "-j 1 and -j 2 write different $f"; }
done
[ $same = 1 ] && pass "-j 1 and -j 2 write the same bifurcation_curves.csv, slices.csv, branch.csv, bifurcations.csv, branches.csv, states.npy"

"$bin" shoot "${range[@]}" --set backlash_um=20 -o "$tmp/plain20" >/dev/null 2>&1 ||
  fail "the plain continuation at backlash_um = 20 failed"

"$py" - "$tmp/c1" "$tmp/plain20" <<'PY' || fails=$((fails + 1))
import csv, sys
d, plain = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open(d + "/bifurcation_curves.csv")))
slices = list(csv.DictReader(open(d + "/slices.csv")))
bifs = list(csv.DictReader(open(d + "/bifurcations.csv")))
bad = 0
def check(ok, what):
    global bad
    print(("PASS: " if ok else "FAIL: ") + what)
    bad += not ok
curves = {}
for r in rows:
    curves.setdefault(int(r["curve"]), []).append(r)
# the doublings of each slice, from the slices' own bifurcations.csv rows
value = {int(s["slice"]): float(s["backlash_um"]) for s in slices}
pd_at = {}
for b in bifs:
    if b["kind"] == "pd":
        pd_at.setdefault(value[int(b["slice"])], []).append(float(b["speed_rpm"]))
with_pd = sorted(v for v in value.values() if len(pd_at.get(v, [])) == 2)
without = sorted(v for v in value.values() if not pd_at.get(v))
check(len(with_pd) >= 2 and len(without) >= 1 and max(with_pd) < min(without),
      "two doublings on the slices %s, none on %s" % (with_pd, without))
pds = [c for c in curves.values() if c[0]["kind"] == "pd"]
check(len(pds) == 1, "the doublings form one curve (%d pd curves)" % len(pds))
if pds:
    c = pds[0]
    b2 = [float(r["backlash_um"]) for r in c]
    b1 = [float(r["speed_rpm"]) for r in c]
    top = b2.index(max(b2))
    check(b2[0] == b2[-1] == min(value.values()), "both ends on the first slice (backlash %g and %g)" % (b2[0], b2[-1]))
    check(all(x < y for x, y in zip(b2[:top], b2[1:top + 1])) and all(x > y for x, y in zip(b2[top:], b2[top + 1:])),
          "the backlash rises to the turn at %.4g and falls again" % b2[top])
    check(all(x < y for x, y in zip(b1, b1[1:])), "the speed rises along the curve, %.3f to %.3f r/min" % (b1[0], b1[-1]))
    vertex = [r for r in c if r["slice"] == "-1"]
    check(len(vertex) == 1 and max(with_pd) < float(vertex[0]["backlash_um"]) < min(without),
          "the turn's vertex lies between %g and %g μm: %s" % (max(with_pd), min(without),
                                                              [r["backlash_um"] for r in vertex]))
    # every other point is a located doubling of its own slice
    on = all(float(r["speed_rpm"]) in pd_at.get(value[int(r["slice"])], []) for r in c if r["slice"] != "-1")
    check(on, "every point off the vertex is its slice's located doubling")
refined = [s for s in slices if int(s["refinement"]) > 0]
check(len(refined) == 2 and all(max(with_pd) - 1e-9 <= float(s["backlash_um"]) <= min(without) + 1e-9 for s in refined)
      and sorted(int(s["refinement"]) for s in refined) == [1, 2],
      "curve_refine = 2: two bisections of the turn (slices %s)" % [s["backlash_um"] for s in refined])
check(all(s["status"] == "ok" for s in slices), "every slice ok")
grazes = [c for c in curves.values() if c[0]["kind"] == "graze"]
g = grazes[0] if len(grazes) == 1 else []
gb = [float(r["backlash_um"]) for r in g]
check(len(grazes) == 1 and g[0]["closed"] == "0" and gb == sorted(value.values()),
      "the back flank's grazing: one open curve, one point per slice in order (%s)" % gb)
# the slice at 20 μm against a plain continuation there
plain_pd = sorted(float(b["speed_rpm"]) for b in csv.DictReader(open(plain + "/bifurcations.csv")) if b["kind"] == "pd")
check(plain_pd == sorted(pd_at.get(20.0, [])), "the slice at 20 μm: doublings %s, a plain shoot there %s"
      % (sorted(pd_at.get(20.0, [])), plain_pd))
sys.exit(1 if bad else 0)
PY

# the chart over a small map of the same plane
shot_spec "$tmp/map.ini" $'t_end = 0.5\nrecord_periods = 8\nlyapunov = 1' $'speed_rpm = 920:960:40\nbacklash_um = 20:24:4'
"$bin" run "$tmp/map.ini" -o "$tmp/map" --quiet >/dev/null 2>&1 || fail "the map's sweep did not run"
if "$py" scripts/plot.py curves "$tmp/c1" --map "$tmp/map" -o "$tmp/curves.png" >"$tmp/plot.out" 2>&1 &&
   [ "$(head -c 4 "$tmp/curves.png" | od -An -c | tr -d ' ')" = "211PNG" ]; then
  pass "plot.py curves --map: a PNG"
else
  fail "plot.py curves --map: $(cat "$tmp/plot.out")"
fi
# what the figure holds: a line per curve through its points, and per slice a line over the
# speeds its branch covered (read from the figure plot.py laid out)
"$py" - "$tmp/c1" "$tmp/map" "$tmp/inspect.png" <<'PY' || fails=$((fails + 1))
import csv, importlib.util, sys
d, m, png = sys.argv[1:4]
spec = importlib.util.spec_from_file_location("plot", "scripts/plot.py")
plot = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot)
figs = []
plot.Out.inspect = lambda fig, path: figs.append(fig)
rc = plot.main(["curves", d, "--map", m, "-o", png])
lines = [l for f in figs for a in f.axes for l in a.get_lines()]
drawn = sorted((min(l.get_xdata()), max(l.get_xdata()), l.get_ydata()[0]) for l in lines if l.get_gid() == "slice-coverage")
span = {}
for r in csv.DictReader(open(d + "/branch.csv")):
    v, s = float(r["backlash_um"]), float(r["speed_rpm"])
    lo, hi = span.get(v, (s, s))
    span[v] = (min(lo, s), max(hi, s))
want = sorted((lo, hi, v) for v, (lo, hi) in span.items())
rows = list(csv.DictReader(open(d + "/bifurcation_curves.csv")))
n_curves = len(set(r["curve"] for r in rows))
n_drawn = sum(l.get_gid() == "curve" for l in lines)
ok = rc == 0 and drawn == want and n_drawn == n_curves
print(("PASS" if ok else "FAIL") + ": the chart: %d curve lines for %d curves; slice lines %s, the slices' ranges %s"
      % (n_drawn, n_curves, [(round(a, 2), round(b, 2), v) for a, b, v in drawn], [(round(a, 2), round(b, 2), v) for a, b, v in want]))
sys.exit(0 if ok else 1)
PY
# the same sweep over speed alone
sed -e '/^backlash_um/d' "$tmp/map.ini" >"$tmp/map1.ini"
"$bin" run "$tmp/map1.ini" -o "$tmp/map1" --quiet >/dev/null 2>&1 || fail "the one-axis sweep did not run"
"$py" scripts/plot.py curves "$tmp/c1" --map "$tmp/map1" -o "$tmp/no.png" >"$tmp/plot.out" 2>&1
rc=$?
if [ $rc -ne 0 ] && grep -q "no axis backlash_um" "$tmp/plot.out" && [ ! -e "$tmp/no.png" ]; then
  pass "plot.py curves with a map without the backlash axis: exit $rc, '$(head -c 120 "$tmp/plot.out")'"
else
  fail "plot.py curves with a map without the backlash axis: exit $rc, $(cat "$tmp/plot.out")"
fi
"$py" scripts/plot.py curves "$tmp/plain20" -o "$tmp/no.png" >"$tmp/plot.out" 2>&1
rc=$?
if [ $rc -ne 0 ] && grep -q "no bifurcation_curves.csv" "$tmp/plot.out"; then
  pass "plot.py curves on a shoot run without curve_param: exit $rc"
else
  fail "plot.py curves on a shoot run without curve_param: exit $rc, $(cat "$tmp/plot.out")"
fi
[ "$fails" -eq 0 ]
