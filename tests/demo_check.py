#!/usr/bin/python3
"""demo_check.py LOG OUT_DIR TMP — what `make demo` (scripts/demo.sh) printed and drew.

LOG is the demo's output, OUT_DIR the run directory it wrote (build/demo), TMP scratch space.
Checks:
- the ranges table follows the "== OUT_DIR/summary.csv" line, and on the model defaults each
  branch has a chaotic range that covers 1500 r/min and a periodic range that covers 500 r/min;
- the table is summary.csv's: every successful job lies in exactly one range of its branch,
  with that range's dynamics and period, and the ranges' speed counts add up to the jobs;
- the demo printed exactly two PNG paths under OUT_DIR, each a PNG that is not blank;
- the bifurcation figure, drawn again in this process with the demo's arguments and read back
  (scripts/plot.py's Out.inspect): a diagram and a λ₁ panel on one speed axis, labelled with
  units, both branches' Poincaré points and λ₁ series, the continuation legend and the
  dynamics legend, a chaotic background at 1500 r/min and none (periodic) at 500 r/min on
  both panels and in both branches' halves;
- the amplitude figure likewise: y_p and z_p p2p panels, each with an up and a down line.
Prints PASS/FAIL lines; exit 1 if any check failed.
"""
import contextlib
import importlib.util
import io
import os
import re
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("plot", os.path.join(HERE, "..", "scripts", "plot.py"))
plot = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot)
sys.path.insert(0, os.path.join(HERE, "..", "scripts"))
import gsresult  # noqa: E402

CHAOTIC_AT, PERIODIC_AT = 1500.0, 500.0   # the ranges issue's operating points (model defaults)
failed = 0


def check(ok, msg):
    global failed
    print("%s: %s" % ("PASS" if ok else "FAIL", msg))
    failed += 0 if ok else 1


def ranges_table(lines, out):
    """The rows (dicts by header name) of the table after the "== OUT/summary.csv" line."""
    head = "== %s/summary.csv" % out
    at = [i for i, ln in enumerate(lines) if ln.startswith(head)]
    if len(at) != 1:
        return None
    body = []
    for ln in lines[at[0] + 1:]:
        if not ln.strip():
            break
        body.append(re.split(r"\s{2,}", ln.strip()))
    if not body:
        return None
    header = body[0]
    return [dict(zip(header, r)) for r in body[1:] if len(r) == len(header)]


def covering(rows, branch, dynamics, speed):
    return [r for r in rows if r["branch"] == branch and r["dynamics"] == dynamics
            and float(r["from r/min"]) <= speed <= float(r["to r/min"])]


def check_table(rows, out):
    for branch in ("up", "down"):
        c = covering(rows, branch, "chaotic", CHAOTIC_AT)
        check(len(c) == 1, "%s branch: a chaotic range covers %g r/min (%s)" % (
            branch, CHAOTIC_AT, ", ".join("%s–%s" % (r["from r/min"], r["to r/min"]) for r in c) or "none"))
        p = covering(rows, branch, "periodic", PERIODIC_AT)
        check(len(p) == 1, "%s branch: a periodic range covers %g r/min (%s)" % (
            branch, PERIODIC_AT, ", ".join("%s–%s period %s" % (r["from r/min"], r["to r/min"], r["period"])
                                           for r in p) or "none"))
    runs = gsresult.read_branches(os.path.join(out, "summary.csv"))
    bad = []
    for branch, jobs in runs.items():
        mine = [r for r in rows if r["branch"] == branch]
        if sum(int(r["speeds"]) for r in mine) != len(jobs):
            bad.append("%s: the ranges count %d speeds, summary.csv has %d" % (
                branch, sum(int(r["speeds"]) for r in mine), len(jobs)))
        for speed, job in jobs.items():
            hit = [r for r in mine if float(r["from r/min"]) <= speed <= float(r["to r/min"])]
            period = gsresult.period_class(job)
            period = period[len("period "):] if period.startswith("period ") else period
            if len(hit) != 1 or hit[0]["dynamics"] != gsresult.dynamics_class(job) or hit[0]["period"] != period:
                bad.append("%s %g r/min (%s, %s) in %d ranges" % (branch, speed, job["dynamics"], period, len(hit)))
    check(not bad, "the ranges are summary.csv's: each job in one range of its branch, with its dynamics and "
          "period%s" % ("" if not bad else ": " + "; ".join(bad[:5])))


def check_pngs(lines, out):
    pngs = [ln.strip() for ln in lines if re.fullmatch(re.escape(out) + r"/.+\.png", ln.strip())]
    check(len(pngs) == 2, "two PNG paths printed (%s)" % ", ".join(pngs))
    import matplotlib.image as mpimg
    for p in pngs:
        ok = os.path.isfile(p)
        if ok:
            with open(p, "rb") as f:
                ok = f.read(8) == b"\x89PNG\r\n\x1a\n"
        img = mpimg.imread(p) if ok else None
        check(ok and img.ndim == 3 and float(img[..., :3].std()) > 0.01,
              "%s: a PNG, not blank%s" % (p, " (%dx%d)" % (img.shape[1], img.shape[0]) if img is not None else ""))
    return pngs


def draw(argv):
    captured = []
    plot.Out.inspect = lambda fig, path: captured.append(fig)
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            rc = plot.main(argv)
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else 1
    return rc, err.getvalue(), captured


def spans_at(ax, x):
    """The dynamics spans of ax that cover x, as (verdict, ymin, ymax) in axes fraction."""
    out = []
    for p in ax.patches:
        gid = p.get_gid() or ""
        if gid.startswith("dynamics_"):
            xs = [v[0] for v in p.get_xy()]
            ys = [v[1] for v in p.get_xy()]
            if min(xs) <= x <= max(xs):
                out.append((gid[len("dynamics_"):], round(min(ys), 6), round(max(ys), 6)))
    return out


def check_bifurcation(out, tmp):
    rc, err, figs = draw(["bifurcation", out, "--lyapunov", "-o", os.path.join(tmp, "bif.png")])
    check(rc == 0 and len(figs) == 1, "bifurcation --lyapunov draws one figure (exit %d %s)" % (rc, err.strip()))
    if len(figs) != 1:
        return
    axes = figs[0].axes
    check(len(axes) == 2 and axes[0].get_xlim() == axes[1].get_xlim(),
          "a diagram and a λ₁ panel on the same speed axis (%d axes)" % len(axes))
    if len(axes) != 2:
        return
    diag, lam = axes
    check("[r/min]" in lam.get_xlabel() and "[μm]" in diag.get_ylabel() and "[1/s]" in lam.get_ylabel(),
          "labels with units: x %r, diagram %r, λ₁ %r" % (lam.get_xlabel(), diag.get_ylabel(), lam.get_ylabel()))
    pc = gsresult.load_poincare(out)
    names = gsresult.poincare_names(out, pc.shape[1])
    dcol = pc[:, names.index("direction")]
    for branch, sign in (("up", 1), ("down", -1)):
        label = plot.BRANCH_STYLE[branch][1]
        pts = [c for c in diag.collections if c.get_label() == label]
        n = sum(len(c.get_offsets()) for c in pts)
        check(n == int((dcol == sign).sum()) and n > 0,
              "diagram: the %s branch's %d Poincaré points (poincare.npy: %d)" % (branch, n, int((dcol == sign).sum())))
        check(any(ln.get_gid() == "lyap_1_" + branch for ln in lam.get_lines()),
              "λ₁ panel: the %s branch's series" % branch)
    leg_d, leg_l = diag.get_legend(), lam.get_legend()
    check(leg_d is not None and leg_d.get_title().get_text() == "continuation",
          "diagram legend: the continuation branches")
    texts = [t.get_text() for t in leg_l.get_texts()] if leg_l is not None else []
    check("periodic" in texts and "chaotic" in texts and leg_l.get_title().get_text().startswith("dynamics"),
          "λ₁ panel legend: the dynamics backgrounds (%s)" % ", ".join(texts))
    for i, ax in enumerate(axes):
        at = spans_at(ax, CHAOTIC_AT)
        check(sorted(at) == [("chaotic", 0.0, 0.5), ("chaotic", 0.5, 1.0)],
              "panel %d: chaotic background at %g r/min in both branches' halves (%s)" % (i + 1, CHAOTIC_AT, at))
        at = spans_at(ax, PERIODIC_AT)
        check(at == [], "panel %d: no background (periodic) at %g r/min (%s)" % (i + 1, PERIODIC_AT, at))


def check_amplitude(out, tmp):
    rc, err, figs = draw(["amplitude", out, "-o", os.path.join(tmp, "amp.png")])
    check(rc == 0 and len(figs) == 1, "amplitude draws one figure (exit %d %s)" % (rc, err.strip()))
    if len(figs) != 1:
        return
    axes = figs[0].axes
    ylabels = [a.get_ylabel() for a in axes]
    check(ylabels == ["y_p p2p [μm]", "z_p p2p [μm]"], "amplitude panels y_p and z_p p2p (%s)" % ylabels)
    for a in axes:
        labels = [ln.get_label() for ln in a.get_lines()]
        check(plot.BRANCH_STYLE["up"][1] in labels and plot.BRANCH_STYLE["down"][1] in labels,
              "%s: an up and a down line (%s)" % (a.get_ylabel(), labels))


def main(log, out, tmp):
    with open(log) as f:
        lines = f.read().splitlines()
    rows = ranges_table(lines, out)
    check(rows is not None and len(rows) > 0, "the ranges table follows '== %s/summary.csv'" % out)
    if rows:
        check_table(rows, out)
    check_pngs(lines, out)
    check_bifurcation(out, tmp)
    check_amplitude(out, tmp)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3])
    sys.exit(1 if failed else 0)
