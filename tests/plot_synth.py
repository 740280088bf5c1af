#!/usr/bin/python3
"""plot_synth.py — synthetic `gearsweep run` directories for tests/test_plot.sh.

Usage: plot_synth.py SWEEP1_DIR SWEEP2_DIR [SWEEP1B_DIR [SWEEP3_DIR]]

SWEEP1: one axis (speed_rpm 400–1000 step 50), continuation = both: an up and a down chain,
        period 1 below 700 r/min and 2 above on the up branch, 1 up to 750 on the down branch
        (a hysteresis the diagram must show in two colours), one failed job.  Laid out as the
        sweep engine (src/sweep.c) writes it: up and down rows share the job id, `direction`
        sits before `status`, poincare.npy has a 15th column direction (+1 up, −1 down) named
        by the manifest's poincare_columns, time series timeseries_<job>_<direction>.npy
        (kept: job 3 up and down, job 10 up).
SWEEP1B: the same sweep in the other layout the plots read: distinct job ids per branch (0–12
        up, 13–25 down), `direction` as the last column, 14-column poincare.npy,
        timeseries_<job>.npy (kept: 3 and 20).
SWEEP2: two axes on a grid (speed_rpm × bearing_clearance_um, 6 × 4), periods 1, 2, 3, 4,
        aperiodic, one not determined (empty) and one failed job.
SWEEP3: two unevenly spaced axes on a grid (speed_rpm 500, 600, 800, 1200 × backlash_um 0,
        5, 20), with lyapunov = 2's columns (lyap_1, lyap_2, lyap_1_err, dynamics): every
        class of the dynamics map — periodic with periods 1 and 2, quasiperiodic, chaotic,
        undetermined — and one failed job; λ₁ of both signs; f_dom_order empty throughout.

Files follow sweeps/README.md ("What a run writes"): summary.csv (job, axes, status, the sim columns, period, f_dom_order,
transient_s[, direction]), poincare.npy (job, k, t, 10 states, delta_y), manifest.json,
timeseries_<job>.npy (t, 10 states, delta_y, F_y).  The time series are sums of sines at
known mesh orders so that the spectrum check in plot_selftest.py knows the answer.
"""
import csv
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
import gsresult  # noqa: E402  (the key table: the default tooth count plot.py falls back to)

OBS = ["y_p", "z_p", "y_g", "z_g", "x", "delta_y"]
STATS = ["mean", "min", "max", "p2p", "rms"]
SIM_COLS = ["%s_%s_um" % (o, s) for o in OBS for s in STATS] + ["force_ratio", "regime", "steps", "rhs_evals"]
TEETH = gsresult.param_default("teeth_pinion")  # the default z_p: the runs give no tooth count

# Known lines of the synthetic time series: (mesh order, amplitude in μm) of y_p.
LINES_Y_P = [(1.0, 6.0), (2.0, 1.5), (0.5, 0.75)]


def time_series(speed_rpm, n_periods=32, per_period=64):
    """t, y_p z_p y_g z_g x, their velocities, delta_y, F_y — y_p carries LINES_Y_P exactly
    (whole number of every line's period in the window, so no leakage)."""
    f_m = TEETH * speed_rpm / 60.0
    n = n_periods * per_period
    t = 1.0 + np.arange(n) / (per_period * f_m)
    a = np.zeros((n, 13))
    a[:, 0] = t
    w = 2 * np.pi * f_m
    for order, amp in LINES_Y_P:
        a[:, 1] += amp * 1e-6 * np.sin(order * w * t)
        a[:, 6] += amp * 1e-6 * order * w * np.cos(order * w * t)
    for c, scale in ((2, 0.2), (3, -0.5), (4, 0.1), (5, 1.3)):
        a[:, c] = scale * 1e-6 * np.sin(w * t + c) - 3e-6
        a[:, c + 5] = scale * 1e-6 * w * np.cos(w * t + c)
    a[:, 11] = a[:, 1] - a[:, 3] + a[:, 5]
    a[:, 12] = 190.0 + 50 * np.sin(w * t)
    return a


def summary_row(rng, amp_um):
    vals = []
    for o in OBS:
        mean = rng.normal(0, 5)
        p2p = amp_um * (1.0 if o in ("y_p", "y_g", "x", "delta_y") else 0.2)
        vals += [mean, mean - p2p / 2, mean + p2p / 2, p2p, np.hypot(mean, p2p / 2.8)]
    return ["%.10g" % v for v in vals] + ["%.6g" % (1 + amp_um / 20), "single_sided", "1000", "8000"]


def write_sweep(d, axes, rows, poincare, manifest, series, engine_layout=True):
    os.makedirs(d, exist_ok=True)
    extra = ["period", "f_dom_order", "transient_s"]
    has_dir = any("direction" in r for r in rows)
    if engine_layout:
        header = ["job"] + axes + (["direction"] if has_dir else []) + ["status"] + SIM_COLS + extra + ["message"]
    else:
        header = ["job"] + axes + ["status"] + SIM_COLS + extra + (["direction"] if has_dir else [])
    with open(os.path.join(d, "summary.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")  # quotes a message holding a comma, as src/sweep.c does
        w.writerow(header)
        for r in rows:
            w.writerow([r[h] for h in header])
    width = 15 if engine_layout and has_dir else 14
    np.save(os.path.join(d, "poincare.npy"), np.array(poincare, dtype=np.float64).reshape(-1, 15)[:, :width])
    with open(os.path.join(d, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    for name, ts in series.items():
        np.save(os.path.join(d, "timeseries_%s.npy" % name), ts)


def state_row(job, k, t, y_p_um, z_p_um, direction=0.0):
    s = np.zeros(15)
    s[14] = direction
    s[0], s[1], s[2] = job, k, t
    s[3], s[4] = y_p_um * 1e-6, z_p_um * 1e-6
    s[5], s[7] = -0.5 * y_p_um * 1e-6, 1.2 * y_p_um * 1e-6
    s[8] = 0.01 * np.cos(k)  # v_y_p
    s[13] = s[3] - s[5] + s[7]
    return s


def sweep1(d, engine_layout=True):
    rng = np.random.default_rng(1)
    speeds = np.arange(400, 1001, 50)
    rows, pc = [], []
    job = 0
    for direction, order in (("up", speeds), ("down", speeds[::-1])):
        for n in order:
            if engine_layout:  # one job id per speed, shared by both branches
                job = int(np.nonzero(speeds == n)[0][0])
            period = 2 if (n > 700 if direction == "up" else n > 750) else 1
            amp = 5 + 0.02 * (n - 400)
            r = {"job": job, "speed_rpm": "%g" % n, "status": "ok", "direction": direction,
                 "period": period, "f_dom_order": "1", "transient_s": "0.05", "message": ""}
            vals = summary_row(rng, amp)
            if job == 2 and direction == "up":
                r["status"] = "solver_error"
                vals = [""] * len(vals)
                r["period"] = r["f_dom_order"] = r["transient_s"] = ""
            r.update(dict(zip(SIM_COLS, vals)))
            rows.append(r)
            if r["status"] == "ok":
                for k in range(16):
                    y = -amp + (0.3 * amp * (-1) ** k if period == 2 else 0.0)
                    pc.append(state_row(job, k, 1 + k / (TEETH * n / 60), y, 0.1 * y,
                                        1.0 if direction == "up" else -1.0))
            job += 1
    if engine_layout:
        rows.sort(key=lambda r: (r["job"], r["direction"] != "up"))
        pc.sort(key=lambda s: (s[0], -s[14], s[1]))
        speed = {(r["job"], r["direction"]): float(r["speed_rpm"]) for r in rows}
        series = {"%d_%s" % k: time_series(speed[k]) for k in ((3, "up"), (3, "down"), (10, "up"))}
    else:
        speed = {r["job"]: float(r["speed_rpm"]) for r in rows}
        series = {str(j): time_series(speed[j]) for j in (3, 20)}
    manifest = {"spec": "[model]\nbearing_clearance_um = 0\ntorque_fluct = 0 ; paper Fig. 10\n"
                        "[sweep]\nspeed_rpm = 400:1000:50\n[run]\ncontinuation = both\n",
                "version": "synthetic"}
    if engine_layout:
        manifest["poincare_columns"] = ["job", "k", "t", "y_p", "z_p", "y_g", "z_g", "x", "v_y_p", "v_z_p",
                                        "v_y_g", "v_z_g", "v_x", "delta_y", "direction"]
    write_sweep(d, ["speed_rpm"], rows, pc, manifest, series, engine_layout)


def sweep2(d):
    rng = np.random.default_rng(2)
    speeds = [500, 600, 700, 800, 900, 1000]
    clear = [0, 10, 20, 40]
    rows, pc = [], []
    job = 0
    for n in speeds:            # grid: first axis varies slowest
        for b in clear:
            period = 1 + (job % 4)
            r = {"job": job, "speed_rpm": n, "bearing_clearance_um": b, "status": "ok",
                 "period": period, "f_dom_order": "1", "transient_s": "0.02", "message": ""}
            if job == 5:
                r["period"] = "aperiodic"
            if job == 9:
                r["period"] = ""
            vals = summary_row(rng, 4 + 0.01 * n + 0.2 * b)
            if job == 14:
                r["status"] = "step_limit"
                vals = [""] * len(vals)
                r["period"] = ""
                r["message"] = "max_steps: step limit 100000000 reached, at t = 0.1"  # quoted: has a comma
            r.update(dict(zip(SIM_COLS, vals)))
            rows.append(r)
            if r["status"] == "ok":
                p = period if r["period"] not in ("aperiodic", "") else 1
                for k in range(12):
                    y = -10 + 2 * (k % p) + (rng.normal() if r["period"] == "aperiodic" else 0)
                    pc.append(state_row(job, k, 1 + k / (TEETH * n / 60), y, 0.2 * y))
            job += 1
    manifest = {"spec": "[model]\ntorque_Nm = 15\n[sweep]\nspeed_rpm = 500:1000:100\n"
                        "bearing_clearance_um = 0, 10, 20, 40\n",
                "axes": {"speed_rpm": speeds, "bearing_clearance_um": clear}}
    write_sweep(d, ["speed_rpm", "bearing_clearance_um"], rows, pc, manifest, {"0": time_series(500.0)})


def sweep3(d):
    speeds = [500, 600, 800, 1200]
    backlash = [0, 5, 20]
    # (dynamics, period, λ₁) per job, speed slowest
    kinds = [("periodic", 1, -480.0), ("periodic", 1, -470.0), ("periodic", 2, -120.0),
             ("periodic", 2, -60.0), ("quasiperiodic", "aperiodic", -1.5), ("undetermined", "", -310.0),
             ("chaotic", "aperiodic", 240.0), ("chaotic", "aperiodic", 310.0), ("failed", "", 0.0),
             ("chaotic", "aperiodic", 95.0), ("quasiperiodic", "aperiodic", 0.8), ("periodic", 1, -500.0)]
    rng = np.random.default_rng(3)
    rows, pc = [], []
    job = 0
    for n in speeds:
        for b in backlash:
            dyn, period, lam = kinds[job]
            r = {"job": job, "speed_rpm": n, "backlash_um": b, "status": "ok", "period": period,
                 "f_dom_order": "", "transient_s": "0.1", "lyap_1": "%.6g" % lam, "lyap_2": "%.6g" % (lam - 300),
                 "lyap_1_err": "%.3g" % (0.05 * abs(lam) + 0.5), "dynamics": dyn, "message": ""}
            vals = summary_row(rng, 4 + 0.01 * n + 0.1 * b)
            if dyn == "failed":
                r.update(status="solver_error", period="", lyap_1="", lyap_2="", lyap_1_err="", dynamics="",
                         message="a solver error")
                vals = [""] * len(vals)
            r.update(dict(zip(SIM_COLS, vals)))
            rows.append(r)
            if r["status"] == "ok":
                for k in range(12):
                    pc.append(state_row(job, k, 1 + k / (TEETH * n / 60), -10 + (k % 2 if period == 2 else 0), 1.0))
            job += 1
    os.makedirs(d, exist_ok=True)
    header = (["job", "speed_rpm", "backlash_um", "status"] + SIM_COLS +
              ["period", "f_dom_order", "transient_s", "lyap_1", "lyap_2", "lyap_1_err", "dynamics", "message"])
    with open(os.path.join(d, "summary.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow([r[h] for h in header])
    np.save(os.path.join(d, "poincare.npy"), np.array(pc, dtype=np.float64).reshape(-1, 15)[:, :14])
    with open(os.path.join(d, "manifest.json"), "w") as f:
        json.dump({"spec": "[sweep]\nspeed_rpm = 500, 600, 800, 1200\nbacklash_um = 0, 5, 20\n[run]\nlyapunov = 2\n",
                   "axes": {"speed_rpm": speeds, "backlash_um": backlash}}, f, indent=1)


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4, 5):
        sys.exit("usage: plot_synth.py SWEEP1_DIR SWEEP2_DIR [SWEEP1B_DIR [SWEEP3_DIR]]")
    sweep1(sys.argv[1])
    sweep2(sys.argv[2])
    if len(sys.argv) >= 4:
        sweep1(sys.argv[3], engine_layout=False)
    if len(sys.argv) == 5:
        sweep3(sys.argv[4])
