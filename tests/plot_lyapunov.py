#!/usr/bin/python3
"""plot_lyapunov.py TMP SWEEP1_DIR — `plot.py bifurcation --lyapunov`, read from the figure.

SWEEP1_DIR is plot_synth.py's up/down sweep; a copy in TMP gains the columns lyap_1,
lyap_1_err and dynamics (before message, as gearsweep writes them), with values computed
from each row's position so that every verdict occurs on both branches.  Checks:
- two panels (diagram, λ₁) sharing the x limits;
- the λ₁ panel holds one error-bar series per branch, whose points are exactly the
  successful rows' (speed, lyap_1) and whose bars are lyap_1_err;
- the shaded background spans: one per row that is not periodic, on both panels, each with
  its row's verdict, in the branch's half (up above, down below), covering the row's speed;
- without the columns: exit 2 with a message naming --lyapunov, no traceback.
Prints PASS/FAIL lines; exit 1 if any check failed.
"""
import contextlib
import csv
import importlib.util
import io
import os
import shutil
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("plot", os.path.join(HERE, "..", "scripts", "plot.py"))
plot = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot)

failed = 0
VERDICTS = ("periodic", "quasiperiodic", "chaotic", "undetermined")


def check(ok, msg):
    global failed
    print("%s: %s" % ("PASS" if ok else "FAIL", msg))
    failed += 0 if ok else 1


captured = []
plot.Out.inspect = lambda fig, path: captured.append(fig)


def draw(argv):
    del captured[:]
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            rc = plot.main(argv)
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else 1
    return rc, err.getvalue(), list(captured)


def with_columns(src, dst):
    shutil.copytree(src, dst)
    path = os.path.join(dst, "summary.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    header = list(rows[0].keys())
    at = header.index("message")
    header[at:at] = ["lyap_1", "lyap_1_err", "dynamics"]
    for i, r in enumerate(rows):
        r["dynamics"] = VERDICTS[i % 4]
        r["lyap_1"] = "%.6g" % (100.0 * ((i % 4) - 1.5) + i)
        r["lyap_1_err"] = "%.6g" % (1.0 + 0.5 * i)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=header)
        w.writeheader()
        w.writerows(rows)
    return rows


def main(tmp, s1):
    d = os.path.join(tmp, "lyap")
    rows = with_columns(s1, d)
    rc, err, figs = draw(["bifurcation", d, "--lyapunov", "-o", os.path.join(tmp, "lyap.png")])
    check(rc == 0 and len(figs) == 1, "bifurcation --lyapunov draws one figure (exit %d %s)" % (rc, err.strip()))
    if not figs:
        return
    rows = [r for r in rows if r["status"] == "ok"]  # failed jobs are not drawn
    fig = figs[0]
    axes = fig.axes
    check(len(axes) == 2 and axes[0].get_xlim() == axes[1].get_xlim(),
          "two panels on the same x limits (%d axes)" % len(axes))
    lam_ax = axes[-1]
    for branch in ("up", "down"):
        want = [(float(r["speed_rpm"]), float(r["lyap_1"]), float(r["lyap_1_err"])) for r in rows
                if r["direction"] == branch]
        lines = [ln for ln in lam_ax.get_lines() if ln.get_gid() == "lyap_1_" + branch]
        bars = [c for c in lam_ax.collections if type(c).__name__ == "LineCollection"]
        ok = len(lines) == 1
        if ok:
            xy = sorted(zip(lines[0].get_xdata(), lines[0].get_ydata()))
            ok = np.allclose(xy, sorted((x, y) for x, y, _ in want))
        got_err = sorted(round((s[1][1] - s[0][1]) / 2, 9) for c in bars for s in c.get_segments())
        want_err = sorted(round(float(r["lyap_1_err"]), 9) for r in rows)
        check(ok, "λ₁ points of the %s branch are the rows' (speed, lyap_1) (%d rows)" % (branch, len(want)))
    check(got_err == want_err, "error bars are ±lyap_1_err of every row (%d bars)" % len(got_err))
    for ai, ax in enumerate(axes):
        spans = [p for p in ax.patches if (p.get_gid() or "").startswith("dynamics_")]
        want = [r for r in rows if r["dynamics"] != "periodic"]
        ok = len(spans) == len(want)
        # each row's span: its verdict, its branch's half, its speed inside
        for r in want:
            x = float(r["speed_rpm"])
            lo, hi = (0.5, 1.0) if r["direction"] == "up" else (0.0, 0.5)
            hit = False
            for p in spans:
                xs = [v[0] for v in p.get_xy()]
                ys = [v[1] for v in p.get_xy()]
                if (p.get_gid() == "dynamics_" + r["dynamics"] and min(xs) <= x <= max(xs)
                        and abs(min(ys) - lo) < 1e-9 and abs(max(ys) - hi) < 1e-9):
                    hit = True
            ok = ok and hit
        check(ok, "panel %d: one shaded span per row that is not periodic, with its verdict and branch half "
              "(%d spans, %d rows)" % (ai + 1, len(spans), len(want)))
    rc, err, figs = draw(["bifurcation", s1, "--lyapunov", "-o", os.path.join(tmp, "nolyap.png")])
    check(rc == 2 and "--lyapunov" in err and "Traceback" not in err and not figs,
          "without the columns: exit 2 naming --lyapunov (%s)" % err.strip())


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
    sys.exit(1 if failed else 0)
