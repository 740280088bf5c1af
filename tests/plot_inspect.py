#!/usr/bin/python3
"""plot_inspect.py — what plot.py's figures show, read from the laid-out figures themselves.

Usage: plot_inspect.py TMP SWEEP1_DIR SWEEP2_DIR SMOKE_DIR HBM_DIR SWEEP3_DIR
  TMP        scratch directory for the figures
  SWEEP*_DIR the synthetic run directories of plot_synth.py
  SMOKE_DIR  `gearsweep run sweeps/smoke.ini` (two axes, job 3's time history kept over a
             window of 8 shaft periods = 360 mesh periods)
  HBM_DIR    `gearsweep hbm … --set from=… --set to=…` (a response curve with unstable stretches)

plot.py is run in this process (plot.main) with plot.Out.inspect set, so every figure is
captured after it was saved: its text, limits, lines and label boxes.  Checks:
- hbm directories: the FRF has one label per change of stability in frf.csv, each with its
  kind, dashed stretches exactly where frf.csv says unstable, the same curve when frf.csv's
  columns come in another order with an extra one, and a plain refusal for other kinds;
- a long kept time history is drawn over its last TIME_SPAN mesh periods, --whole over
  the window;
- the phase portrait's legend counts every Poincaré point poincare.npy holds for the job;
- four panels (four --obs, or a bifurcation diagram per clearance): the y labels do not
  run into each other;
- two-parameter maps: the edge cells are full; on sweep 3 (uneven axes) the cells are
  bounded mid-way between the values, every cell of the dynamics map has its job's class
  (read from the cells' colours against the legend's), λ₁'s scale is diverging, centred on 0
  and labelled λ₁ [1/s], an observable's colour bar has its own name and unit, and text
  columns, axes, empty columns and absent ones are refused;
- legends and titles name parameters by their symbols, as the axes do (no raw keys);
- --where direction=down with --job draws the down branch; --where on an axis picks the
  kept job that has the value.
Prints PASS/FAIL lines; exit 1 if any check failed.
"""
import contextlib
import csv
import importlib.util
import io
import os
import re
import shutil
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("plot", os.path.join(HERE, "..", "scripts", "plot.py"))
plot = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot)

failed = 0


def check(ok, msg):
    global failed
    print("%s: %s" % ("PASS" if ok else "FAIL", msg))
    failed += 0 if ok else 1


def mesh_snapshot(m):
    """A map panel's cells: their edges, values, and colour scale."""
    xy = np.asarray(m.get_coordinates())
    shape = (xy.shape[0] - 1, xy.shape[1] - 1)  # cells: rows of y, columns of x
    a = np.ma.asarray(m.get_array(), float).reshape(shape)
    norm = m.norm
    return dict(x_edges=xy[0, :, 0], y_edges=xy[:, 0, 1], values=np.ma.filled(a, np.nan),
                cmap=m.get_cmap().name, norm=type(norm).__name__, vmin=norm.vmin, vmax=norm.vmax,
                vcenter=getattr(norm, "vcenter", None), rgba=m.to_rgba(a).reshape(shape + (4,)))


def snapshot(fig, path):
    r = fig.canvas.get_renderer()
    axes = []
    for ax in fig.axes:
        lab = ax.yaxis.label
        leg = ax.get_legend()
        axes.append(dict(
            box=ax.get_window_extent(r), ylabel=lab.get_text(),
            ylabel_box=lab.get_window_extent(r) if lab.get_text() else None,
            xlabel=ax.xaxis.label.get_text(), xlim=ax.get_xlim(), ylim=ax.get_ylim(),
            lines=[(np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float), ln.get_linestyle(),
                    ln.get_label()) for ln in ax.get_lines()],
            legend=[t.get_text() for t in leg.get_texts()] if leg else [],
            marks=[t.get_text() for t in ax.texts if t.get_gid() == "bifurcation"],
            title=ax.get_title(loc="left") + " " + ax.get_title(),
            meshes=[mesh_snapshot(c) for c in ax.collections if type(c).__name__ == "QuadMesh"],
            handles=[(t.get_text(), tuple(h.get_facecolor())) for t, h in
                     zip(leg.get_texts(), getattr(leg, "legend_handles", None) or leg.legendHandles)
                     if hasattr(h, "get_facecolor")] if leg else []))
    sup = fig._suptitle.get_text() if fig._suptitle is not None else ""
    return dict(path=path, axes=axes, suptitle=sup)


captured = []
plot.Out.inspect = lambda fig, path: captured.append(snapshot(fig, path))


def draw(argv):
    """plot.main(argv): (exit status, stderr, [snapshots of the figures it saved])."""
    del captured[:]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = plot.main(argv)
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else 1
    return rc, err.getvalue(), list(captured)


def one(argv, what):
    rc, err, figs = draw(argv)
    if rc != 0 or len(figs) != 1:
        check(False, "%s: plot.py %s: exit %d, %d figures: %s" % (what, " ".join(argv), rc, len(figs), err.strip()))
        return None
    return figs[0]


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def maps(tmp, s3):
    """The two-parameter maps of sweep 3 (uneven axes, every class of the dynamics, λ₁ of both
    signs), read back from the figures: the classes of the cells, the colour scale of λ₁, the
    cells' bounds, the refusals."""
    rows = read_csv(os.path.join(s3, "summary.csv"))
    speeds = sorted(set(float(r["speed_rpm"]) for r in rows))
    backlash = sorted(set(float(r["backlash_um"]) for r in rows))

    def edges(v):
        mid = [(a + b) / 2 for a, b in zip(v, v[1:])]
        return [v[0] - (mid[0] - v[0])] + mid + [v[-1] + (v[-1] - mid[-1])]

    def cell_of(r):
        return backlash.index(float(r["backlash_um"])), speeds.index(float(r["speed_rpm"]))

    def want_class(r):
        if r["status"] != "ok":
            return "failed"
        return "period %s" % r["period"] if r["dynamics"] == "periodic" else r["dynamics"]

    f = one(["map", s3, "--coord", "dynamics", "-o", os.path.join(tmp, "dyn.png")], "map --coord dynamics")
    if f:
        ax = f["axes"][0]
        mesh = ax["meshes"][0] if len(ax["meshes"]) == 1 else None
        colour = dict(ax["handles"])
        order = ["period 1", "period 2", "quasiperiodic", "chaotic", "undetermined", "failed"]
        check(len(f["axes"]) == 1 and [t for t, _ in ax["handles"]] == order,
              "dynamics map: one panel, the classes in order %s (legend %s)" % (order, [t for t, _ in ax["handles"]]))
        wrong = []
        if mesh is not None:
            for r in rows:
                iy, ix = cell_of(r)
                got = [name for name, c in colour.items() if np.allclose(c, mesh["rgba"][iy, ix])]
                if got != [want_class(r)]:
                    wrong.append("%s/%s: %s, drawn as %s" % (r["speed_rpm"], r["backlash_um"], want_class(r), got))
        check(mesh is not None and not wrong, "dynamics map: every cell in its job's class%s" %
              (": " + "; ".join(wrong) if wrong else ""))
        # uneven axes: cells bounded mid-way between the values, the edge cells full
        check(mesh is not None and np.allclose(mesh["x_edges"], edges(speeds)) and
              np.allclose(mesh["y_edges"], edges(backlash)),
              "uneven axes: cell edges %s × %s (want %s × %s)" % (list(mesh["x_edges"]) if mesh else None,
                                                                   list(mesh["y_edges"]) if mesh else None,
                                                                   edges(speeds), edges(backlash)))
    f = one(["map", s3, "--coord", "lyap_1", "-o", os.path.join(tmp, "lyap.png")], "map --coord lyap_1")
    if f:
        ax = f["axes"][1]
        mesh = ax["meshes"][0] if ax["meshes"] else None
        cbar = [a["ylabel"] for a in f["axes"][2:]]
        lam = {cell_of(r): float(r["lyap_1"]) for r in rows if r["status"] == "ok"}
        check(mesh is not None and mesh["cmap"] == "RdBu_r" and mesh["norm"] == "TwoSlopeNorm" and
              mesh["vcenter"] == 0.0 and np.isclose(mesh["vmin"], -mesh["vmax"]) and
              np.isclose(mesh["vmax"], max(abs(v) for v in lam.values())),
              "lambda_1 map: a diverging scale centred on 0, symmetric to max |lambda_1| (%s)" %
              ({k: mesh[k] for k in ("cmap", "norm", "vmin", "vcenter", "vmax")} if mesh else None))
        check(cbar == ["λ₁ [1/s]"], "lambda_1 map: the colour bar is labelled %s" % cbar)
        check(mesh is not None and all(np.isclose(mesh["values"][c], v) for c, v in lam.items()) and
              np.isnan(mesh["values"][[cell_of(r) for r in rows if r["status"] != "ok"][0]]),
              "lambda_1 map: each cell holds its job's lambda_1, the failed job's none")
        check(ax["title"].strip() == "λ₁" and f["axes"][0]["title"].strip() == "dynamics",
              "lambda_1 map: beside the dynamics (titles %s, %s)" % (f["axes"][0]["title"], ax["title"]))
    f = one(["map", s3, "--coord", "x", "--stat", "rms", "-o", os.path.join(tmp, "xr.png")], "map --coord x")
    if f:
        cbar = [a["ylabel"] for a in f["axes"][2:]]
        check(cbar == ["transmission error x RMS [μm]"], "an observable's colour bar: its name, statistic, unit %s"
              % cbar)
    for argv, want in ((["--coord", "regime"], "text cannot be mapped"),
                       (["--coord", "speed_rpm"], "a swept axis cannot be mapped"),
                       (["--coord", "f_dom_order"], "holds no number"),
                       (["--coord", "lyap_3"], "no column 'lyap_3'")):
        rc, err, figs = draw(["map", s3] + argv + ["-o", os.path.join(tmp, "r.png")])
        check(rc == 2 and want in err and not figs, "map %s refused: exit %d, %s" % (" ".join(argv), rc, err.strip()))


def main(tmp, s1, s2, smoke, hbm, s3):
    # --- FRF of a `gearsweep hbm` directory ------------------------------------------------
    rows = read_csv(os.path.join(hbm, "frf.csv"))
    want_bif = [r["bifurcation"] for r in rows if r["bifurcation"]]
    unstable = [i for i, r in enumerate(rows) if r["stable"] == "0"]
    check(len(want_bif) > 0 and len(unstable) > 0,
          "the hbm test curve has %d changes of stability and %d unstable points" % (len(want_bif), len(unstable)))
    f = one(["all", hbm, "--out-dir", os.path.join(tmp, "frf")], "frf via all")
    if f:
        top = f["axes"][0]
        check(sorted(m.split()[0] for m in top["marks"]) == sorted(want_bif),
              "FRF labels %s, one per change of stability in frf.csv (%s)" % (top["marks"], ", ".join(want_bif)))
        x = np.array([float(r[list(rows[0].keys())[0]]) for r in rows])
        y = np.array([float(r["y_p_p2p_um"]) for r in rows])
        dashed = set()
        for lx, ly, ls, _ in top["lines"]:
            if ls == "--" and len(lx) >= 2:
                for xi, yi in zip(lx, ly):
                    dashed.update(np.nonzero((x == xi) & (y == yi))[0].tolist())
        # an unstable stretch is drawn dashed from its first point to the next stable one
        want = set(unstable) | set(i + 1 for i in unstable if i + 1 < len(rows))
        check(dashed == want, "dashed exactly on the unstable stretches (points %s)" % sorted(unstable))
        check("pinion speed n" in f["axes"][-1]["xlabel"], "x axis: %s" % f["axes"][-1]["xlabel"])
        # the same curve from a frf.csv whose columns come in another order, plus one more
        shuffled = os.path.join(tmp, "hbm_shuffled")
        os.makedirs(shuffled, exist_ok=True)
        head = list(rows[0].keys())
        order = [head[0]] + head[:0:-1] + ["extra_column"]
        with open(os.path.join(shuffled, "frf.csv"), "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(order)
            for r in rows:
                w.writerow([r.get(k, "7") for k in order])
        g = one(["frf", shuffled, "-o", os.path.join(tmp, "frf2.png")], "frf, shuffled columns")
        if g:
            same = all(len(a[0]) == len(b[0]) and np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
                       for a, b in zip(f["axes"][0]["lines"], g["axes"][0]["lines"]))
            check(same and g["axes"][0]["marks"] == f["axes"][0]["marks"],
                  "frf.csv read by column name: the same curve and labels with the columns reordered")
    rc, err, _ = draw(["time", hbm])
    check(rc == 2 and "plot.py frf" in err, "time of an hbm directory: exit 2, %s" % err.strip())

    # --- time history span ---------------------------------------------------------------------
    summ = plot.Summary(os.path.join(smoke, "summary.csv"))
    row = summ.find_row(3)
    f_mesh = plot.DEFAULT_TEETH_PINION * float(summ.raw["speed_rpm"][row]) / 60.0
    ts = np.load(os.path.join(smoke, "timeseries_3.npy"))
    window = (ts[-1, 0] - ts[0, 0]) * f_mesh
    t = one(["time", smoke, "--job", "3", "-o", os.path.join(tmp, "t.png")], "time, default span")
    if t:
        lx = t["axes"][0]["lines"][0][0]
        span = (lx[-1] - lx[0]) * f_mesh
        check(window > 300 and plot.TIME_SPAN - 1 <= span <= plot.TIME_SPAN and lx[-1] == ts[-1, 0],
              "a %.0f-mesh-period window is drawn over its last %.2f mesh periods" % (window, span))
        check("--whole" in t["suptitle"], "the title says how to see the whole window")
    t = one(["time", smoke, "--job", "3", "--whole", "-o", os.path.join(tmp, "tw.png")], "time --whole")
    if t:
        lx = t["axes"][0]["lines"][0][0]
        check(len(lx) == len(ts) and lx[0] == ts[0, 0], "--whole draws all %d samples" % len(ts))

    # --- phase portrait: every Poincaré point of the job ----------------------------------------
    pc = np.load(os.path.join(smoke, "poincare.npy"))
    n3 = int((pc[:, 0] == 3).sum())
    p = one(["phase", smoke, "--job", "3", "-o", os.path.join(tmp, "ph.png")], "phase")
    if p:
        leg = " / ".join(p["axes"][0]["legend"])
        m = re.search(r"(\d+) Poincaré points", leg)
        check(m is not None and int(m.group(1)) == n3, "phase legend '%s': poincare.npy holds %d for job 3" % (leg, n3))

    # --- four panels: y labels apart ---------------------------------------------------------------
    for argv in (["time", smoke, "--job", "3", "--obs", "y_p,z_p,y_g,x"],
                 ["spectrum", smoke, "--job", "3", "--obs", "y_p,z_p,y_g,x"],
                 ["amplitude", smoke, "--obs", "y_p,z_p,y_g,x"],
                 ["bifurcation", s2]):  # one panel per clearance: four
        kind = argv[0]
        t = one(argv + ["-o", os.path.join(tmp, "k4.png")], kind + " with four panels")
        if t:
            boxes = [a["ylabel_box"] for a in t["axes"] if a["ylabel_box"] is not None]
            clash = [(i, j) for i in range(len(boxes)) for j in range(i + 1, len(boxes)) if boxes[i].overlaps(boxes[j])]
            check(len(boxes) == 4 and not clash, "%s, four panels: y labels do not overlap (%s)"
                  % (kind, "; ".join(a["ylabel"] for a in t["axes"] if a["ylabel_box"] is not None)))

    # --- maps: full cells bounded mid-way between the values ----------------------------------------
    m = one(["map", smoke, "-o", os.path.join(tmp, "map.png")], "map")
    if m:
        sx = sorted(set(float(v) for v in summ.raw["speed_rpm"]))
        sy = sorted(set(float(v) for v in summ.raw["bearing_clearance_um"]))
        want_x = (sx[0] - (sx[1] - sx[0]) / 2, sx[-1] + (sx[-1] - sx[-2]) / 2)
        want_y = (sy[0] - (sy[1] - sy[0]) / 2, sy[-1] + (sy[-1] - sy[-2]) / 2)
        full = all(np.allclose(a["xlim"], want_x) and np.allclose(a["ylim"], want_y) for a in m["axes"][:2])
        check(full, "map: the edge cells are full (x %s, y %s; want %s, %s)" % (m["axes"][0]["xlim"],
                                                                                m["axes"][0]["ylim"], want_x, want_y))
    maps(tmp, s3)

    # --- symbols, not raw keys, in legends and titles ---------------------------------------------
    raw_keys = [k for k in plot.SYMBOLS if "_" in k]
    for argv in (["amplitude", s2], ["bifurcation", s2], ["time", s1, "--job", "3"], ["amplitude", smoke]):
        f = one(argv + ["-o", os.path.join(tmp, "sym.png")], " ".join(argv[:1]))
        if f:
            texts = [f["suptitle"]] + [x for a in f["axes"] for x in a["legend"] + [a["title"]]]
            bad = sorted(set(k for k in raw_keys for x in texts if k in x))
            check(not bad and any("b_b = " in x or "n = " in x for x in texts),
                  "%s %s: legends and titles use symbols (%s)%s" % (argv[0], os.path.basename(argv[1]),
                                                                  " | ".join(x.replace("\n", " / ") for x in texts if x.strip())[:160],
                                                                  "; raw keys: " + ", ".join(bad) if bad else ""))

    # --- --where with one job's figures -------------------------------------------------------------
    # (plot_synth gives both branches the same series: here the down one is made different)
    s1w = os.path.join(tmp, "sweep1_where")
    shutil.copytree(s1, s1w, dirs_exist_ok=True)
    up = np.load(os.path.join(s1w, "timeseries_3_up.npy"))
    down = up.copy()
    down[:, 1] = 2 * up[:, 1] + 1e-6
    np.save(os.path.join(s1w, "timeseries_3_down.npy"), down)
    t = one(["time", s1w, "--job", "3", "--where", "direction=down", "--whole", "-o", os.path.join(tmp, "wd.png")],
            "time --where direction=down")
    if t:
        ly = t["axes"][0]["lines"][0][1]
        check(np.allclose(ly, down[:, 1] * 1e6) and not np.allclose(ly, up[:, 1] * 1e6) and "(down)" in t["suptitle"],
              "--job 3 --where direction=down draws the down branch")
    rc, err, _ = draw(["time", s1, "--job", "3", "--where", "direction=down", "--direction", "up"])
    check(rc == 2 and "contradicts" in err, "--where direction=down --direction up: exit 2, %s" % err.strip())
    speed3 = summ.raw["speed_rpm"][row]
    rc, err, figs = draw(["time", smoke, "--where", "speed_rpm=%s" % speed3, "--out-dir", os.path.join(tmp, "w")])
    check(rc == 0 and len(figs) == 1 and "job3" in os.path.basename(figs[0]["path"]),
          "--where speed_rpm=%s picks job 3, the kept one with that speed (%s)" % (speed3, err.strip() or "ok"))
    other = next(v for v in summ.raw["speed_rpm"] if v != speed3)
    rc, err, _ = draw(["time", smoke, "--job", "3", "--where", "speed_rpm=%s" % other])
    check(rc == 2 and "job 3 has speed_rpm" in err, "--job 3 --where speed_rpm=%s: exit 2, %s" % (other, err.strip()))
    shutil.rmtree(os.path.join(tmp, "w"), ignore_errors=True)
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) != 7:
        sys.exit("usage: plot_inspect.py TMP SWEEP1_DIR SWEEP2_DIR SMOKE_DIR HBM_DIR SWEEP3_DIR")
    sys.exit(main(*sys.argv[1:]))
