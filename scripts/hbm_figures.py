#!/usr/bin/python3
"""hbm_figures.py — the harmonic-balance pictures beside the integrator.

Runs build/gearsweep (hbm, run, sim) into a temporary directory and writes under
results/hbm/ (or --out):
  frf.png            y_p p2p vs speed by HB continuation (b_b = 0, tau = 0, H = 16), stable solid,
                     unstable dashed, folds and period doublings marked, with the integrator's
                     up/down continuation sweep (`run`, continuation = both) as dots;
  fig12_13.png       the Figs. 12-13 case (500 r/min, T_at = 0, tau = 0, no clearances,
                     e_r = 10 um): ring (y_g) velocity and acceleration over two mesh periods,
                     HB orbit.npy vs the integrated time series (acceleration by spectral
                     differentiation of the integrated velocity over its whole-period window);
  linear.png         linearize = true vs the nonlinear curve, 400-4000 r/min;
  damping.png        mesh damping x 0.5 / 1 / 2, with the super-harmonic peaks found on each
                     curve and the criterion below;
  README-section.md  the numbers behind the pictures, computed here;
  bifurcations.md    the one paragraph on the bifurcations of the README's `hbm` example (its
                     very run: the FRF curve above), which scripts/update_readme.sh copies
                     into results/hbm/README.md and README-section.md quotes.

The study's claim "mesh damping strongly lowers the super-harmonic peaks" is decided on the HB
curves (y_p p2p, and the 2nd and 3rd harmonics of delta_y) by the criterion the paper report
decides it by: paper_report.criterion_damping, in its band below the lowest linear mesh
resonance.  The result directories are read through gsresult.py.

Usage: /usr/bin/python3 scripts/hbm_figures.py [--out DIR] [--step RPM]
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gsresult  # noqa: E402  (the shared reader of result directories)
import paper_report as pr  # noqa: E402  (the damping criterion, its band and table)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GS = os.path.join(ROOT, "build", "gearsweep")
UM = 1e-6
BASE = {"torque_fluct": "0", "bearing_clearance_um": "0"}  # the benchmark's case
# the curves the damping criterion judges: frf.csv column, name in the table
DAMPING_MEASURES = (("y_p_p2p_um", "HB: y_p p2p"), ("delta_y_h2_um", "HB: δ_y 2nd harmonic"),
                    ("delta_y_h3_um", "HB: δ_y 3rd harmonic"))


def sets(d):
    out = []
    for k, v in d.items():
        out += ["--set", f"{k}={v}"]
    return out


def run(cmd, ok=(0,)):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode not in ok:
        sys.exit(f"hbm_figures: {' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")
    return r


NOTES = []


def hbm(tmp, name, extra, lo=400.0, hi=4000.0, step=None, restart=25.0, pieces=8):
    """The HB curve over [lo, hi] as a list of segments (lists of frf.csv rows).  Where a
    continuation stops (exit 1: Newton failed at a grazing corner) a new one is started
    `restart` r/min further on; the gaps are listed in NOTES."""
    segs = []
    while lo < hi and len(segs) < pieces:
        d = {**BASE, **extra, "from": repr(lo), "to": repr(hi)}
        if step:
            d["step"] = str(step)
        out = os.path.join(tmp, f"{name}_{len(segs)}")
        r = run([GS, "hbm", *sets(d), "-o", out, "--force"], ok=(0, 1))
        rs = gsresult.read_frf(out) if os.path.exists(os.path.join(out, "frf.csv")) else []
        if rs:
            segs.append(rs)
        if r.returncode == 0:
            break
        last = float(rs[-1]["speed_rpm"]) if rs else lo
        NOTES.append(f"{name}: continuation stopped after {last:.0f} r/min; restarted at {max(last, lo) + restart:.0f}")
        lo = max(last, lo) + restart
    return segs


def flat(segs):
    return [r for s_ in segs for r in s_]


def col(rs, key):
    return np.array([float(r[key]) if r[key] not in ("", "nan") else np.nan for r in rs])


def draw_branch(ax, segs, color, label):
    """Each HB segment split where `stable` changes: solid stable, dashed unstable."""
    marks = []
    for k, rs in enumerate(segs):
        marks += draw_segment(ax, rs, color, label if k == 0 else None)
    return marks


def draw_segment(ax, rs, color, label):
    x, y = col(rs, "speed_rpm"), col(rs, "y_p_p2p_um")
    st = np.array([r["stable"] == "1" for r in rs])
    start = 0
    first = True
    for i in range(1, len(rs) + 1):
        if i == len(rs) or st[i] != st[start]:
            seg = slice(start, min(i + 1, len(rs)))  # overlap one point: no gap
            ax.plot(x[seg], y[seg], "-" if st[start] else "--", color=color, lw=1.4,
                    label=(label if first else None))
            first = False
            start = i
    marks = []
    for i, r in enumerate(rs):
        b = r["bifurcation"]
        if not b:
            continue
        at = float(r["bifurcation_at"]) if r["bifurcation_at"] not in ("", "nan") else x[i]
        j = max(i - 1, 0)
        # p2p at the located parameter, linear between the two points around it
        if x[i] != x[j]:
            yy = y[j] + (y[i] - y[j]) * (at - x[j]) / (x[i] - x[j])
        else:
            yy = y[i]
        marks.append((b, at, yy))
        ax.plot([at], [yy], "v" if b == "fold" else ("s" if b == "pd" else "D"), color=color,
                ms=8, mfc="none", mew=1.6)
    return marks


README_COMMAND = ("build/gearsweep hbm --set torque_fluct=0 --set bearing_clearance_um=0 "
                  "--set from=400 --set to=4000 -o out/hbm")
KINDS = (("pd", "period doubling", "period doublings"), ("ns", "Neimark–Sacker", "Neimark–Sacker"),
         ("fold", "fold", "folds"))


def bifurcation_paragraph(segs, marks):
    """The README's sentence on the HB bifurcations, from the run of its own command."""
    n = len(flat(segs))
    parts = []
    for key, one, many in KINDS:
        at = [f"{x:.1f}" for b, x, _ in marks if b == key]
        if at:
            parts.append(f"{one if len(at) == 1 else many} at {', '.join(at)}")
    found = "; ".join(parts) if parts else "no change of stability"
    gaps = " (in pieces: a continuation stopped and was restarted further on)" if len(segs) > 1 else ""
    return (f"`{README_COMMAND}` (b_b = 0, τ = 0, the defaults H = 16 and adaptive step) gives {n} points "
            f"from 400 to 4000 r/min{gaps}; its stability changes (`bifurcation_at`, r/min): {found}.")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "hbm"))
    ap.add_argument("--step", type=float, default=0.0,
                    help="first continuation step, r/min (0: hbm's default, 1/100 of the range, adaptive)")
    a = ap.parse_args()
    if not os.access(GS, os.X_OK):
        sys.exit(f"hbm_figures: {GS} missing: run make first")
    os.makedirs(a.out, exist_ok=True)
    md = ["## Harmonic balance: pictures", "",
          "Made by `/usr/bin/python3 scripts/hbm_figures.py` (all numbers below are computed by it).", ""]
    with tempfile.TemporaryDirectory() as tmp:
        # ---------------------------------------------------------------- FRF + run sweep
        nl = hbm(tmp, "nl", {}, step=a.step)
        spec = os.path.join(tmp, "sweep.ini")
        with open(spec, "w") as f:
            f.write("[model]\ntorque_fluct = 0\nbearing_clearance_um = 0\n"
                    "[run]\ntransient = auto\nrecord_periods = 32\ncontinuation = both\n"
                    "[sweep]\nspeed_rpm = 400:4000:40\n")
        run([GS, "run", spec, "-o", os.path.join(tmp, "sweep"), "--quiet"])
        sw = gsresult.read_summary(os.path.join(tmp, "sweep"))
        fig, ax = plt.subplots(figsize=(9, 5))
        marks = draw_branch(ax, nl, "C0", "harmonic balance, H = 16")
        for dirn, mk, c in (("up", "^", "C3"), ("down", "v", "C2")):
            sel = [r for r in sw if r.get("direction") == dirn and r["status"] == "ok"]
            ax.plot(col(sel, "speed_rpm"), col(sel, "y_p_p2p_um"), mk, ms=3.5, color=c,
                    label=f"integration, continuation {dirn}")
        ax.plot([], [], "s", color="C0", mfc="none", label="period doubling (HB)")
        ax.plot([], [], "D", color="C0", mfc="none", label="Neimark–Sacker (HB)")
        ax.plot([], [], "v", color="C0", mfc="none", label="fold (HB)")
        ax.set_xlabel("speed (r/min)")
        ax.set_ylabel("y_p peak-to-peak (μm)")
        ax.set_title("b_b = 0, τ = 0: stable solid, unstable dashed")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "frf.png"), dpi=130)
        plt.close(fig)
        md += ["### FRF and the integrator's sweep (`frf.png`)", "",
               f"HB: {len(flat(nl))} points, 400–4000 r/min, b_b = 0, τ = 0, H = 16. "
               f"Integrator: `run`, 400:4000:40 r/min, continuation = both, transient = auto, 32-period window.", ""]
        bif_text = bifurcation_paragraph(nl, marks)
        md += [bif_text, ""]
        if marks:
            md += ["| bifurcation (HB) | at r/min | y_p p2p there (μm) |", "|---|---|---|"]
            md += [f"| {b} | {at:.1f} | {yy:.2f} |" for b, at, yy in marks]
            md.append("")
        per2 = [float(r["speed_rpm"]) for r in sw if r["status"] == "ok" and r["period"] == "2"]
        if per2:
            md += [f"The integrator finds period 2 at {len(per2)} sweep points between "
                   f"{min(per2):.0f} and {max(per2):.0f} r/min (the dots off the period-1 curve there).", ""]
        # largest up/down difference: hysteresis indicator
        up = {r["speed_rpm"]: float(r["y_p_p2p_um"]) for r in sw if r.get("direction") == "up" and r["status"] == "ok"}
        dn = {r["speed_rpm"]: float(r["y_p_p2p_um"]) for r in sw if r.get("direction") == "down" and r["status"] == "ok"}
        diffs = [(abs(up[k] - dn[k]) / max(up[k], dn[k]), k) for k in up if k in dn]
        if diffs:
            d, k = max(diffs)
            md += [f"Largest up/down difference of the integrator's y_p p2p: {d:.2e} (relative) at {float(k):.0f} r/min.", ""]

        # ---------------------------------------------------------------- Figs. 12-13
        case = {"speed_rpm": "500", "torque_Nm": "0", "torque_fluct": "0", "bearing_clearance_um": "0",
                "backlash_um": "0", "te_um": "10"}
        d12 = os.path.join(tmp, "f12")
        run([GS, "hbm", *sets({**case, "harmonics": "16"}), "-o", d12, "--force"])
        orb = gsresult.load_orbit(d12)
        ds = os.path.join(tmp, "s12")
        run([GS, "sim", *sets({**case, "transient_periods": "3000", "record_periods": "4",
                               "samples_per_period": "64"}), "-o", ds, "--force"])
        ts = gsresult.load_npy(gsresult.timeseries_path(ds))
        T = orb[-1, 0] + (orb[1, 0] - orb[0, 0])  # one base (= mesh) period
        t_hb = np.concatenate([orb[:, 0], orb[:, 0] + T, [2 * T]])
        v_hb = np.concatenate([orb[:, 8], orb[:, 8], orb[:1, 8]])     # q' of y_g
        a_hb = np.concatenate([orb[:, 13], orb[:, 13], orb[:1, 13]])  # q'' of y_g
        t_s = ts[:, 0] - ts[0, 0]
        v_s = ts[:, 8]
        # whole periods, uniform samples: differentiate in Fourier space
        npts = len(v_s)
        span = npts * (ts[1, 0] - ts[0, 0])
        k = np.fft.rfftfreq(npts, d=span / npts) * 2 * np.pi
        a_s = np.fft.irfft(1j * k * np.fft.rfft(v_s), n=npts)
        keep = t_s <= 2 * T + 1e-15
        # agreement at the HB orbit's own times (first period)
        v_i = np.interp(orb[:, 0], t_s, v_s)
        a_i = np.interp(orb[:, 0], t_s, a_s)
        ev = np.max(np.abs(v_i - orb[:, 8])) / np.ptp(orb[:, 8])
        ea = np.max(np.abs(a_i - orb[:, 13])) / np.ptp(orb[:, 13])
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        a1.plot(t_hb * 1e3, v_hb * 1e3, "-", color="C0", label="harmonic balance")
        a1.plot(t_s[keep] * 1e3, v_s[keep] * 1e3, ".", ms=3, color="C3", label="integration")
        a1.set_ylabel("ring velocity ẏ_g (mm/s)")
        a1.legend(fontsize=8)
        a2.plot(t_hb * 1e3, a_hb, "-", color="C0")
        a2.plot(t_s[keep] * 1e3, a_s[keep], ".", ms=3, color="C3")
        a2.set_ylabel("ring acceleration ÿ_g (m/s²)")
        a2.set_xlabel("time in the period (ms)")
        a1.set_title("500 r/min, T_at = 0, τ = 0, no clearances, e_r = 10 μm (Figs. 12–13)")
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "fig12_13.png"), dpi=130)
        plt.close(fig)
        md += ["### Figs. 12–13 case (`fig12_13.png`)", "",
               "Ring (y_g) velocity and acceleration over two mesh periods at 500 r/min, T_at = 0, τ = 0, "
               "no clearances, e_r = 10 μm: HB (H = 16, `orbit.npy`) against `sim` (3000 mesh periods of "
               "transient, 4 recorded; acceleration by spectral differentiation of the velocity).",
               f"Largest difference over the period / peak-to-peak: velocity {ev:.2e}, acceleration {ea:.2e}.", ""]

        # ---------------------------------------------------------------- linear vs nonlinear
        li = hbm(tmp, "lin", {"linearize": "true"}, step=a.step)
        fig, ax = plt.subplots(figsize=(9, 5))
        draw_branch(ax, nl, "C0", "nonlinear")
        draw_branch(ax, li, "C1", "linearize = true")
        ax.set_xlabel("speed (r/min)")
        ax.set_ylabel("y_p peak-to-peak (μm)")
        ax.set_title("linear vs nonlinear harmonic balance (b_b = 0, τ = 0, H = 16)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "linear.png"), dpi=130)
        plt.close(fig)
        xn, yn = col(flat(nl), "speed_rpm"), col(flat(nl), "y_p_p2p_um")
        xl, yl = col(flat(li), "speed_rpm"), col(flat(li), "y_p_p2p_um")
        inl, il = int(np.argmax(yn)), int(np.argmax(yl))
        md += ["### Linear vs nonlinear (`linear.png`)", "",
               f"Primary peak: nonlinear {yn[inl]:.2f} μm at {xn[inl]:.0f} r/min, "
               f"linear {yl[il]:.2f} μm at {xl[il]:.0f} r/min.", ""]
        # the paper's trend: amplitude rises 400 -> 1200 and levels off 3000 -> 4000
        def at(x, y, s):
            return float(np.interp(s, x, y))
        md += [f"Nonlinear y_p p2p: {at(xn, yn, 400):.2f} μm at 400, {at(xn, yn, 1200):.2f} at 1200, "
               f"{at(xn, yn, 3000):.2f} at 3000, {at(xn, yn, 4000):.2f} μm at 4000 r/min.", ""]

        # ---------------------------------------------------------------- mesh damping
        # The study's claim "mesh damping strongly lowers the super-harmonic peaks", decided by
        # the paper report's criterion (paper_report.criterion_damping, tested by
        # tests/test_paper_criteria.py) in its band: below 0.95 x the lowest linearised mesh
        # resonance, where a peak can only be a super-harmonic one.
        curves = {}
        for f_ in pr.MESH_C_FACTORS:
            curves[f_] = nl if f_ == 1.0 else hbm(tmp, f"mesh_c_x{f_:g}", {"mesh_c": repr(pr.MESH_C * f_)}, step=a.step)
        n_primary = [v for v in pr.mesh_resonances(GS) if v <= 2600]
        band = (400.0, 0.95 * min(n_primary))
        crit = {key: pr.criterion_damping({f_: (col(flat(segs), "speed_rpm"), col(flat(segs), key))
                                           for f_, segs in curves.items()}, *band)
                for key, _ in DAMPING_MEASURES}
        fig, (ax, axh) = plt.subplots(2, 1, figsize=(9, 8), sharex=True)
        for axis in (ax, axh):
            axis.axvspan(*band, color="0.9", lw=0, label=("band of the criterion" if axis is ax else None))
        for f_, c in zip(pr.MESH_C_FACTORS, ("C3", "C0", "C2")):
            draw_branch(ax, curves[f_], c, f"mesh_c × {f_:g}")
            for key, ls in (("delta_y_h2_um", "-"), ("delta_y_h3_um", ":")):
                for rs in curves[f_]:
                    axh.plot(col(rs, "speed_rpm"), col(rs, key), ls, color=c,
                             label=(f"× {f_:g}, harmonic {key[9]}" if rs is curves[f_][0] else None))
            for key, axis in (("y_p_p2p_um", ax), ("delta_y_h2_um", axh), ("delta_y_h3_um", axh)):
                xp, yp, _ = crit[key]["peaks"][f_]
                if np.isfinite(xp):
                    axis.plot([xp], [yp], "o", color=c, ms=5)
        ax.set_ylabel("y_p peak-to-peak (μm)")
        ax.set_title("mesh damping × 0.5 / 1 / 2 (b_b = 0, τ = 0, H = 16); dots: the peaks the criterion compares")
        ax.legend(fontsize=8)
        axh.set_yscale("log")
        axh.set_xlabel("speed (r/min)")
        axh.set_ylabel("δ_y harmonic amplitude (μm)")
        axh.legend(fontsize=7, ncol=3)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "damping.png"), dpi=130)
        plt.close(fig)
        md += ["### Mesh damping (`damping.png`)", "",
               "The study's claim that mesh damping strongly lowers the super-harmonic resonance peaks, "
               "decided by the criterion of the paper's reproduction (`criterion_damping` in "
               "scripts/paper_report.py, tested by tests/test_paper_criteria.py): in the band "
               f"{band[0]:.0f}–{band[1]:.0f} r/min (below 0.95 × the lowest linearised mesh resonance, "
               f"{min(n_primary):.0f} r/min, where a peak can only be a super-harmonic one) the most "
               "prominent local maximum of each curve and its prominence (height above the higher of the "
               "two valleys that separate it from higher ground, within the band). *Lowers*: the prominence "
               f"falls as c_m grows; *strongly*: at 2 c_m it is ≤ {pr.STRONG_FACTOR:g} × that at 0.5 c_m. "
               "Curves: harmonic balance at c_m × 0.5, 1, 2 (b_b = 0, τ = 0, H = 16), y_p p2p and the "
               "amplitudes of the 2nd and 3rd harmonics of δ_y.", ""]
        md += pr.damping_table([(name, crit[key]) for key, name in DAMPING_MEASURES])
        md.append("")
        prim = {f_: float(np.max(col(flat(segs), "y_p_p2p_um"))) for f_, segs in curves.items()}
        md += ["Primary peak height: " + ", ".join(f"× {f_:g}: {v:.2f} μm" for f_, v in prim.items()) + ".", ""]
        md += ["Verdict: " + "; ".join(f"{name} {pr.verdict(crit[key]['holds'])}" for key, name in DAMPING_MEASURES)
               + ".", ""]
    if NOTES:
        md += ["### Where a continuation stopped", "",
               "With impacts the branch has grazing corners where Newton can stall (hbm.h, Limits); "
               "the script then starts a new continuation a little further on, so these curves have gaps:", ""]
        md += [f"- {n}" for n in NOTES]
        md.append("")
    with open(os.path.join(a.out, "README-section.md"), "w") as f:
        f.write("\n".join(md))
    with open(os.path.join(a.out, "bifurcations.md"), "w") as f:
        f.write(bif_text + "\n")
    print(f"hbm_figures: wrote {a.out}/frf.png, fig12_13.png, linear.png, damping.png, README-section.md, "
          "bifurcations.md")


if __name__ == "__main__":
    main()
