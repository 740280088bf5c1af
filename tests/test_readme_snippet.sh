#!/usr/bin/env bash
# tier: fast, threads=2
# test_readme_snippet.sh — the Python snippet of sweeps/README.md that draws a bifurcation diagram from a
# run directory, run as written on a plain grid sweep and on a continuation = both sweep:
# the speed it puts under every Poincaré point must be that point's job's speed as
# `gearsweep expand` lists it (not the speed of the summary row with the job's number).
. "$(dirname "$0")/sweep_common.inc"
have_numpy || fail "$NUMPY cannot import numpy (make test installs python3-numpy)"
"$NUMPY" -c 'import matplotlib' 2>/dev/null || fail "$NUMPY cannot import matplotlib (make test installs it)"
sed -n '/^In Python (numpy + matplotlib):/,/^```$/p' sweeps/README.md | sed -n '/^```python$/,/^```$/p' | sed '1d;$d' > "$T/snippet.py"
grep -q "out/smoke/summary.csv" "$T/snippet.py" || fail "sweeps/README.md's snippet not found (or it reads no out/smoke/summary.csv)"
tiny_spec "$T/plain.ini"
tiny_spec "$T/both.ini" "continuation = both"
for shape in plain both; do
  "$G" run "$T/$shape.ini" -o "$T/out_$shape" -j 2 --quiet 2>/dev/null || fail "run $shape"
  "$G" expand "$T/$shape.ini" > "$T/jobs_$shape.csv" 2>/dev/null || fail "expand $shape"
  sed "s#out/smoke#$T/out_$shape#g" "$T/snippet.py" > "$T/snippet_$shape.py"
  MPLBACKEND=Agg "$NUMPY" - "$T/snippet_$shape.py" "$T/jobs_$shape.csv" "$T/out_$shape/poincare.npy" <<'PY' || fail "snippet on the $shape sweep"
import csv, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
drawn = []
def capture(*args, **kw):
    # plot(x1, y1, fmt1, x2, y2, fmt2, ...): keep every (x, y) pair
    a = [v for v in args if not isinstance(v, str)]
    drawn.extend(zip(a[0::2], a[1::2]))
plt.plot = capture
exec(open(sys.argv[1]).read(), {"__name__": "__main__"})
speed = {int(r["job"]): float(r["speed_rpm"]) for r in csv.DictReader(open(sys.argv[2]))}
p = np.load(sys.argv[3])
want = sorted((speed[int(r[0])], r[13] * 1e6) for r in p)
got = sorted((float(x), float(y)) for xs, ys in drawn for x, y in zip(xs, ys))
if got != want:
    bad = next(i for i, (a, b) in enumerate(zip(got, want)) if a != b) if len(got) == len(want) else -1
    sys.exit("snippet draws %d points, expected %d; first difference at %d" % (len(got), len(want), bad))
print("ok: %d Poincaré points under their job's speed (%d columns)" % (len(got), p.shape[1]))
PY
done
echo "PASS: sweeps/README.md's snippet draws every point at its job's speed, plain and continuation = both"
