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

Criterion for the study's claim "mesh damping strongly lowers the super-harmonic peaks": the
super-harmonic peaks are the local maxima of y_p p2p on the HB curve below 0.8 x the speed of
the primary peak (the largest); a peak of the nominal curve is matched to the nearest peak of
each other curve within 15 % in speed; the claim holds for a peak when its height falls
strictly as c_m goes 0.5 -> 1 -> 2 x and the 2 x peak is at least 10 % below the 0.5 x one.
Second check, on the super-harmonic resonances proper: the maximum of the amplitude of harmonic
k = 2, 3 of delta_y within +-12 % of 1/k of the primary speed, same test; a maximum on the edge of
that window is not a peak and is not counted.

Usage: /usr/bin/python3 scripts/hbm_figures.py [--out DIR] [--step RPM]
"""
import argparse
import csv
import os
import subprocess
import sys
import tempfile

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GS = os.path.join(ROOT, "build", "gearsweep")
UM = 1e-6
BASE = {"torque_fluct": "0", "bearing_clearance_um": "0"}  # the benchmark's case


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
        rs = rows(os.path.join(out, "frf.csv")) if os.path.exists(os.path.join(out, "frf.csv")) else []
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


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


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


def local_peaks(x, y):
    """Interior local maxima of y along the curve order."""
    return [i for i in range(1, len(y) - 1) if y[i] > y[i - 1] and y[i] >= y[i + 1]]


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
        sw = rows(os.path.join(tmp, "sweep", "summary.csv"))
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
        orb = np.load(os.path.join(d12, "orbit.npy"))
        ds = os.path.join(tmp, "s12")
        run([GS, "sim", *sets({**case, "transient_periods": "3000", "record_periods": "4",
                               "samples_per_period": "64"}), "-o", ds, "--force"])
        ts = np.load(os.path.join(ds, "timeseries.npy"))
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
        c0 = 2595.6
        curves = {}
        for f_ in (0.5, 1.0, 2.0):
            curves[f_] = nl if f_ == 1.0 else hbm(tmp, f"mesh_c_x{f_:g}", {"mesh_c": repr(c0 * f_)}, step=a.step)
        fig, (ax, axh) = plt.subplots(2, 1, figsize=(9, 8), sharex=True)
        peaks = {}
        for (f_, segs), c in zip(curves.items(), ("C3", "C0", "C2")):
            draw_branch(ax, segs, c, f"mesh_c × {f_:g}")
            xa, ya = col(flat(segs), "speed_rpm"), col(flat(segs), "y_p_p2p_um")
            xprim = xa[int(np.argmax(ya))]
            peaks[f_] = []
            for rs in segs:  # a peak must be interior to one segment
                x, y = col(rs, "speed_rpm"), col(rs, "y_p_p2p_um")
                peaks[f_] += [(x[i], y[i]) for i in local_peaks(x, y) if x[i] < 0.8 * xprim]
            for xi, yi in peaks[f_]:
                ax.plot([xi], [yi], "o", color=c, ms=5)
        ax.set_ylabel("y_p peak-to-peak (μm)")
        ax.set_title("mesh damping × 0.5 / 1 / 2 (b_b = 0, τ = 0, H = 16); dots: maxima used by the criterion")
        ax.legend(fontsize=8)
        # the super-harmonic resonances proper: harmonic k of δ_y near 1/k of the primary speed
        sh = {}
        for (f_, segs), c in zip(curves.items(), ("C3", "C0", "C2")):
            fl = flat(segs)
            xa, ya = col(fl, "speed_rpm"), col(fl, "y_p_p2p_um")
            xprim = xa[int(np.argmax(ya))]
            for kk, ls in ((2, "-"), (3, ":")):
                hk = col(fl, f"delta_y_h{kk}_um")
                w = (xa > 0.88 * xprim / kk) & (xa < 1.12 * xprim / kk)
                for rs in segs:
                    axh.plot(col(rs, "speed_rpm"), col(rs, f"delta_y_h{kk}_um"), ls, color=c,
                             label=(f"× {f_:g}, harmonic {kk}" if rs is segs[0] else None))
                if np.any(w):
                    j = int(np.argmax(np.where(w, hk, -np.inf)))
                    idx = np.flatnonzero(w)
                    sh[(f_, kk)] = (xa[j], hk[j], j in (idx[0], idx[-1]))
                    axh.plot([xa[j]], [hk[j]], "o", color=c, ms=5)
        axh.set_yscale("log")
        axh.set_xlabel("speed (r/min)")
        axh.set_ylabel("δ_y harmonic amplitude (μm)")
        axh.legend(fontsize=7, ncol=3)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "damping.png"), dpi=130)
        plt.close(fig)
        md += ["### Mesh damping (`damping.png`)", "",
               "Super-harmonic peaks: local maxima of y_p p2p below 0.8 × the primary peak's speed; "
               "a nominal peak is matched to the nearest peak within 15 % in speed on the other curves. "
               "The claim holds for a peak if its height falls strictly from 0.5× to 1× to 2× and the 2× "
               "peak is ≥ 10 % below the 0.5× one.", ""]
        if peaks[1.0]:
            md += ["| nominal peak (r/min) | × 0.5: r/min, μm | × 1 | × 2 | claim holds |", "|---|---|---|---|---|"]
        else:
            md += ["The nominal curve has no such local maximum of y_p p2p (none is counted as a check).", ""]
        verdicts = []
        for xp, yp in peaks[1.0]:
            row = {}
            for f_ in (0.5, 2.0):
                cand = [(abs(x - xp), x, y) for x, y in peaks[f_] if abs(x - xp) <= 0.15 * xp]
                row[f_] = min(cand)[1:] if cand else None
            row[1.0] = (xp, yp)
            if row[0.5] and row[2.0]:
                h = [row[0.5][1], yp, row[2.0][1]]
                ok = h[0] > h[1] > h[2] and h[2] <= 0.9 * h[0]
                verdicts.append(ok)
                v = "yes" if ok else "no"
            else:
                v = "no match (peak absent on a curve)"
                verdicts.append(False)
            cells = [f"{row[f_][0]:.0f}, {row[f_][1]:.2f}" if row[f_] else "—" for f_ in (0.5, 1.0, 2.0)]
            md.append(f"| {xp:.0f} | " + " | ".join(cells) + f" | {v} |")
        md.append("")
        md += ["Super-harmonic resonance proper: the amplitude of harmonic k of δ_y (k ω_m) is largest "
               "near 1/k of the primary-peak speed; its maximum within ±12 % of that speed, per damping "
               "(lower panel). The claim holds for k if the maximum falls strictly 0.5× → 1× → 2× and the "
               "2× one is ≥ 10 % below the 0.5× one.", "",
               "| k | × 0.5: r/min, μm | × 1 | × 2 | claim holds |", "|---|---|---|---|---|"]
        for kk in (2, 3):
            got = [sh.get((f_, kk)) for f_ in (0.5, 1.0, 2.0)]
            if all(got):
                h = [g[1] for g in got]
                cells = [f"{g[0]:.0f}, {g[1]:.4f}" + (" (window edge)" if g[2] else "") for g in got]
                if any(g[2] for g in got):
                    # a maximum on the window's edge is the slope of something else (for k = 2 the
                    # contact-loss jump), not a resonance peak: not counted
                    v = "not counted: no interior peak"
                else:
                    ok = h[0] > h[1] > h[2] and h[2] <= 0.9 * h[0]
                    verdicts.append(ok)
                    v = "yes" if ok else "no"
                md.append(f"| {kk} | " + " | ".join(cells) + f" | {v} |")
        md.append("")
        prim = {f_: float(np.max(col(flat(segs), "y_p_p2p_um"))) for f_, segs in curves.items()}
        md += ["Primary peak height: " + ", ".join(f"× {f_:g}: {v:.2f} μm" for f_, v in prim.items()) + ".", ""]
        if verdicts:
            n_ok = sum(verdicts)
            md += [f"Verdict: the claim holds for {n_ok} of {len(verdicts)} super-harmonic checks above"
                   + (" — it holds here." if n_ok == len(verdicts) else " — not for all of them here."), ""]
        else:
            md += ["Verdict: no super-harmonic peak found on the nominal curve below 0.8 × the primary "
                   "speed, so the claim cannot be checked with this curve.", ""]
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
