#!/usr/bin/python3
"""plot_selftest.py — the numbers behind plot.py's figures, checked against known answers.

Usage: plot_selftest.py SIM_DIR SWEEP1_DIR SWEEP2_DIR [SWEEP1B_DIR]
  SIM_DIR     a `gearsweep sim -o` directory (timeseries.npy + spectrum.csv)
  SWEEP*_DIR  the synthetic run directories of plot_synth.py

Checks:
- the spectrum plot.py computes with numpy (for run directories, which have no
  spectrum.csv) equals the engine's FFTW spectrum.csv of the same time history;
- on the synthetic series the lines sit at the mesh orders and amplitudes that were put in;
- the mesh frequency a sim directory yields (freq / order) is z_p n / 60 at the defaults;
- the cubic Hermite interpolation used for a sim directory's Poincaré points is accurate on a
  sine sampled as coarsely as the engine samples (64 per period), far better than linear;
- Poincaré samples are matched to their (job, branch) row in the engine's layout and in
  the one with distinct ids per branch, and the period map's classes are the known ones;
- the titles' fixed values come from the manifest's spec and leave out the swept axes.
Prints PASS/FAIL lines; exit 1 if any check failed.
"""
import importlib.util
import math
import os
import shutil
import tempfile
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("plot", os.path.join(HERE, "..", "scripts", "plot.py"))
plot = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot)
sys.path.insert(0, HERE)
import plot_synth  # noqa: E402

failed = 0


def check(ok, msg):
    global failed
    print("%s: %s" % ("PASS" if ok else "FAIL", msg))
    failed += 0 if ok else 1


def args_for(job=None):
    return plot.argparse.Namespace(job=job, f_mesh=None, strobe="mesh")


def main(sim_dir, s1, s2, s1b=None):
    # 1. numpy spectrum vs the engine's spectrum.csv, same samples.
    summ = plot.Summary(os.path.join(sim_dir, "summary.csv"))
    jd = plot.JobData(sim_dir, summ, args_for())
    coords = plot.OBS
    orders_csv, amp_csv = plot.job_spectrum(jd, coords)
    jd.spectrum_csv = None
    orders_np, amp_np = plot.job_spectrum(jd, coords)
    same_len = len(orders_csv) == len(orders_np)
    check(same_len, "numpy spectrum has the engine's %d lines (got %d)" % (len(orders_csv), len(orders_np)))
    if same_len:
        d_ord = np.max(np.abs(orders_csv - orders_np))
        worst = max(np.max(np.abs(amp_csv[c] - amp_np[c])) / max(np.max(amp_csv[c]), 1e-30) for c in coords)
        check(d_ord < 1e-6, "line orders agree (max difference %.2e)" % d_ord)
        check(worst < 1e-6, "amplitudes agree with spectrum.csv (max difference %.2e of the largest line)" % worst)

    # 2. mesh frequency of the sim directory: z_p n / 60 at the MODEL.md §7 defaults unless the
    # test's sim was run at other values (it is not).
    want = plot.DEFAULT_TEETH_PINION * plot.DEFAULT_SPEED_RPM / 60.0
    check(abs(jd.f_mesh - want) < 1e-6 * want, "sim mesh frequency %.6g Hz = z_p n/60 = %.6g Hz" % (jd.f_mesh, want))

    # 3. synthetic lines at known orders (run directory: numpy path, f_mesh from the axis).
    summ1 = plot.Summary(os.path.join(s1, "summary.csv"))
    jd1 = plot.JobData(s1, summ1, args_for(3))
    speed = float(summ1.raw["speed_rpm"][jd1.row])
    check(abs(jd1.f_mesh - plot_synth.TEETH * speed / 60) < 1e-9, "run-dir mesh frequency from the speed axis")
    orders, amps = plot.job_spectrum(jd1, ["y_p"])
    for order, amp in plot_synth.LINES_Y_P:
        j = int(np.argmin(np.abs(orders - order)))
        check(abs(orders[j] - order) < 1e-9 and abs(amps["y_p"][j] - amp) < 1e-9 * amp + 1e-12,
              "line at order %g: amplitude %.9g μm (put in %g)" % (order, amps["y_p"][j], amp))
    others = np.ones(len(orders), dtype=bool)
    for order, _ in plot_synth.LINES_Y_P:
        others &= np.abs(orders - order) > 1e-9
    others &= orders > 0
    check(np.max(amps["y_p"][others]) < 1e-9, "no other line (largest %.2e μm)" % np.max(amps["y_p"][others]))

    # 4. Hermite vs linear interpolation on a sine at 64 samples per period.
    t = np.arange(0, 2.0, 1 / 64.0)
    w = 2 * math.pi
    tq = np.linspace(0.013, 1.97, 777)
    err_h = np.max(np.abs(plot.hermite(t, np.sin(w * t), w * np.cos(w * t), tq) - np.sin(w * tq)))
    err_l = np.max(np.abs(np.interp(tq, t, np.sin(w * t)) - np.sin(w * tq)))
    check(err_h < 2e-6 and err_h < err_l / 100,
          "Hermite interpolation error %.2e (linear %.2e) at 64 samples/period" % (err_h, err_l))

    # 5. sim-dir Poincaré points lie on whole mesh periods and on the trajectory.
    pts, _ = jd.poincare(args_for())
    ph = pts[:, 2] * jd.f_mesh
    check(len(pts) > 0 and np.max(np.abs(ph - np.round(ph))) < 1e-6,
          "%d sim Poincaré points at whole mesh periods" % len(pts))
    ts = jd.ts
    on = [np.min(np.abs(ts[:, 0] - tk)) for tk in pts[:, 2]]
    exact = [i for i, d in enumerate(on) if d < 1e-9]  # the stored t carry ~1e-11 s of rounding
    if exact:  # where a sample falls on the strobe time, the point is that sample
        i = exact[0]
        r = int(np.argmin(np.abs(ts[:, 0] - pts[i, 2])))
        check(np.allclose(pts[i, 3:8], ts[r, 1:6], rtol=0, atol=1e-11),
              "a strobe time on a sample reproduces it (to 1e-5 μm)")

    # 6. Poincaré samples reach the right summary row (job and branch) in both layouts.
    raw = np.load(os.path.join(s1, "poincare.npy"))
    pc, rows = plot.load_poincare(s1, summ1)
    sign = np.where(summ1.dirs[rows] == "up", 1.0, -1.0)
    check(np.all(rows >= 0) and np.all(summ1.job[rows] == pc[:, 0]) and np.all(sign == raw[:, 14]),
          "engine layout: %d samples matched to (job, direction) rows" % len(rows))
    if s1b:
        summ1b = plot.Summary(os.path.join(s1b, "summary.csv"))
        pcb, rowsb = plot.load_poincare(s1b, summ1b)
        # Same sweep, other layout: the samples of each (speed, branch) must be the same.
        key = lambda sm, r: (sm.raw["speed_rpm"][r], sm.dirs[r])
        a = sorted((key(summ1, r), tuple(p[3:])) for r, p in zip(rows, pc))
        b = sorted((key(summ1b, r), tuple(p[3:])) for r, p in zip(rowsb, pcb))
        check(np.all(rowsb >= 0) and a == b, "distinct-id layout: the same samples on the same (speed, branch)")

    # 7. the period map's classes on sweep 2 (plot_synth: period 1 + job % 4, job 5 aperiodic,
    # job 9 not determined, job 14 failed).
    summ2 = plot.Summary(os.path.join(s2, "summary.csv"))
    numeric, codes = plot.period_categories(summ2, np.arange(summ2.n))
    P = len(numeric)
    want = []
    for j in summ2.job:
        want.append(P if j == 5 else P + 1 if j == 9 else P + 2 if j == 14 else numeric.index(1 + j % 4)
                    if 1 + j % 4 in numeric else -99)
    check(numeric == [1, 2, 3, 4] and list(codes) == want,
          "period classes: periods %s, aperiodic/undetermined/failed at jobs 5/9/14" % numeric)

    # 8. fixed values in titles.
    ft = plot.fixed_text(s1, summ1.axes, [])
    check("b_b = 0 μm" in ft and "τ = 0" in ft and "n = " not in ft
          and "paper" not in ft, "sweep 1 title names the fixed values by symbol: '%s'" % ft)
    ft = plot.fixed_text(s2, summ2.axes, [("bearing_clearance_um", "10")])
    check(ft.startswith("b_b = 10 μm") and "T_at = 15 N m" in ft and "n = " not in ft,
          "sweep 2 title with --where: '%s'" % ft)
    # the sim's manifest.json gives only [run] keys (t_end, record_from): no [model] value is named
    sim_fixed = plot.fixed_text(sim_dir, [], [])
    check(sim_fixed == "all other parameters at defaults", "sim manifest without [model] keys: '%s'" % sim_fixed)
    with tempfile.TemporaryDirectory() as bare:
        shutil.copy(os.path.join(sim_dir, "summary.csv"), bare)
        empty = plot.fixed_text(bare, [], [])
    check(empty == "", "no manifest: no fixed values claimed ('%s')" % empty)
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) not in (4, 5):
        sys.exit("usage: plot_selftest.py SIM_DIR SWEEP1_DIR SWEEP2_DIR [SWEEP1B_DIR]")
    sys.exit(main(*sys.argv[1:]))
