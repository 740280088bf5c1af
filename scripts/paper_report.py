#!/usr/bin/python3
"""paper_report.py — the reproduction report of the seed paper's study (MODEL.md §10).

`make paper` runs this.  It runs every spec of sweeps/paper/ with `gearsweep run` (and the
harmonic-balance check with `gearsweep hbm`) into BUILD (default build/paper), and the figure
specs once more with the dynamic cone-angle thrust (MODEL.md §3, `axial_force = dynamic`;
BUILD/<spec>_dynamic.ini), then writes OUT (default results/paper): REPORT.md, its CSVs and
its PNGs.

  paper_report.py [--bin build/gearsweep] [--build build/paper] [--out results/paper]
                  [-j N] [--skip-runs]

--skip-runs rewrites the report from the runs already in BUILD (their recorded run times are
kept in BUILD/runtimes.json).  The run times go to BUILD/TIMING.md, not into REPORT.md, so
that a rerun leaves the tracked report unchanged.

Every qualitative claim of MODEL.md §10 is decided by one function below (criterion_*),
on plain numbers, so that tests/test_paper_criteria.py can check each on synthetic data
where the answer is known.  The thresholds are module constants and are printed in the
report beside the numbers they judge.

Exit status: 0 ok, 1 a run failed, 2 bad input (missing file), 3 numpy/matplotlib missing.
"""

import argparse
import csv
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import time

try:
    import numpy as np
except ImportError:  # reported in main(); the criteria on plain lists still import
    np = None

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gsresult  # noqa: E402  (scripts/gsresult.py: the shared reader of result directories)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SPEC_DIR = os.path.join("sweeps", "paper")

# --- the published numbers (MODEL.md §10: "amplitude" of y_p and z_p, μm) --------------------
# study label, spec (sweeps/paper/<spec>.ini), swept axis, [(value, radial, axial)], changes
PUBLISHED = [
    ("Fig. 2", "fig02_03_base", "bearing_clearance_um", [(20, 30.975, 6.8650)], "base case"),
    ("Figs. 4–5", "fig04_05_torque_fluct", "torque_fluct",
     [(0, 8.053, 0.960), (0.05, 8.111, 1.064), (0.2, 8.475, 1.419)], "b_b = 0"),
    ("Figs. 6–7", "fig06_07_torque", "torque_Nm",
     [(10, 29.738, 6.754), (15, 30.938, 6.875), (20, 34.828, 7.019)], "τ = 0"),
    ("Figs. 8–9", "fig08_09_backlash", "backlash_um",
     [(0, 29.208, 6.706), (10, 29.738, 6.754), (100, 30.698, 6.981)], "τ = 0"),
    ("Figs. 10–11", "fig10_11_speed", "speed_rpm",
     [(900, 5.578, 0.8007), (1000, 8.059, 0.9603), (1100, 10.729, 1.2034)], "τ = 0, b_b = 0"),
]
# the swept axes' symbols and units: the program's key table (gsresult.param_keys)
AXIS_SYMBOL = {k: e["symbol"] for k, e in gsresult.param_keys().items()}
AXIS_UNIT = {k: e["unit"] for k, e in gsresult.param_keys().items()}

RUN_SPECS = ["fig02_03_base", "fig04_05_torque_fluct", "fig06_07_torque", "fig08_09_backlash",
             "fig10_11_speed", "check_periodicity", "check_speed", "check_damping"]
HBM_SPEC = "check_damping_hbm"
# The figure specs run a second time with the cone-angle thrust from the dynamic tooth force
# (MODEL.md §3, `[model] axial_force = dynamic`): BUILD/<spec>_dynamic.ini is the spec's text
# with that one key appended (dynamic_spec_text), run into BUILD/<spec>_dynamic.
AXIAL_SPECS = [p[1] for p in PUBLISHED]
DYNAMIC_SUFFIX = "_dynamic"
MESH_C = 2595.6                       # Table 3; the damping sweeps use × 0.5, 1, 2
MESH_C_FACTORS = [0.5, 1.0, 2.0]

# --- thresholds of the criteria (printed in the report) ---------------------------------
LINE_HALF_WIDTH = 0.1      # mesh orders: a "line" is |f/f_m − k| ≤ this (Hann main lobe of a
                           # 37.5-period window is ±0.053; wide enough for shaft sidebands)
SHIFT_TOL = 0.25           # (ii) "about b_b": |Δ mean y_p| within (1 ± 0.25) b_b
RISE_MIN_RATIO = 1.5       # (iv) p2p at the end of the rise range ≥ 1.5 × at its start ...
RISE_DROP_TOL = 0.10       # ... and no step down by more than 10 % (the chaotic 50 ms window's
                           # p2p scatter, 31.4–34.0 μm at the base case, MODEL.md §8, is ±4 %)
LEVEL_SPREAD_TOL = 0.10    # (iv) "levels off": (max − min)/mean over 3000–4000 r/min ≤ 10 %
STRONG_FACTOR = 0.5        # (v) "strongly": the peak's prominence at 2 c_m ≤ 0.5 × at 0.5 c_m
AXIAL_MATCH_FACTOR = 1.25  # an axial case is reproduced when ours is within this factor of the
                           # paper's value (the report prints the radial ratios beside it)


class ReportError(Exception):
    """A missing or malformed input: main() prints it as one line and exits 2."""


# =========================================================================================
# Criteria: pure functions on numbers (tested by tests/test_paper_criteria.py)
# =========================================================================================

def ratio(a, b):
    """a / b, or nan when b is zero or either is missing."""
    try:
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        return math.nan
    return a / b if b != 0 and math.isfinite(a) and math.isfinite(b) else math.nan


def amplitude_row(study, axis, value, pub_radial, pub_axial, ours_radial_p2p, ours_axial_p2p):
    """One line of the ours-vs-paper table: our p2p and half p2p beside the published
    "amplitude", and ours / published for both readings."""
    return {
        "study": study, "axis": axis, "value": value,
        "paper_radial_um": pub_radial, "ours_radial_p2p_um": ours_radial_p2p,
        "ours_radial_half_um": ours_radial_p2p / 2.0,
        "ratio_radial_p2p": ratio(ours_radial_p2p, pub_radial),
        "ratio_radial_half": ratio(ours_radial_p2p / 2.0, pub_radial),
        "paper_axial_um": pub_axial, "ours_axial_p2p_um": ours_axial_p2p,
        "ours_axial_half_um": ours_axial_p2p / 2.0,
        "ratio_axial_p2p": ratio(ours_axial_p2p, pub_axial),
        "ratio_axial_half": ratio(ours_axial_p2p / 2.0, pub_axial),
    }


def axial_row(study, axis, value, pub_axial, static_p2p, dynamic_p2p, static_radial, dynamic_radial):
    """One line of the two-variant axial table: the paper's axial "amplitude" beside our z_p
    p2p with the static and the dynamic cone-angle thrust (MODEL.md §3), ours / paper for
    each, dynamic / static, and the dynamic run's radial y_p p2p relative to the static
    run's (the one-way coupling keeps it; a chaotic response only to within its scatter)."""
    return {
        "study": study, "axis": axis, "value": value, "paper_axial_um": pub_axial,
        "static_p2p_um": static_p2p, "dynamic_p2p_um": dynamic_p2p,
        "ratio_static": ratio(static_p2p, pub_axial), "ratio_dynamic": ratio(dynamic_p2p, pub_axial),
        "dynamic_over_static": ratio(dynamic_p2p, static_p2p),
        "radial_dynamic_over_static": ratio(dynamic_radial, static_radial),
    }


def axial_reproduced(ratio_ours_paper, factor=AXIAL_MATCH_FACTOR):
    """Is an axial case reproduced: ours / paper within [1/factor, factor]?"""
    return math.isfinite(ratio_ours_paper) and 1.0 / factor <= ratio_ours_paper <= factor


def has_bearing_clearance(row):
    """Does a published case (an axial_row with its "changes") run with the base case's bearing
    clearance?  The PUBLISHED studies say "b_b = 0" where they remove it; Fig. 2 varies it."""
    if row["axis"] == "bearing_clearance_um":
        return row["value"] > 0
    return "b_b = 0" not in row["changes"]


def clearance_gain(rows, key):
    """The base case's axial p2p (b_b = 20 μm, τ = 0.05) over the same without bearing
    clearance (Figs. 4–5, τ = 0.05) in column key of the axial rows."""
    base = next(r for r in rows if r["axis"] == "bearing_clearance_um")
    bb0 = next(r for r in rows if r["axis"] == "torque_fluct" and r["value"] == 0.05)
    return ratio(base[key], bb0[key])


def dynamic_spec_text(text):
    """A sweep spec's text with the cone-angle thrust switched to the dynamic tooth force
    (MODEL.md §3): axial_force = dynamic goes into the spec's [model] section, or into a
    [model] section appended when it has none (the spec reader takes each section once,
    and the figure specs do not set the key)."""
    if "axial_force" in text:
        raise ReportError("spec already sets axial_force: cannot derive its dynamic variant")
    added = "; added by scripts/paper_report.py: the dynamic cone-angle thrust (MODEL.md §3)\naxial_force = dynamic"
    lines = text.rstrip("\n").split("\n")
    for i, line in enumerate(lines):
        if line.split(";")[0].strip().replace(" ", "") == "[model]":
            return "\n".join(lines[:i + 1] + [added] + lines[i + 1:]) + "\n"
    return "\n".join(lines) + "\n\n[model]\n" + added + "\n"


def line_energies(y, dt, f_mesh, half_width=LINE_HALF_WIDTH):
    """Split the vibration energy of a uniformly sampled signal among the mesh-order lines.

    The mean is removed, a Hann window applied and the one-sided power |Y_j|² of the FFT
    taken for every bin j ≥ 1 (bin 0 is the mean).  Bins within half_width mesh orders of
    order k form line k: 'low' is line 0 (f/f_m ≤ half_width: the slow, shaft-rate part
    that torque fluctuation forces), 'fundamental' line 1, 'super' the lines k ≥ 2, 'off'
    all the rest (sub- and inter-harmonics, broadband).  Returns the four energies as
    fractions of the total and
        harmonic_content = 1 − fundamental  (the share of the energy not at the mesh line),
        super_ratio = super / fundamental."""
    y = np.asarray(y, dtype=float)
    n = y.size
    if n < 16:
        raise ReportError("line_energies: %d samples, need at least 16" % n)
    w = np.hanning(n)
    p = np.abs(np.fft.rfft((y - y.mean()) * w)) ** 2
    order = np.fft.rfftfreq(n, dt) / f_mesh
    p, order = p[1:], order[1:]
    total = p.sum()
    if total <= 0:
        return {"low": 0.0, "fundamental": 1.0, "super": 0.0, "off": 0.0,
                "harmonic_content": 0.0, "super_ratio": 0.0}
    k = np.rint(order)
    on_line = np.abs(order - k) <= half_width
    e = {"low": p[on_line & (k == 0)].sum() / total,
         "fundamental": p[on_line & (k == 1)].sum() / total,
         "super": p[on_line & (k >= 2)].sum() / total}
    e["off"] = max(0.0, 1.0 - e["low"] - e["fundamental"] - e["super"])
    e["harmonic_content"] = 1.0 - e["fundamental"]
    e["super_ratio"] = e["super"] / e["fundamental"] if e["fundamental"] > 0 else math.inf
    return e


def period_rank(p):
    """The engine's `period` column as a number: 1–32 → that, 'aperiodic' → inf,
    empty (undetermined: too few stroboscopic samples) → None."""
    p = (p or "").strip()
    if p == "":
        return None
    if p == "aperiodic":
        return math.inf
    try:
        v = int(p)
    except ValueError:
        raise ReportError("period %r: expected 1–32, 'aperiodic' or empty" % p)
    if v < 1:
        raise ReportError("period %r: expected 1–32, 'aperiodic' or empty" % p)
    return v


def more_periodic(period_without, period_with):
    """True if the response without clearance has a detected finite period and the one
    with clearance is aperiodic or has a longer period; False if not; None if either is
    undetermined."""
    a, b = period_rank(period_without), period_rank(period_with)
    if a is None or b is None:
        return None
    return math.isfinite(a) and a < b


def criterion_periodic(pairs):
    """Claim (i): with b_b = 0 the response is more periodic and its spectrum has weaker
    harmonics.  pairs: dicts with period_without, period_with (the engine's strings, may be
    empty), off_without, off_with (off-line energy fraction of y_p, line_energies 'off')
    and sup_without, sup_with (super_ratio of y_p).
    more periodic: every pair with a determined period is more_periodic (at least one pair
      has one), and every pair has less off-line energy without clearance;
    weaker harmonics: every pair has a lower super-harmonic ratio without clearance.
    Holds if both."""
    periodic = [more_periodic(p["period_without"], p["period_with"]) for p in pairs]
    decided = [x for x in periodic if x is not None]
    less_off = [p["off_without"] < p["off_with"] for p in pairs]
    weaker = [p["sup_without"] < p["sup_with"] for p in pairs]
    more = bool(decided) and all(decided) and all(less_off)
    return {"more_periodic": more, "weaker_harmonics": all(weaker) if pairs else False,
            "holds": more and all(weaker) and bool(pairs),
            "periodic": periodic, "less_off": less_off, "weaker": weaker}


def criterion_shift(mean_with, mean_without, b_b, tol=SHIFT_TOL):
    """Claim (ii): the bearing clearance shifts the equilibrium by about b_b.  The shift is
    |mean with clearance − mean without|; it holds if shift / b_b is within 1 ± tol."""
    shift = abs(mean_with - mean_without)
    r = ratio(shift, b_b)
    return {"shift": shift, "ratio": r, "holds": math.isfinite(r) and abs(r - 1.0) <= tol}


def relative_increase(a0, a1):
    """(a1 − a0) / a0."""
    return ratio(a1 - a0, a0)


def criterion_fluct(radial0, radial1, axial0, axial1):
    """Claim (iii): τ raises the axial amplitude more than the radial.  Relative increase of
    p2p from τ = 0 (…0) to τ = 0.2 (…1); holds if the axial one is the larger and positive."""
    rr, ra = relative_increase(radial0, radial1), relative_increase(axial0, axial1)
    return {"radial_increase": rr, "axial_increase": ra, "holds": ra > 0 and ra > rr}


def criterion_speed(speeds, amps, rise=(400, 1200), plateau=(3000, 4000),
                    min_ratio=RISE_MIN_RATIO, drop_tol=RISE_DROP_TOL, spread_tol=LEVEL_SPREAD_TOL):
    """Claim (iv): amplitude rises with speed over `rise` and levels off over `plateau`.
    rises: amp at the last point of the range ≥ min_ratio × at the first, and no step from
      one speed to the next falls by more than drop_tol of the earlier value;
    levels off: (max − min) / mean of amp over the plateau points ≤ spread_tol."""
    s = [float(v) for v in speeds]
    a = [float(v) for v in amps]
    order = sorted(range(len(s)), key=lambda i: s[i])
    s, a = [s[i] for i in order], [a[i] for i in order]
    r = [a[i] for i in range(len(s)) if rise[0] <= s[i] <= rise[1]]
    p = [a[i] for i in range(len(s)) if plateau[0] <= s[i] <= plateau[1]]
    if len(r) < 2 or len(p) < 2:
        raise ReportError("criterion_speed: need at least 2 speeds in %s and in %s" % (rise, plateau))
    rise_ratio = ratio(r[-1], r[0])
    worst_drop = max([0.0] + [(r[i] - r[i + 1]) / r[i] for i in range(len(r) - 1) if r[i] > 0])
    rises = rise_ratio >= min_ratio and worst_drop <= drop_tol
    mean_p = sum(p) / len(p)
    spread = (max(p) - min(p)) / mean_p if mean_p > 0 else math.inf
    levels = spread <= spread_tol
    return {"rise_ratio": rise_ratio, "worst_drop": worst_drop, "rises": rises,
            "plateau_spread": spread, "levels_off": levels, "holds": rises and levels}


def peaks_in_band(x, y, lo, hi):
    """Interior local maxima of y(x) with lo ≤ x ≤ hi, each with its prominence inside the
    band: the height above the higher of the two lowest points met walking left and right
    from the peak until the curve rises above it or the band ends.  x ascending.
    Returns [(x, y, prominence)], most prominent first."""
    idx = [i for i in range(len(x)) if lo <= x[i] <= hi]
    out = []
    for j in range(1, len(idx) - 1):
        i = idx[j]
        if not (y[i] > y[idx[j - 1]] and y[i] >= y[idx[j + 1]]):
            continue
        cols = []
        for step in (-1, 1):
            m, k = y[i], j + step
            while 0 <= k < len(idx) and y[idx[k]] <= y[i]:
                m = min(m, y[idx[k]])
                k += step
            cols.append(m)
        out.append((x[i], y[i], y[i] - max(cols)))
    out.sort(key=lambda t: -t[2])
    return out


def criterion_damping(curves, lo, hi, strong=STRONG_FACTOR):
    """Claim (v): mesh damping strongly lowers the super-harmonic resonance peaks.
    curves: {c_m: (x, y)}; in the band [lo, hi] (below the primary mesh resonances) the
    most prominent peak of each curve (prominence 0 if it has none).  lowers: the prominence
    falls strictly as c_m grows (or is already 0); strongly: at the largest c_m it is at most
    `strong` × that at the smallest.  Holds if both."""
    cs = sorted(curves)
    peak = {}
    for c in cs:
        x, y = curves[c]
        pk = peaks_in_band(list(x), list(y), lo, hi)
        peak[c] = pk[0] if pk else (math.nan, math.nan, 0.0)
    prom = [peak[c][2] for c in cs]
    if prom[0] <= 0:
        return {"peaks": peak, "lowers": None, "strongly": None, "holds": None,
                "reduction": math.nan}
    lowers = all(prom[i + 1] < prom[i] or prom[i] == 0 for i in range(len(prom) - 1))
    reduction = 1.0 - prom[-1] / prom[0]
    strongly = prom[-1] <= strong * prom[0]
    return {"peaks": peak, "lowers": lowers, "strongly": strongly,
            "holds": lowers and strongly, "reduction": reduction}


def window_p2p(t, y, width):
    """p2p of y over consecutive non-overlapping windows of `width` seconds (the whole
    windows only) of a uniformly sampled record: how much a short window's statistic of a
    chaotic response depends on where the window falls."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    k = np.floor((t - t[0]) / width + 1e-9).astype(int)
    n = int((t[-1] - t[0] + (t[1] - t[0])) / width + 1e-9)
    return [float(y[k == i].max() - y[k == i].min()) for i in range(n)]


def where_in(v, lo, hi):
    """'inside', or how far below / above [lo, hi] v lies, in per cent of the near end."""
    if v < lo:
        return "%.1f %% below" % (100 * (lo - v) / lo)
    if v > hi:
        return "%.1f %% above" % (100 * (v - hi) / hi)
    return "inside"


def verdict(h):
    return "not decided" if h is None else ("**holds**" if h else "**does not hold**")


# =========================================================================================
# Reading runs
# =========================================================================================

def read_summary(run_dir):
    path = gsresult.summary_path(run_dir)
    if not os.path.isfile(path):
        raise ReportError("%s: no such file (run the sweeps: make paper)" % path)
    rows = gsresult.read_summary(run_dir)
    for r in rows:
        if r.get("status") != "ok":
            raise ReportError("%s: job %s status %s: %s" % (path, r.get("job"), r.get("status"), r.get("message")))
    return rows


def fnum(r, col):
    try:
        return float(r[col])
    except (KeyError, ValueError):
        raise ReportError("summary column %s: missing or not a number (%r)" % (col, r.get(col)))


def find_row(rows, **axes):
    for r in rows:
        if all(abs(float(r[k]) - float(v)) <= 1e-9 * max(1.0, abs(float(v))) for k, v in axes.items()):
            return r
    raise ReportError("no job with %s" % axes)


def series(run_dir, job):
    path = gsresult.timeseries_path(run_dir, job)
    if not os.path.isfile(path):
        raise ReportError("%s: no such file (keep_timeseries in the spec)" % path)
    return gsresult.load_npy(path)


def f_mesh_of(speed_rpm, teeth=None):
    """MODEL.md §2: ω_m = z_p · 2π n / 60, in Hz (z_p: the default tooth count unless given)."""
    if teeth is None:
        teeth = gsresult.param_default("teeth_pinion")
    return teeth * speed_rpm / 60.0


def spectrum_split(run_dir, job, speed_rpm, col=1):
    """line_energies of column col (1 = y_p, 2 = z_p) of a kept time series."""
    ts = series(run_dir, job)
    dt = float(np.median(np.diff(ts[:, 0])))
    return line_energies(ts[:, col], dt, f_mesh_of(speed_rpm))


def linear_modes(binary, sets=()):
    """The linearised modes (clearances closed, mean stiffness) from `gearsweep params`:
    [(frequency Hz, damping ratio ζ, mesh-resonance speed r/min)]."""
    cmd = [binary, "params"]
    for kv in sets:
        cmd += ["--set", kv]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    modes = []
    for line in out.splitlines():
        if "mesh resonance at" in line and "zeta =" in line:
            f = float(line.split(":", 1)[1].split("Hz")[0])
            z = float(line.split("zeta =")[1].split()[0])
            n = float(line.split("mesh resonance at")[1].split()[0])
            modes.append((f, z, n))
    if not modes:
        raise ReportError("%s printed no linearised modes" % " ".join(cmd))
    return modes


def mesh_resonances(binary):
    """The linearised modes' mesh-resonance speeds."""
    return [m[2] for m in linear_modes(binary)]


# =========================================================================================
# Running
# =========================================================================================

def run_all(binary, build, jobs):
    """Run every spec into build/<spec> (afresh) and the HBM check; return wall times."""
    os.makedirs(build, exist_ok=True)
    # Run a private copy: a `make` elsewhere in the checkout may relink the binary mid-run.
    snap = os.path.join(build, "gearsweep")
    shutil.copy2(binary, snap)
    binary = snap
    times = {}
    runs = [(spec, os.path.join(SPEC_DIR, spec + ".ini")) for spec in RUN_SPECS]
    for spec in AXIAL_SPECS:
        with open(os.path.join(SPEC_DIR, spec + ".ini")) as f:
            text = dynamic_spec_text(f.read())
        path = os.path.join(build, spec + DYNAMIC_SUFFIX + ".ini")
        with open(path, "w") as f:
            f.write(text)
        runs.append((spec + DYNAMIC_SUFFIX, path))
    for spec, spec_path in runs:
        out = os.path.join(build, spec)
        if os.path.isdir(out):
            shutil.rmtree(out)
        cmd = [binary, "run", spec_path, "-o", out, "-j", str(jobs), "--quiet"]
        t0 = time.monotonic()
        p = subprocess.run(cmd, capture_output=True, text=True)
        times[spec] = time.monotonic() - t0
        if p.returncode != 0:
            sys.stderr.write(p.stderr)
            raise RuntimeError("%s failed (exit %d)" % (" ".join(cmd), p.returncode))
        print("paper_report: %-24s %6.1f s" % (spec, times[spec]), file=sys.stderr)
    t0 = time.monotonic()
    for fac in MESH_C_FACTORS:
        out = os.path.join(build, "hbm_c%g" % fac)
        cmd = [binary, "hbm", os.path.join(SPEC_DIR, HBM_SPEC + ".ini"), "--set", "mesh_c=%g" % (MESH_C * fac),
               "-o", out, "--force"]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.stderr.write(p.stderr)
            raise RuntimeError("%s failed (exit %d)" % (" ".join(cmd), p.returncode))
    times[HBM_SPEC] = time.monotonic() - t0
    print("paper_report: %-24s %6.1f s" % (HBM_SPEC, times[HBM_SPEC]), file=sys.stderr)
    with open(os.path.join(build, "runtimes.json"), "w") as f:
        json.dump({"jobs": jobs, "wall_s": times}, f, indent=1)
    return times


# =========================================================================================
# The report
# =========================================================================================

def write_csv(path, rows, cols):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([fmt_csv(r[c]) for c in cols])


def fmt_csv(v):
    if isinstance(v, float):
        return "%.6g" % v
    return "" if v is None else str(v)


def f3(v, nd=3):
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else ("%.*f" % (nd, v))


def g4(v):
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else ("%.4g" % v)


def pct(v):
    return "–" if v is None or not math.isfinite(v) else "%+.1f %%" % (100.0 * v)


def plot_speed_sweep(out, plt, speed_rows):
    """speed_sweep.png: claim (iv), radial and axial p2p over speed at both bearing clearances."""
    fig, axs = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for bb, colr in ((20.0, "C0"), (0.0, "C1")):
        rr = sorted([r for r in speed_rows if float(r["bearing_clearance_um"]) == bb], key=lambda r: float(r["speed_rpm"]))
        n = [float(r["speed_rpm"]) for r in rr]
        for ax, col in zip(axs, ("y_p_p2p_um", "z_p_p2p_um")):
            ax.plot(n, [float(r[col]) for r in rr], "o-", color=colr, ms=3, label="b_b = %g μm" % bb)
    for ax, name in zip(axs, ("radial y_p p2p [μm]", "axial z_p p2p [μm]")):
        ax.axvspan(400, 1200, color="0.9", zorder=0)
        ax.axvspan(3000, 4000, color="0.9", zorder=0)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        ax.legend()
    axs[1].set_yscale("log")
    axs[1].set_xlabel("pinion speed n [r/min]")
    axs[0].set_title("Claim (iv): p2p vs speed, base case (τ = 0.05), 0–3 s from rest, window 2.95–3 s\n"
                     "shaded: the rise (400–1200) and plateau (3000–4000) ranges judged")
    fig.tight_layout()
    p = os.path.join(out, "speed_sweep.png")
    fig.savefig(p, dpi=80)
    plt.close(fig)
    return p


def plot_damping_sweep(out, plt, damp_rows, hbm, n_primary, band):
    """damping_sweep.png: claim (v), the integrator's and the harmonic balance's damping sweeps."""
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    for fac, colr in zip(MESH_C_FACTORS, ("C0", "C1", "C2")):
        c = MESH_C * fac
        rr = sorted([r for r in damp_rows if abs(float(r["mesh_c"]) - c) < 1e-6], key=lambda r: float(r["speed_rpm"]))
        axs[0].plot([float(r["speed_rpm"]) for r in rr], [float(r["y_p_p2p_um"]) for r in rr], "-", color=colr,
                    lw=1, marker=".", ms=3, label="c_m × %g" % fac)
        x, h2, h3 = hbm[fac]
        axs[1].semilogy(x, h2, "-", color=colr, lw=1, label="δ_y 2nd harmonic, c_m × %g" % fac)
        axs[1].semilogy(x, h3, "--", color=colr, lw=1, label="δ_y 3rd harmonic, c_m × %g" % fac)
    for ax in axs:
        ax.axvspan(band[0], band[1], color="0.92", zorder=0)
        for nr in n_primary:
            ax.axvline(nr, color="0.6", lw=0.6, ls=":")
        ax.set_xlabel("pinion speed n [r/min]")
        ax.grid(alpha=0.3)
    axs[0].set_ylabel("y_p p2p [μm]")
    axs[0].set_title("time integration: τ = 0, b_b = 0, 2b = 10 μm", fontsize=10)
    axs[1].set_ylabel("harmonic amplitude of δ_y [μm]")
    axs[1].set_title("harmonic balance: T_at = 0, no clearances, e_r = 10 μm", fontsize=10)
    axs[0].legend(fontsize=8)
    axs[1].legend(fontsize=7, ncol=2)
    fig.suptitle("Claim (v): mesh damping vs the super-harmonic peaks (shaded: the band judged; dotted: "
                 "linear mesh resonances)", fontsize=10)
    fig.tight_layout()
    p = os.path.join(out, "damping_sweep.png")
    fig.savefig(p, dpi=80)
    plt.close(fig)
    return p


def plot_figures(out, plt, speed_rows, damp_rows, hbm, n_primary, band):
    """Figures beyond scripts/plot.py's: the speed sweep and the two damping sweeps."""
    return [plot_speed_sweep(out, plt, speed_rows), plot_damping_sweep(out, plt, damp_rows, hbm, n_primary, band)]


def run_dir(build, spec):
    """The result directory of one spec's run."""
    return os.path.join(build, spec)


# ---- ours beside the paper -----------------------------------------------------------------

def amplitude_table(sums, out):
    """Our p2p beside the paper's amplitude for every published case; writes amplitudes.csv."""
    table = []
    for study, spec, axis, cases, changes in PUBLISHED:
        for value, pr, pa in cases:
            r = find_row(sums[spec], **{axis: value})
            row = amplitude_row(study, axis, value, pr, pa, fnum(r, "y_p_p2p_um"), fnum(r, "z_p_p2p_um"))
            row.update({"changes": changes, "period": r["period"], "regime": r["regime"],
                        "y_p_mean_um": fnum(r, "y_p_mean_um"), "z_p_mean_um": fnum(r, "z_p_mean_um")})
            table.append(row)
    cols = ["study", "axis", "value", "paper_radial_um", "ours_radial_p2p_um", "ours_radial_half_um",
            "ratio_radial_p2p", "ratio_radial_half", "paper_axial_um", "ours_axial_p2p_um",
            "ours_axial_half_um", "ratio_axial_p2p", "ratio_axial_half", "period", "regime",
            "y_p_mean_um", "z_p_mean_um"]
    write_csv(os.path.join(out, "amplitudes.csv"), table, cols)
    return table


def axial_table(sums, sums_dyn, out):
    """Both forms of the cone-angle thrust (MODEL.md §3) for every published case; writes
    axial_force.csv."""
    axial = []
    for study, spec, axis, cases, changes in PUBLISHED:
        for value, pr, pa in cases:
            rs, rd = find_row(sums[spec], **{axis: value}), find_row(sums_dyn[spec], **{axis: value})
            row = axial_row(study, axis, value, pa, fnum(rs, "z_p_p2p_um"), fnum(rd, "z_p_p2p_um"),
                            fnum(rs, "y_p_p2p_um"), fnum(rd, "y_p_p2p_um"))
            row.update({"changes": changes, "period_static": rs["period"], "period_dynamic": rd["period"]})
            axial.append(row)
    write_csv(os.path.join(out, "axial_force.csv"), axial,
              ["study", "axis", "value", "paper_axial_um", "static_p2p_um", "dynamic_p2p_um", "ratio_static",
               "ratio_dynamic", "dynamic_over_static", "radial_dynamic_over_static", "period_static",
               "period_dynamic"])
    return axial


def section_runs(A, build, out, sums, sums_dyn):
    """REPORT.md's opening: how it is made, the specs run, the parameters."""
    A("# Reproducing the seed paper's study (MODEL.md §10)")
    A("")
    A("*Generated by `make paper` (scripts/paper_report.py); do not edit by hand.*")
    A("")
    A("Command: `make paper` — runs every spec of `sweeps/paper/` with `gearsweep run` on all cores into "
      "`%s/` (and `gearsweep hbm sweeps/paper/%s.ini` at three mesh dampings), the five figure "
      "specs once more with `[model] axial_force = dynamic` appended, then writes this "
      "file, its CSVs and PNGs into `%s/`. The results do not depend on the number of threads; "
      "the machine and the run times do not belong in this file (they change from run to run): "
      "`make paper` prints them and writes them to `%s/TIMING.md`." % (build, HBM_SPEC, out, build))
    A("")
    A("| spec | what | jobs |")
    A("|---|---|---|")
    what = {"fig02_03_base": "Figs. 2–3: base case, b_b = 20 and 0 μm",
            "fig04_05_torque_fluct": "Figs. 4–5: τ = 0, 0.05, 0.2 (b_b = 0)",
            "fig06_07_torque": "Figs. 6–7: T_at = 10, 15, 20 N m (τ = 0)",
            "fig08_09_backlash": "Figs. 8–9: 2b = 0, 10, 100 μm (τ = 0)",
            "fig10_11_speed": "Figs. 10–11: n = 900, 1000, 1100 r/min (τ = 0, b_b = 0)",
            "check_periodicity": "claim (i): base case ± clearance, 32-shaft-period window",
            "check_speed": "claim (iv): 400–4000 r/min step 200 × b_b = 20, 0",
            "check_damping": "claim (v): 400–2600 r/min step 20 × c_m × 0.5, 1, 2 (integrator)",
            HBM_SPEC: "claim (v): harmonic balance 400–2600 r/min × c_m × 0.5, 1, 2"}
    for spec in RUN_SPECS + [HBM_SPEC]:
        nj = len(sums[spec]) if spec in sums else 3
        A("| `sweeps/paper/%s.ini` | %s | %d |" % (spec, what[spec], nj))
    for spec in AXIAL_SPECS:
        A("| `%s/%s%s.ini` | the same as `%s.ini` with `axial_force = dynamic` | %d |" % (
            build, spec, DYNAMIC_SUFFIX, spec, len(sums_dyn[spec])))
    A("")
    A("Parameters: MODEL.md §7 defaults (`gearsweep params`) except where a study changes them: "
      "n = 1000 r/min, T_at = 10 N m, τ = 0.05, e_r = 20 μm, 2b = 10 μm, b_b = 20 μm, "
      "k̄_m = 3.69e8 N/m, ε_k = 0.15 (harmonic), c_m = 2595.6 N s/m. Protocol of every "
      "figure case: the paper's — from rest, 0–3 s, statistics over 2.95–3.00 s (`[run]` "
      "defaults, written out in each spec); solver: adaptive Cash–Karp 5(4), rtol 1e-8 with "
      "the absolute tolerance of each coordinate scaled from the problem (README, Integration).")
    A("")


def section_caveats(A):
    """What keeps our numbers from meeting the paper's exactly (MODEL.md §7, §8)."""
    A("## Caveats (MODEL.md)")
    A("")
    A("- The paper's mesh stiffness is not published; k̄_m = 3.69e8 N/m and ε_k = 0.15 are "
      "MODEL.md's choices (ISO 6336-1 estimate), so the paper's numbers are not expected to be "
      "met exactly. Nothing here is tuned to match them.")
    A("- The base case is chaotic with these defaults (MODEL.md §8): the p2p over a 50 ms "
      "window is itself random — MODEL.md quotes y_p p2p anywhere in 31.4–34.0 μm depending on "
      "where the window falls, and correct solvers at different tolerances differ by a few "
      "per cent. Only periodic cases can agree exactly.")
    A("- Below 1200 r/min the 50 ms window is shorter than one shaft period (60 ms at "
      "1000 r/min), so with τ > 0 even a periodic response's statistics depend on where the "
      "window falls in the torque cycle.")
    A("- With b_b > 0 the axial pair floats between its bearing clearances: axial means (z_p, "
      "z_g) depend on the initial state (here: rest at q = 0) and may differ by up to b_b "
      "between runs that start differently; their p2p does not (MODEL.md §6).")
    A("- \"Amplitude\" in the paper is ambiguous: both p2p and half p2p are shown below.")
    A("")


def case_label(row):
    """A published case as REPORT.md's tables name it: "base", or the varied key's symbol and value."""
    if row["study"] == "Fig. 2":
        return "base"
    unit = AXIS_UNIT[row["axis"]]
    return "%s = %g%s" % (AXIS_SYMBOL[row["axis"]], row["value"], (" " + unit) if unit else "")


def section_amplitudes(A, table, axial):
    """Ours beside the paper's: the amplitude table and what the ratios say."""
    A("## Ours beside the paper's")
    A("")
    A("Pinion radial (y_p) and axial (z_p) displacement, μm; ratio = ours / paper. "
      "CSV: [amplitudes.csv](amplitudes.csv).")
    A("")
    A("| study | case | paper radial | ours p2p | ours ½p2p | ratio p2p | ratio ½p2p | paper axial | ours p2p | ours ½p2p | ratio p2p | ratio ½p2p | our period | regime |")
    A("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for t in table:
        case = case_label(t)
        A("| %s | %s | %g | %s | %s | %s | %s | %g | %s | %s | %s | %s | %s | %s |" % (
            t["study"], case, t["paper_radial_um"], f3(t["ours_radial_p2p_um"]), f3(t["ours_radial_half_um"]),
            f3(t["ratio_radial_p2p"], 2), f3(t["ratio_radial_half"], 2), t["paper_axial_um"],
            f3(t["ours_axial_p2p_um"], 4), f3(t["ours_axial_half_um"], 4), f3(t["ratio_axial_p2p"], 3),
            f3(t["ratio_axial_half"], 3), t["period"] or "– (window < shaft period)", t["regime"]))
    A("")
    rr = [t["ratio_radial_p2p"] for t in table]
    ar_ours = [t["ours_axial_p2p_um"] / t["ours_radial_p2p_um"] for t in table]
    ar_pub = [t["paper_axial_um"] / t["paper_radial_um"] for t in table]
    xs = [a["ratio_static"] for a in axial]
    xd = [a["ratio_dynamic"] for a in axial]
    ar_dyn = [a["dynamic_p2p_um"] / t["ours_radial_p2p_um"] for a, t in zip(axial, table)]
    A("Radial: our p2p is %.2f–%.2f × the paper's value (half p2p: %.2f–%.2f ×), so the paper's "
      "radial \"amplitude\" reads as p2p and is reproduced to the right order. Axial, with the "
      "axial mesh deflection as the paper writes it (MODEL.md §5: δ_z subtracts the transmission "
      "error's axial part e_z) and MODEL.md's default thrust (`axial_force = static`, the paper's "
      "F_a from the input torque): our p2p is %.2f–%.2f × the paper's (%.1f–%.1f × smaller); our "
      "axial/radial p2p ratio is %.3f–%.3f, the paper's %.3f–%.3f. With the thrust from the "
      "dynamic tooth force (`axial_force = dynamic`, MODEL.md §3) it is %.2f–%.2f × the paper's "
      "(axial/radial %.3f–%.3f). Both forms side by side, and which cases they reproduce, in the "
      "next section. Reported, not tuned."
      % (min(rr), max(rr), min(rr) / 2, max(rr) / 2, min(xs), max(xs), 1 / max(xs), 1 / min(xs),
         min(ar_ours), max(ar_ours), min(ar_pub), max(ar_pub), min(xd), max(xd),
         min(ar_dyn), max(ar_dyn)))
    A("")


def same_point_pairs(table):
    """Rows of the amplitude table for the operating points that two studies share (T_at = 10 N m,
    τ = 0 of Figs. 6–7 and 2b = 10 μm of Figs. 8–9; τ = 0 of Figs. 4–5 and n = 1000 of Figs. 10–11):
    ours must agree exactly (deterministic runs), the paper's may not."""
    dup = []
    for (sa, va), (sb, vb) in (((2, 10), (3, 10)), ((1, 0), (4, 1000))):
        ra = next(t for t in table if t["study"] == PUBLISHED[sa][0] and t["value"] == va)
        rb = next(t for t in table if t["study"] == PUBLISHED[sb][0] and t["value"] == vb)
        dup.append((ra, rb))
    return dup


def rise_words(vals):
    """How a sequence changes from step to step, in words."""
    steps = [vals[i + 1] - vals[i] for i in range(len(vals) - 1)]
    return "rises at every step" if all(v > 0 for v in steps) else (
        "falls at every step" if all(v < 0 for v in steps) else "does not change monotonically")


def section_axial_trends(A, axial):
    """The axial p2p over speed (Figs. 10–11) and torque fluctuation (Figs. 4–5) in the
    paper and in both forms of the thrust."""
    sp = [a for a in axial if a["axis"] == "speed_rpm"]
    tf = [a for a in axial if a["axis"] == "torque_fluct"]
    trend = []
    for name, key in (("paper", "paper_axial_um"), ("static", "static_p2p_um"), ("dynamic", "dynamic_p2p_um")):
        v = [a[key] for a in sp]
        trend.append("%s %s (%s, %s from %g to %g r/min)" % (
            name, " / ".join("%.3g" % x for x in v), rise_words(v), pct(relative_increase(v[0], v[-1])),
            sp[0]["value"], sp[-1]["value"]))
    A("Speed (Figs. 10–11, τ = 0, b_b = 0), axial p2p at %s r/min: %s." % (
        " / ".join("%g" % a["value"] for a in sp), "; ".join(trend)))
    A("")
    t0 = next(a for a in tf if a["value"] == 0)
    t2 = next(a for a in tf if a["value"] == 0.2)
    A("Torque fluctuation (Figs. 4–5, b_b = 0), relative increase of the axial p2p from τ = 0 to "
      "0.2: paper %s, static %s, dynamic %s (claim (iii) below judges the static form)." % (
          pct(relative_increase(t0["paper_axial_um"], t2["paper_axial_um"])),
          pct(relative_increase(t0["static_p2p_um"], t2["static_p2p_um"])),
          pct(relative_increase(t0["dynamic_p2p_um"], t2["dynamic_p2p_um"]))))
    A("")


def span(vals):
    """min–max of a list as "a–b" (one value: "a"), or "–" for none."""
    if not vals:
        return "–"
    lo, hi = min(vals), max(vals)
    return "%.2f" % lo if "%.2f" % lo == "%.2f" % hi else "%.2f–%.2f" % (lo, hi)


def axial_summary(axial):
    """One line for the summary: which axial cases each form reproduces, and the base case."""
    parts = []
    for form in ("static", "dynamic"):
        hit = [a for a in axial if axial_reproduced(a["ratio_" + form])]
        parts.append("`%s` %d of %d cases (ours / paper %s)" % (
            form, len(hit), len(axial), span([a["ratio_" + form] for a in axial])))
    base = next(a for a in axial if a["axis"] == "bearing_clearance_um")
    return ("axial amplitude within × %g of the paper's: %s; the base case %.2f × (static), %.2f × (dynamic) — "
            "**not reproduced**" % (AXIAL_MATCH_FACTOR, "; ".join(parts), base["ratio_static"], base["ratio_dynamic"]))


def section_axial_reproduced(A, table, axial):
    """What the two thrust forms reproduce of the paper's axial values, and what they leave
    unexplained: the cases with bearing clearance (the base case among them) and the torque
    fluctuation's effect."""
    A("**What is reproduced.** A case counts as reproduced when our z_p p2p is within a factor "
      "%g of the paper's value (the radial p2p above is %s × the paper's)." % (
          AXIAL_MATCH_FACTOR, span([t["ratio_radial_p2p"] for t in table])))
    A("")
    A("| group | cases | static / paper | dynamic / paper | reproduced (static, dynamic) |")
    A("|---|---|---|---|---|")
    groups = [("b_b = 0, τ = 0", lambda a: not has_bearing_clearance(a) and
               not (a["axis"] == "torque_fluct" and a["value"] > 0)),
              ("b_b = 0, τ > 0", lambda a: a["axis"] == "torque_fluct" and a["value"] > 0),
              ("b_b = 20 μm (the base case and Figs. 6–9)", has_bearing_clearance)]
    for name, member in groups:
        rows = [a for a in axial if member(a)]
        A("| %s | %s | %s | %s | %d, %d of %d |" % (
            name, ", ".join("%s %s" % (r["study"], case_label(r)) for r in rows),
            span([r["ratio_static"] for r in rows]), span([r["ratio_dynamic"] for r in rows]),
            sum(axial_reproduced(r["ratio_static"]) for r in rows),
            sum(axial_reproduced(r["ratio_dynamic"]) for r in rows), len(rows)))
    A("")
    base = next(a for a in axial if a["axis"] == "bearing_clearance_um")
    tf = [a for a in axial if a["axis"] == "torque_fluct"]
    t0 = next(a for a in tf if a["value"] == 0)
    t2 = next(a for a in tf if a["value"] == 0.2)
    A("**What is not.** The base case (Fig. 2) is %.2f × the paper's with the static thrust and "
      "%.2f × with the dynamic one: short with either. The gap sits where the paper's axial values "
      "grow and ours grow less: (1) the bearing clearance — the paper's z_p \"amplitude\" at the "
      "base case is %.2f × its value without bearing clearance (Figs. 4–5, τ = 0.05), ours %.2f × "
      "(static) and %.2f × (dynamic); (2) the torque fluctuation — from τ = 0 to 0.2 (b_b = 0) the "
      "paper's rises %s, ours %s (static) and %s (dynamic). Neither larger effect follows from "
      "the model as the paper states it (MODEL.md §3–6); the one input the paper leaves out, "
      "its mesh stiffness (MODEL.md §7 estimates it), sets the axial mesh spring k_m sin β as "
      "well as the transverse one, and is not tuned here." % (
          base["ratio_static"], base["ratio_dynamic"], clearance_gain(axial, "paper_axial_um"),
          clearance_gain(axial, "static_p2p_um"), clearance_gain(axial, "dynamic_p2p_um"),
          pct(relative_increase(t0["paper_axial_um"], t2["paper_axial_um"])),
          pct(relative_increase(t0["static_p2p_um"], t2["static_p2p_um"])),
          pct(relative_increase(t0["dynamic_p2p_um"], t2["dynamic_p2p_um"]))))
    A("")


def section_axial(A, build, table, axial):
    """The axial question: the static and the dynamic cone-angle thrust side by side, and the
    operating points that two studies share."""
    dup = same_point_pairs(table)
    A("### The axial question: the cone-angle thrust from the input torque or from the tooth force")
    A("")
    A("MODEL.md §3 gives two forms of the axial force of the cone angle: `static` (the default, "
      "the paper's formula as written) F_a = (2 T_p(t)/d_p) tan α_n sin δ / cos β, from the input "
      "torque, nearly constant; `dynamic` F_a = F_y(t) cos α_t tan α_n sin δ / cos β, the axial "
      "component of the instantaneous tooth force F_y of §5 (stiffness and damping). They are "
      "the same force in the static limit. The figure specs are run a second time with "
      "`[model] axial_force = dynamic` appended (`%s/<spec>%s.ini`); everything else the same. "
      "Pinion axial z_p p2p, μm; CSV: [axial_force.csv](axial_force.csv)." % (build, DYNAMIC_SUFFIX))
    A("")
    A("| study | case | paper axial | static p2p | static / paper | dynamic p2p | dynamic / paper | dynamic / static | y_p p2p dynamic / static | period static, dynamic |")
    A("|---|---|---|---|---|---|---|---|---|---|")
    for a in axial:
        case = case_label(a)
        A("| %s | %s | %g | %s | %s | %s | %s | %s | %s | %s, %s |" % (
            a["study"], case, a["paper_axial_um"], f3(a["static_p2p_um"], 4), f3(a["ratio_static"], 3),
            f3(a["dynamic_p2p_um"], 4), f3(a["ratio_dynamic"], 3), f3(a["dynamic_over_static"], 1),
            f3(a["radial_dynamic_over_static"], 6), a["period_static"] or "–", a["period_dynamic"] or "–"))
    A("")
    section_axial_trends(A, axial)
    section_axial_reproduced(A, table, axial)
    rad = [abs(a["radial_dynamic_over_static"] - 1) for a in axial]
    rad_per = [abs(a["radial_dynamic_over_static"] - 1) for a in axial if period_rank(a["period_static"]) not in
               (None, math.inf)]
    A("The transverse motion does not depend on the form of F_a (one-way coupling, MODEL.md §5): "
      "the dynamic runs' radial y_p p2p is within %s of the static runs' on the cases with a "
      "detected period (the adaptive steps differ, so the two agree to the solver's accuracy) "
      "and within %s over all cases (the chaotic ones differ by their window scatter)."
      % ("%.1e" % max(rad_per) if rad_per else "–", "%.1e" % max(rad)))
    A("")
    for ra_, rb_ in dup:
        same = ra_["ours_radial_p2p_um"] == rb_["ours_radial_p2p_um"] and ra_["ours_axial_p2p_um"] == rb_["ours_axial_p2p_um"]
        A("- Same operating point in two studies (%s %s = %g and %s %s = %g): ours %s (%s / %s μm); "
          "the paper's %g / %g and %g / %g." % (
              ra_["study"], AXIS_SYMBOL[ra_["axis"]], ra_["value"], rb_["study"], AXIS_SYMBOL[rb_["axis"]],
              rb_["value"], "identical" if same else "DIFFER", f3(ra_["ours_radial_p2p_um"]),
              f3(ra_["ours_axial_p2p_um"], 4), ra_["paper_radial_um"], ra_["paper_axial_um"],
              rb_["paper_radial_um"], rb_["paper_axial_um"]))
    A("")


def section_window_spread(A, build, sums, table, out):
    """How much the 50 ms window matters on the chaotic base case; writes window_spread.csv."""
    per = sums["check_periodicity"]
    spread_rows = []
    for bb in (20, 0):
        r = find_row(per, bearing_clearance_um=bb)
        ts = series(run_dir(build, "check_periodicity"), r["job"])
        for col, coord in ((1, "y_p"), (2, "z_p")):
            w = window_p2p(ts[:, 0], ts[:, col] * 1e6, 0.05)
            spread_rows.append({"b_b_um": bb, "coord": coord, "windows": len(w), "min_um": min(w),
                                "median_um": float(np.median(w)), "max_um": max(w), "period": r["period"]})
    write_csv(os.path.join(out, "window_spread.csv"), spread_rows,
              ["b_b_um", "coord", "period", "windows", "min_um", "median_um", "max_um"])
    A("How much the 50 ms window matters: p2p over each of the consecutive 50 ms windows of "
      "the long run (`check_periodicity`, 3.00–4.92 s, sampled 64 × per mesh period), beside "
      "the paper's value. CSV: [window_spread.csv](window_spread.csv).")
    A("")
    A("| b_b [μm] | coord | our period | windows | p2p min | median | max [μm] | paper (base / Figs. 4–5 τ = 0.05) |")
    A("|---|---|---|---|---|---|---|---|")
    pub_of = {(20, "y_p"): 30.975, (20, "z_p"): 6.865, (0, "y_p"): 8.111, (0, "z_p"): 1.064}
    for w in spread_rows:
        A("| %g | %s | %s | %d | %.3f | %.3f | %.3f | %g |" % (w["b_b_um"], w["coord"], w["period"], w["windows"],
                                                             w["min_um"], w["median_um"], w["max_um"],
                                                             pub_of[(w["b_b_um"], w["coord"])]))
    A("")
    A("Base case: our y_p p2p %s μm lies %s MODEL.md §8's range 31.4–34.0 μm for a 50 ms window of "
      "this chaotic response; the paper's %g μm lies %s the range of our 50 ms windows above "
      "(%.3f–%.3f μm)." % (f3(table[0]["ours_radial_p2p_um"]),
                           "inside" if 31.4 <= table[0]["ours_radial_p2p_um"] <= 34.0 else "OUTSIDE",
                           PUBLISHED[0][3][0][1], where_in(PUBLISHED[0][3][0][1], spread_rows[0]["min_um"],
                                                           spread_rows[0]["max_um"]),
                           spread_rows[0]["min_um"], spread_rows[0]["max_um"]))
    A("")


def section_figs02_03(A):
    """plot.py's time histories and spectra of the base case with and without clearance."""
    A("### Figs. 2–3: the base case with and without bearing clearance")
    A("")
    A("| b_b = 20 μm (the paper's Fig. 2 case) | b_b = 0 |")
    A("|---|---|")
    A("| ![time history, b_b = 20](fig02_03_time_bb20.png) | ![time history, b_b = 0](fig02_03_time_bb0.png) |")
    A("| ![spectrum, b_b = 20](fig02_03_spectrum_bb20.png) | ![spectrum, b_b = 0](fig02_03_spectrum_bb0.png) |")
    A("")


# ---- the paper's claims: each writes its CSV and its REPORT.md section and returns its summary line

def periodicity_pair(hc_rows, pairs, label, window, d_with, r_with, d_without, r_without, speed):
    """One case with and without bearing clearance: the spectral split of y_p and z_p of both
    runs into hc_rows (harmonic_content.csv) and their comparison into pairs (criterion_periodic)."""
    sw = spectrum_split(d_with, r_with["job"], speed)
    so = spectrum_split(d_without, r_without["job"], speed)
    zw = spectrum_split(d_with, r_with["job"], speed, col=2)
    zo = spectrum_split(d_without, r_without["job"], speed, col=2)
    for bb, r, s, z in ((20, r_with, sw, zw), (0, r_without, so, zo)):
        hc_rows.append({"case": label, "window": window, "b_b_um": bb, "period": r["period"],
                        "y_p_low": s["low"], "y_p_fundamental": s["fundamental"], "y_p_super": s["super"],
                        "y_p_off": s["off"], "y_p_harmonic_content": s["harmonic_content"],
                        "y_p_super_ratio": s["super_ratio"], "z_p_off": z["off"],
                        "z_p_super_ratio": z["super_ratio"], "z_p_harmonic_content": z["harmonic_content"],
                        "regime": r["regime"]})
    pairs.append({"label": label, "window": window, "period_with": r_with["period"],
                  "period_without": r_without["period"], "off_with": sw["off"], "off_without": so["off"],
                  "sup_with": sw["super_ratio"], "sup_without": so["super_ratio"]})


def harmonic_content(build, sums, out):
    """The three cases of claim (i) with and without clearance; writes harmonic_content.csv and
    returns its rows, the pairs and the criterion."""
    hc_rows = []
    pairs = []
    base = sums["fig02_03_base"]
    per = sums["check_periodicity"]
    base_dir, per_dir = run_dir(build, "fig02_03_base"), run_dir(build, "check_periodicity")
    periodicity_pair(hc_rows, pairs, "base case (τ = 0.05)", "2.95–3.00 s (paper)",
                     base_dir, find_row(base, bearing_clearance_um=20), base_dir, find_row(base, bearing_clearance_um=0),
                     1000.0)
    periodicity_pair(hc_rows, pairs, "base case (τ = 0.05)", "32 shaft periods after 3 s",
                     per_dir, find_row(per, bearing_clearance_um=20), per_dir, find_row(per, bearing_clearance_um=0),
                     1000.0)
    periodicity_pair(hc_rows, pairs, "τ = 0 (Figs. 6–7 vs 10–11 at 1000 r/min)", "2.95–3.00 s (paper)",
                     run_dir(build, "fig06_07_torque"), find_row(sums["fig06_07_torque"], torque_Nm=10),
                     run_dir(build, "fig10_11_speed"), find_row(sums["fig10_11_speed"], speed_rpm=1000), 1000.0)
    crit_i = criterion_periodic(pairs)
    write_csv(os.path.join(out, "harmonic_content.csv"), hc_rows,
              ["case", "window", "b_b_um", "period", "regime", "y_p_low", "y_p_fundamental", "y_p_super", "y_p_off",
               "y_p_harmonic_content", "y_p_super_ratio", "z_p_off", "z_p_super_ratio", "z_p_harmonic_content"])
    return hc_rows, pairs, crit_i


def claim_periodic(A, build, sums, out):
    """(i) Without bearing clearance the response is more periodic, with weaker harmonics."""
    hc_rows, pairs, crit_i = harmonic_content(build, sums, out)
    summary_lines = []
    A("### (i) With b_b = 0 the response is more periodic and its spectrum has weaker harmonics — %s"
      % verdict(crit_i["holds"]))
    A("")
    A("Measures, on y_p. *Period*: the engine's detected period of the stroboscopic map "
      "(`period` in summary.csv: number of distinct Poincaré points, or `aperiodic`; empty when "
      "the window holds too few samples — with τ = 0.05 the strobe is the 60 ms shaft period, "
      "longer than the paper's window, hence the long-window run). *Spectrum*: the mean "
      "removed, Hann window, FFT power split into mesh-order lines |f/f_m − k| ≤ %g: slow "
      "(k = 0), mesh line (k = 1), super-harmonic lines (k ≥ 2) and off-line (everything else: "
      "sub-/inter-harmonics, broadband), each as a fraction of the total. "
      "*More periodic*: every pair with a determined period has a finite period without "
      "clearance and a longer one (or aperiodic) with it, and every pair has a smaller "
      "off-line fraction without clearance. *Weaker harmonics*: every pair has a smaller "
      "super-harmonic ratio S = (k ≥ 2 lines)/(k = 1 line) without clearance. "
      "CSV: [harmonic_content.csv](harmonic_content.csv)." % LINE_HALF_WIDTH)
    A("")
    A("| case | window | b_b [μm] | period | regime | slow | mesh line | super-harm. | off-line | S (y_p) | off-line (z_p) | S (z_p) |")
    A("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for h in hc_rows:
        A("| %s | %s | %g | %s | %s | %.3f | %.3f | %.3f | **%.3f** | **%.3f** | %.3f | %.3f |" % (
            h["case"], h["window"], h["b_b_um"], h["period"] or "–", h["regime"], h["y_p_low"], h["y_p_fundamental"],
            h["y_p_super"], h["y_p_off"], h["y_p_super_ratio"], h["z_p_off"], h["z_p_super_ratio"]))
    A("")
    A("More periodic without clearance: %s. Weaker harmonics without clearance: %s." % (
        verdict(crit_i["more_periodic"]), verdict(crit_i["weaker_harmonics"])))
    A("")
    if crit_i["more_periodic"] and not crit_i["weaker_harmonics"]:
        A("Without bearing clearance the response locks to the mesh period (no off-line energy) "
          "but, with double-sided tooth impacts, carries *stronger* mesh harmonics than the "
          "aperiodic single-sided-impact response with clearance, whose extra energy is "
          "broadband. The paper's \"weaker harmonics\" holds only if read as \"fewer "
          "off-line components\".")
        A("")
    summary_lines.append("(i) b_b = 0 more periodic: %s, weaker harmonics: %s — %s" % (
        verdict(crit_i["more_periodic"]), verdict(crit_i["weaker_harmonics"]),
        "; ".join("%s, %s: period %s → %s, off-line %.3f → %.3f, S %.3f → %.3f" % (
            p["label"], p["window"], p["period_with"] or "–", p["period_without"] or "–", p["off_with"], p["off_without"],
            p["sup_with"], p["sup_without"]) for p in pairs)))
    return summary_lines[0]


def claim_shift(A, sums, out):
    """(ii) The bearing clearance shifts the equilibrium by about b_b."""
    base = sums["fig02_03_base"]
    speed = sums["check_speed"]
    shift_rows = []
    for label, rw, ro in (("base case, 1000 r/min", find_row(base, bearing_clearance_um=20),
                           find_row(base, bearing_clearance_um=0)),
                          ("400 r/min (no impacts)", find_row(speed, speed_rpm=400, bearing_clearance_um=20),
                           find_row(speed, speed_rpm=400, bearing_clearance_um=0)),
                          ("4000 r/min", find_row(speed, speed_rpm=4000, bearing_clearance_um=20),
                           find_row(speed, speed_rpm=4000, bearing_clearance_um=0))):
        for coord in ("y_p", "y_g"):
            c = criterion_shift(fnum(rw, coord + "_mean_um"), fnum(ro, coord + "_mean_um"), 20.0)
            shift_rows.append({"case": label, "coord": coord, "mean_with_um": fnum(rw, coord + "_mean_um"),
                               "mean_without_um": fnum(ro, coord + "_mean_um"), "shift_um": c["shift"],
                               "shift_over_b_b": c["ratio"], "holds": c["holds"]})
    write_csv(os.path.join(out, "equilibrium_shift.csv"), shift_rows,
              ["case", "coord", "mean_with_um", "mean_without_um", "shift_um", "shift_over_b_b", "holds"])
    crit_ii_base = shift_rows[0]["holds"]
    summary_lines = []
    A("### (ii) The bearing clearance shifts the equilibrium by about b_b — at the base case %s for the pinion y_p "
      "(%.2f b_b), %s for the ring y_g (%.2f b_b)" % (verdict(crit_ii_base), shift_rows[0]["shift_over_b_b"],
                                                     verdict(shift_rows[1]["holds"]), shift_rows[1]["shift_over_b_b"]))
    A("")
    A("Measure: the window mean of y_p (and y_g) with b_b = 20 μm minus that with b_b = 0, "
      "same everything else; criterion |shift|/b_b within 1 ± %g. (Radial means only: axial "
      "means depend on the initial state, MODEL.md §6.) CSV: "
      "[equilibrium_shift.csv](equilibrium_shift.csv)." % SHIFT_TOL)
    A("")
    A("| case | coord | mean, b_b = 20 [μm] | mean, b_b = 0 [μm] | shift [μm] | shift / b_b | within 1 ± %g |" % SHIFT_TOL)
    A("|---|---|---|---|---|---|---|")
    for s in shift_rows:
        A("| %s | %s | %.3f | %.3f | %.3f | %.3f | %s |" % (s["case"], s["coord"], s["mean_with_um"], s["mean_without_um"],
                                                          s["shift_um"], s["shift_over_b_b"], "yes" if s["holds"] else "no"))
    A("")
    A("The shift equals b_b where the response is small and the pinion rests on one side of its "
      "clearance (400 r/min); at the base case the pinion bounces across the clearance and the "
      "mean moves by only part of b_b.")
    A("")
    summary_lines.append("(ii) equilibrium shift ≈ b_b: at the base case %s for y_p (shift %.2f μm = %.2f b_b), "
                         "%s for y_g (%.2f b_b); at 400 r/min (no impacts) y_p %.2f b_b, at 4000 r/min %.2f b_b" % (
                             verdict(crit_ii_base), shift_rows[0]["shift_um"], shift_rows[0]["shift_over_b_b"],
                             verdict(shift_rows[1]["holds"]), shift_rows[1]["shift_over_b_b"],
                             shift_rows[2]["shift_over_b_b"], shift_rows[4]["shift_over_b_b"]))
    return summary_lines[0]


def claim_fluct(A, sums, sums_dyn):
    """(iii) Torque fluctuation raises the axial amplitude more than the radial."""
    tf = sums["fig04_05_torque_fluct"]
    r0, r2 = find_row(tf, torque_fluct=0), find_row(tf, torque_fluct=0.2)
    crit_iii = criterion_fluct(fnum(r0, "y_p_p2p_um"), fnum(r2, "y_p_p2p_um"), fnum(r0, "z_p_p2p_um"), fnum(r2, "z_p_p2p_um"))
    pub_iii = criterion_fluct(8.053, 8.475, 0.960, 1.419)
    tfd = sums_dyn["fig04_05_torque_fluct"]
    r0d, r2d = find_row(tfd, torque_fluct=0), find_row(tfd, torque_fluct=0.2)
    crit_iii_dyn = criterion_fluct(fnum(r0d, "y_p_p2p_um"), fnum(r2d, "y_p_p2p_um"), fnum(r0d, "z_p_p2p_um"),
                                   fnum(r2d, "z_p_p2p_um"))
    summary_lines = []
    A("### (iii) τ raises the axial amplitude more than the radial — %s" % verdict(crit_iii["holds"]))
    A("")
    A("Measure: relative increase of p2p from τ = 0 to τ = 0.2 (b_b = 0, Figs. 4–5 cases); "
      "criterion: axial increase > radial increase, and > 0.")
    A("")
    A("| | radial y_p | axial z_p |")
    A("|---|---|---|")
    A("| ours: p2p at τ = 0 → 0.2 [μm] | %.3f → %.3f | %.4f → %.4f |" % (
        fnum(r0, "y_p_p2p_um"), fnum(r2, "y_p_p2p_um"), fnum(r0, "z_p_p2p_um"), fnum(r2, "z_p_p2p_um")))
    A("| ours: relative increase | %s | %s |" % (pct(crit_iii["radial_increase"]), pct(crit_iii["axial_increase"])))
    A("| paper: relative increase | %s | %s |" % (pct(pub_iii["radial_increase"]), pct(pub_iii["axial_increase"])))
    A("| ours, `axial_force = dynamic`: p2p at τ = 0 → 0.2 [μm] | %.3f → %.3f | %.4f → %.4f |" % (
        fnum(r0d, "y_p_p2p_um"), fnum(r2d, "y_p_p2p_um"), fnum(r0d, "z_p_p2p_um"), fnum(r2d, "z_p_p2p_um")))
    A("| ours, `axial_force = dynamic`: relative increase | %s | %s — %s |" % (
        pct(crit_iii_dyn["radial_increase"]), pct(crit_iii_dyn["axial_increase"]), verdict(crit_iii_dyn["holds"])))
    A("")
    summary_lines.append("(iii) τ raises axial more than radial: %s (τ 0 → 0.2: radial %s, axial %s; paper %s, %s; "
                         "with axial_force = dynamic %s: axial %s)" % (
        verdict(crit_iii["holds"]), pct(crit_iii["radial_increase"]), pct(crit_iii["axial_increase"]),
        pct(pub_iii["radial_increase"]), pct(pub_iii["axial_increase"]), verdict(crit_iii_dyn["holds"]),
        pct(crit_iii_dyn["axial_increase"])))
    return summary_lines[0]


def claim_speed(A, sums, out):
    """(iv) The amplitude rises with speed over 400–1200 r/min and levels off over 3000–4000."""
    speed = sums["check_speed"]
    crit_iv = {}
    speed_csv = []
    for bb in (20.0, 0.0):
        rr = [r for r in speed if float(r["bearing_clearance_um"]) == bb]
        for coord in ("y_p", "z_p"):
            crit_iv[(bb, coord)] = criterion_speed([fnum(r, "speed_rpm") for r in rr], [fnum(r, coord + "_p2p_um") for r in rr])
    for r in speed:
        speed_csv.append({k: r[k] for k in ("speed_rpm", "bearing_clearance_um", "y_p_p2p_um", "z_p_p2p_um",
                                              "y_p_mean_um", "regime", "f_dom_order")})
    write_csv(os.path.join(out, "speed_sweep.csv"), speed_csv, list(speed_csv[0].keys()))
    summary_lines = []
    hold_iv = crit_iv[(20.0, "y_p")]["holds"]
    A("### (iv) Amplitude rises with speed from 400 to 1200 r/min and levels off between 3000 and 4000 r/min — %s at the base case"
      % verdict(hold_iv))
    A("")
    A("Measure: p2p over the paper's window at 400–4000 r/min in steps of 200 (base case, "
      "τ = 0.05, from rest each). *Rises*: p2p(1200) ≥ %g × p2p(400) and no step down of more "
      "than %g %% (the 50 ms window's scatter of a chaotic p2p is ±4 %%, MODEL.md §8). *Levels "
      "off*: (max − min)/mean of p2p over the six speeds 3000–4000 r/min ≤ %g %%. "
      "CSV: [speed_sweep.csv](speed_sweep.csv)." % (RISE_MIN_RATIO, 100 * RISE_DROP_TOL, 100 * LEVEL_SPREAD_TOL))
    A("")
    A("| b_b [μm] | coord | p2p(1200)/p2p(400) | worst step down | rises | spread 3000–4000 | levels off | claim |")
    A("|---|---|---|---|---|---|---|---|")
    for (bb, coord), c in crit_iv.items():
        A("| %g | %s | %.2f | %s | %s | %.1f %% | %s | %s |" % (bb, coord, c["rise_ratio"], "%.1f %%" % (100 * c["worst_drop"]),
                                                           "yes" if c["rises"] else "no", 100 * c["plateau_spread"],
                                                           "yes" if c["levels_off"] else "no", verdict(c["holds"])))
    A("")
    A("![p2p vs speed](speed_sweep.png)")
    A("")
    summary_lines.append("(iv) rise 400–1200, level 3000–4000: " + "; ".join(
        "b_b = %g %s: ratio %.1f, drop %.0f %%, spread %.0f %% → %s" % (bb, coord, c["rise_ratio"], 100 * c["worst_drop"],
                                                                    100 * c["plateau_spread"], verdict(c["holds"]))
        for (bb, coord), c in crit_iv.items()))
    return summary_lines[0]


def hbm_curves(build):
    """The harmonic-balance frequency responses at the three mesh dampings: speed and the
    2nd and 3rd harmonic amplitudes of δ_y, per factor of c_m."""
    hbm = {}
    for fac in MESH_C_FACTORS:
        d = os.path.join(build, "hbm_c%g" % fac)
        if not os.path.isfile(os.path.join(d, "frf.csv")):
            raise ReportError("%s: no such file" % os.path.join(d, "frf.csv"))
        rr = gsresult.read_frf(d)
        hbm[fac] = ([float(r["speed_rpm"]) for r in rr], [float(r["delta_y_h2_um"]) for r in rr],
                    [float(r["delta_y_h3_um"]) for r in rr])
    return hbm


def damping_peaks(binary, build, sums, out):
    """The super-harmonic peaks of the integrator's and the harmonic balance's damping sweeps
    in the band below the lowest linear mesh resonance; writes damping_peaks.csv."""
    n_primary = mesh_resonances(binary)
    n_primary = [v for v in n_primary if v <= 2600]
    band = (400.0, 0.95 * min(n_primary))
    damp = sums["check_damping"]
    curves_run = {}
    for fac in MESH_C_FACTORS:
        rr = sorted([r for r in damp if abs(float(r["mesh_c"]) - MESH_C * fac) < 1e-6], key=lambda r: float(r["speed_rpm"]))
        curves_run[fac] = ([float(r["speed_rpm"]) for r in rr], [float(r["y_p_p2p_um"]) for r in rr])
    crit_v_run = criterion_damping(curves_run, *band)
    hbm = hbm_curves(build)
    crit_v_h2 = criterion_damping({f: (hbm[f][0], hbm[f][1]) for f in MESH_C_FACTORS}, *band)
    crit_v_h3 = criterion_damping({f: (hbm[f][0], hbm[f][2]) for f in MESH_C_FACTORS}, *band)
    prim_run = {f: max(curves_run[f][1]) for f in MESH_C_FACTORS}
    zetas = {f: linear_modes(binary, ["mesh_c=%g" % (MESH_C * f)]) for f in MESH_C_FACTORS}
    damp_csv = []
    for name, cr in (("run: y_p p2p (τ = 0, b_b = 0, 2b = 10 μm)", crit_v_run),
                     ("hbm: δ_y 2nd harmonic (HBM case)", crit_v_h2), ("hbm: δ_y 3rd harmonic (HBM case)", crit_v_h3)):
        for fac in MESH_C_FACTORS:
            x, y, pr = cr["peaks"][fac]
            damp_csv.append({"measure": name, "mesh_c_factor": fac, "peak_speed_rpm": x, "peak_um": y,
                             "prominence_um": pr})
    write_csv(os.path.join(out, "damping_peaks.csv"), damp_csv,
              ["measure", "mesh_c_factor", "peak_speed_rpm", "peak_um", "prominence_um"])
    return {"n_primary": n_primary, "band": band, "damp": damp, "hbm": hbm, "run": crit_v_run, "h2": crit_v_h2,
            "h3": crit_v_h3, "prim_run": prim_run, "zetas": zetas}


def section_damping_modes(A, zetas, crit_v_run, crit_v_h2):
    """Why the linear peaks hardly move: the linearised modes' damping ratios at the three mesh
    dampings, and the mode each super-harmonic peak belongs to."""
    A("Why the linear peaks hardly move: the damping ratios of the linearised modes "
      "(`gearsweep params --set mesh_c=…`) at c_m × 0.5 / 1 / 2 —")
    A("")
    A("| mode | f [Hz] | mesh resonance [r/min] | ζ at c_m × 0.5 | × 1 | × 2 |")
    A("|---|---|---|---|---|---|")
    for i, m in enumerate(zetas[1.0]):
        A("| %d | %.1f | %.1f | %s |" % (i + 1, m[0], m[2], " | ".join("%.4f" % zetas[f][i][1] for f in MESH_C_FACTORS)))
    A("")
    def nearest(xp):
        return min(((abs(xp - m[2] / k), i + 1, k, m[2] / k) for i, m in enumerate(zetas[1.0]) for k in (2, 3)))
    for name, cr in (("integrator", crit_v_run), ("HBM", crit_v_h2)):
        xp = cr["peaks"][1.0][0]
        if math.isfinite(xp):
            _, mi, k, nk = nearest(xp)
            A("- The %s peak at %.0f r/min is nearest to 1/%d of mode %d's mesh resonance (%.0f r/min): "
              "consistent with an order-%d super-harmonic resonance of mode %d (ζ %s at c_m × 0.5 / 1 / 2)." % (
                  name, xp, k, mi, nk, k, mi, " / ".join("%.4f" % zetas[f][mi - 1][1] for f in MESH_C_FACTORS)))
    A("")
    A("Mode 1's damping ratio changes by only %.1f %% over the 4× range of c_m: its damping "
      "comes almost entirely from the bearing dampers. Mesh damping mainly damps the high "
      "mode %d (ζ %.3f → %.3f)." % (100 * (zetas[2.0][0][1] / zetas[0.5][0][1] - 1), len(zetas[1.0]),
                                      zetas[0.5][-1][1], zetas[2.0][-1][1]))
    A("")


def damping_table(measures, factors=MESH_C_FACTORS):
    """The Markdown table of criterion_damping's results: one row per (name, result) of
    measures, the most prominent peak at each factor of c_m, the prominences, the verdicts."""
    lines = ["| measure | peak at c_m × 0.5 | × 1 | × 2 | prominence × 0.5 → × 1 → × 2 | reduction | lowers | strongly |",
             "|---|---|---|---|---|---|---|---|"]
    for name, cr in measures:
        pk = cr["peaks"]
        loc = ["%s μm at %s r/min" % (g4(pk[f][1]), "%.0f" % pk[f][0] if math.isfinite(pk[f][0]) else "–")
               if math.isfinite(pk[f][0]) else "no peak" for f in factors]
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s |" % (
            name, loc[0], loc[1], loc[2], " → ".join(g4(pk[f][2]) for f in factors),
            "%.0f %%" % (100 * cr["reduction"]) if math.isfinite(cr["reduction"]) else "–",
            "–" if cr["lowers"] is None else ("yes" if cr["lowers"] else "no"),
            "–" if cr["strongly"] is None else ("yes" if cr["strongly"] else "no")))
    return lines


def claim_damping(A, binary, build, sums, out):
    """(v) Mesh damping lowers the super-harmonic resonance peaks strongly.  Returns the summary
    line and the curves plot_figures draws."""
    dv = damping_peaks(binary, build, sums, out)
    n_primary, band, prim_run = dv["n_primary"], dv["band"], dv["prim_run"]
    crit_v_run, crit_v_h2, crit_v_h3 = dv["run"], dv["h2"], dv["h3"]
    summary_lines = []
    A("### (v) Mesh damping strongly lowers the super-harmonic resonance peaks — see below")
    A("")
    A("Measure: frequency sweeps at c_m × 0.5, 1, 2; in the band %.0f–%.0f r/min (below 0.95 × "
      "the lowest linearised mesh resonance, %.0f r/min, where a peak can only be a "
      "super-harmonic one) the most prominent local maximum and its prominence (height above "
      "the higher of the two valleys that separate it from higher ground, within the band). "
      "*Lowers*: prominence falls as c_m grows; *strongly*: at 2 c_m it is ≤ %g × that at "
      "0.5 c_m. Two systems: the time integrator on the base case with backlash but τ = 0, "
      "b_b = 0 (y_p p2p, transient = auto, 64-mesh-period window), and harmonic balance on the "
      "paper's HBM case (T_at = 0, no clearances, e_r = 10 μm: a parametrically excited linear "
      "system; 2nd and 3rd harmonic amplitudes of δ_y). "
      "CSV: [damping_peaks.csv](damping_peaks.csv)."
      % (band[0], band[1], min(n_primary), STRONG_FACTOR))
    A("")
    for line in damping_table((("integrator: y_p p2p", crit_v_run), ("HBM: δ_y 2nd harmonic", crit_v_h2),
                               ("HBM: δ_y 3rd harmonic", crit_v_h3))):
        A(line)
    A("")
    A("For scale, the primary resonance peak of y_p p2p (integrator): %s μm at c_m × 0.5, 1, 2."
      % " / ".join("%.1f" % prim_run[f] for f in MESH_C_FACTORS))
    A("")
    section_damping_modes(A, dv["zetas"], crit_v_run, crit_v_h2)
    A("Verdict: with backlash (integrator) %s; in the HBM case %s (2nd harmonic) and %s (3rd)."
      % (verdict(crit_v_run["holds"]), verdict(crit_v_h2["holds"]), verdict(crit_v_h3["holds"])))
    A("")
    A("![damping sweeps](damping_sweep.png)")
    A("")
    summary_lines.append("(v) damping lowers super-harmonic peaks strongly: integrator %s (prominence reduction %s); "
                         "HBM 2nd harmonic %s (%s), 3rd %s (%s)" % (
                             verdict(crit_v_run["holds"]), "%.0f %%" % (100 * crit_v_run["reduction"]),
                             verdict(crit_v_h2["holds"]), "%.0f %%" % (100 * crit_v_h2["reduction"]),
                             verdict(crit_v_h3["holds"]), "%.0f %%" % (100 * crit_v_h3["reduction"])))
    return summary_lines[0], dv


def report_figures(build, out, plt, sums, curves):
    """The PNGs of REPORT.md: plot.py's time histories and spectra of Figs. 2–3 and
    plot_figures' speed and damping sweeps."""
    figs = []
    plot = [sys.executable, os.path.join(ROOT, "scripts", "plot.py")]
    for job, tag in ((0, "bb20"), (1, "bb0")):
        for kind in ("time", "spectrum"):
            p = os.path.join(out, "fig02_03_%s_%s.png" % (kind, tag))
            subprocess.run(plot + [kind, run_dir(build, "fig02_03_base"), "--job", str(job), "-o", p, "--dpi", "80"],
                           check=True, capture_output=True)
            figs.append(p)
    figs += plot_figures(out, plt, sums["check_speed"], curves["damp"], curves["hbm"], curves["n_primary"],
                         curves["band"])
    return figs


def write_timing(build, times, jobs, t_start, fresh, sums, sums_dyn):
    """build/TIMING.md: the machine and the wall times, which change from run to run and so
    stay out of REPORT.md; its summary line goes to stderr."""
    total = sum(times.values()) if times else math.nan
    analysis = time.monotonic() - t_start if t_start is not None else math.nan
    T = ["# Run times of `make paper`", "",
         "Machine: %d cores (`os.cpu_count()`), %s; runs with `-j %d`. Simulations: **%.1f s** wall "
         "in all; this run of the report itself (spectra, criteria, figures) %.1f s%s." % (
             os.cpu_count() or 0, platform.machine(), jobs, total, analysis,
             "" if fresh else " (with --skip-runs: the run times are those recorded)"),
         "", "| spec | jobs | wall [s] |", "|---|---|---|"]
    for spec in RUN_SPECS + [HBM_SPEC]:
        nj = len(sums[spec]) if spec in sums else 3
        T.append("| `sweeps/paper/%s.ini` | %d | %s |" % (spec, nj, f3(times.get(spec, math.nan), 1)))
    for spec in AXIAL_SPECS:
        T.append("| `%s/%s%s.ini` | %d | %s |" % (build, spec, DYNAMIC_SUFFIX, len(sums_dyn[spec]),
                                                f3(times.get(spec + DYNAMIC_SUFFIX, math.nan), 1)))
    with open(os.path.join(build, "TIMING.md"), "w") as f:
        f.write("\n".join(T) + "\n")
    for line in T[2:3]:
        print("paper_report: " + line.replace("**", ""), file=sys.stderr)


def report(binary, build, out, times, jobs, t_start=None, fresh=True):
    """REPORT.md with its CSVs and PNGs in out, from the runs in build; returns its path."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(out, exist_ok=True)
    sums = {spec: read_summary(run_dir(build, spec)) for spec in RUN_SPECS}
    sums_dyn = {spec: read_summary(run_dir(build, spec + DYNAMIC_SUFFIX)) for spec in AXIAL_SPECS}
    table = amplitude_table(sums, out)
    axial = axial_table(sums, sums_dyn, out)
    L = []
    A = L.append
    section_runs(A, build, out, sums, sums_dyn)
    section_caveats(A)
    section_amplitudes(A, table, axial)
    section_axial(A, build, table, axial)
    section_window_spread(A, build, sums, table, out)
    section_figs02_03(A)
    A("## The paper's claims, checked")
    A("")
    summary_lines = [claim_periodic(A, build, sums, out), claim_shift(A, sums, out), claim_fluct(A, sums, sums_dyn),
                     claim_speed(A, sums, out)]
    summary_v, curves = claim_damping(A, binary, build, sums, out)
    summary_lines.append(summary_v)
    summary_lines.append(axial_summary(axial))
    A("## Summary of the claims")
    A("")
    for s in summary_lines:
        A("- " + s)
    A("")
    report_figures(build, out, plt, sums, curves)
    with open(os.path.join(out, "REPORT.md"), "w") as f:
        f.write("\n".join(L))
    write_timing(build, times, jobs, t_start, fresh, sums, sums_dyn)
    for s in summary_lines:
        print("paper_report: " + s.replace("**", ""), file=sys.stderr)
    return os.path.join(out, "REPORT.md")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="paper_report.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=os.path.join("build", "gearsweep"))
    ap.add_argument("--build", default=os.path.join("build", "paper"))
    ap.add_argument("--out", default=os.path.join("results", "paper"))
    ap.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--skip-runs", action="store_true", help="report from the runs already in --build")
    a = ap.parse_args(argv)
    if np is None:
        print("paper_report.py: numpy is not installed (scripts/install_deps.sh plot)", file=sys.stderr)
        return 3
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("paper_report.py: matplotlib is not installed (scripts/install_deps.sh plot)", file=sys.stderr)
        return 3
    os.chdir(ROOT)
    try:
        if a.skip_runs:
            path = os.path.join(a.build, "runtimes.json")
            if not os.path.isfile(path):
                raise ReportError("%s: no such file (run make paper once without --skip-runs)" % path)
            with open(path) as f:
                rec = json.load(f)
            times, a.jobs = rec["wall_s"], rec["jobs"]
            a.bin = os.path.join(a.build, "gearsweep")      # the copy the runs used
            t_start = time.monotonic()
        else:
            if not os.access(a.bin, os.X_OK):
                raise ReportError("%s: not built (make)" % a.bin)
            times = run_all(a.bin, a.build, a.jobs)
            a.bin = os.path.join(a.build, "gearsweep")
            t_start = time.monotonic()
        fresh = not a.skip_runs
        print(report(a.bin, a.build, a.out, times, a.jobs, t_start, fresh))
    except ReportError as e:
        print("paper_report.py: %s" % e, file=sys.stderr)
        return 2
    except (RuntimeError, subprocess.CalledProcessError, OSError) as e:
        print("paper_report.py: %s" % e, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
