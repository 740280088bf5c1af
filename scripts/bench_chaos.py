"""bench_chaos.py RUNDIR CSV — the analysis of `scripts/bench_sweep.sh --chaos`.

RUNDIR holds runs.csv (config, rep, wall_s, cpu_s, load1) and the run directories
CONFIG_rR of the 73-speed thinning of sweeps/speed.ini:
  l0, l1, l10   transient = auto with lyapunov = 0, 1, 10
  reference     transient = fixed, 40 common periods of transient, a 64-period window,
                lyapunov = 1 (run once)
  baseline, baseline_l1   (optional) speed.ini with lyapunov = 0 and 1 run by another build
                (--baseline)
Writes CSV (metric, value, unit, target, met, detail) and prints it:
  - the CPU-time ratios l1 / l0 and l10 / l0 (medians over the repeats; target l1 ≤ 1.6);
  - the -j 2 wall time of l1 and its projection to the 3601 jobs of speed.ini (wall × 3601 / 73;
    target ≤ 300 s; on a shared machine the wall time follows the load more than the code);
    with a baseline, the CPU-time ratios l0 / baseline and l1 / baseline (the wall-time ones
    beside them) and the projection scaled by the CPU ratio from the baseline's 12.2 s on 2
    idle cores (FIXED_BASELINE_S; target ≤ 300 s);
  - with a baseline, also the CPU-time ratio l1 / baseline_l1: the exponents and the verdict
    against the other build's (target ≤ 1.1);
  - label agreement with the reference: `period` and `dynamics` both equal (target ≥ 98 %),
    the speeds that differ listed;
  - on the speeds both call chaotic, the 5–95 % spread of the Poincaré samples of y_p
    against the reference's: the median of the ratios over those speeds (target within
    10 %), and the ratio at the median speed itself.
"""
import csv
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gsresult  # noqa: E402

FULL_JOBS = 3601
FIXED_BASELINE_S = 12.2   # speed.ini's 73-speed thinning before the verdict, 2 idle cores (issue text)


def spreads(run_dir):
    import numpy as np
    pc = gsresult.load_poincare(run_dir)
    names = gsresult.poincare_names(run_dir, pc.shape[1])
    jcol, ycol = names.index("job"), names.index("y_p")
    out = {}
    for j in np.unique(pc[:, jcol]).astype(int):
        y = pc[pc[:, jcol] == j, ycol]
        out[j] = (float(np.quantile(y, 0.95) - np.quantile(y, 0.05)), len(y))
    return out


def main():
    rundir, out = sys.argv[1], sys.argv[2]
    runs = gsresult.read_csv(os.path.join(rundir, "runs.csv"))
    by = {}
    for r in runs:
        by.setdefault(r["config"], []).append(r)
    med = lambda c, key: statistics.median(float(r[key]) for r in by[c])
    rows = []

    def add(metric, value, unit, target="", met="", detail=""):
        rows.append(dict(metric=metric, value=value, unit=unit, target=target, met=met, detail=detail))

    cpu0 = med("l0", "cpu_s")
    for c, target in (("l1", 1.6), ("l10", None)):
        if c in by:
            ratio = med(c, "cpu_s") / cpu0
            add("cpu_ratio_%s_over_l0" % c, "%.3f" % ratio, "", target or "", "" if target is None else
                str(ratio <= target).lower(), "CPU %.1f s against %.1f s (medians of %d)" % (med(c, "cpu_s"), cpu0,
                                                                                           len(by[c])))
    for c in ("l0", "l1"):
        w = med(c, "wall_s")
        proj = w * FULL_JOBS / 73
        add("wall_j2_%s" % c, "%.2f" % w, "s", "", "", "load1 %.2f" % med(c, "load1"))
        add("projected_3601_%s" % c, "%.0f" % proj, "s", 300 if c == "l1" else "",
            str(proj <= 300).lower() if c == "l1" else "", "wall × 3601 / 73 on 2 cores")
    if "baseline" in by:
        wb = med("baseline", "wall_s")
        cb = med("baseline", "cpu_s")
        for c in ("l0", "l1"):
            ratio = med(c, "cpu_s") / cb
            proj = ratio * FIXED_BASELINE_S * FULL_JOBS / 73
            add("cpu_ratio_%s_over_baseline" % c, "%.3f" % ratio, "", "", "",
                "CPU %.1f s against %.1f s (medians); wall ratio %.3f (%.1f s against %.1f s)"
                % (med(c, "cpu_s"), cb, med(c, "wall_s") / wb, med(c, "wall_s"), wb))
            add("projected_3601_idle_%s" % c, "%.0f" % proj, "s", 300 if c == "l1" else "",
                str(proj <= 300).lower() if c == "l1" else "",
                "CPU ratio × %.1f s × 3601 / 73 (the baseline's 10.1 min on 2 idle cores)" % FIXED_BASELINE_S)
    if "baseline_l1" in by:
        ratio = med("l1", "cpu_s") / med("baseline_l1", "cpu_s")
        add("cpu_ratio_l1_over_baseline_l1", "%.3f" % ratio, "", 1.1, str(ratio <= 1.1).lower(),
            "CPU %.1f s against %.1f s (medians of %d); wall ratio %.3f"
            % (med("l1", "cpu_s"), med("baseline_l1", "cpu_s"), len(by["l1"]),
               med("l1", "wall_s") / med("baseline_l1", "wall_s")))
    ref_dir = os.path.join(rundir, "reference_r0")
    l1_dir = os.path.join(rundir, "l1_r0")
    ref = {r["job"]: r for r in gsresult.read_summary(ref_dir)}
    new = {r["job"]: r for r in gsresult.read_summary(l1_dir)}
    same, differ = 0, []
    for j, r in new.items():
        a, b = (r["period"], r["dynamics"]), (ref[j]["period"], ref[j]["dynamics"])
        if a == b:
            same += 1
        else:
            differ.append("%s r/min %s/%s vs %s/%s" % (r["speed_rpm"], a[0], a[1], b[0], b[1]))
    frac = same / len(new)
    add("labels_equal", "%.3f" % frac, "", 0.98, str(frac >= 0.98).lower(),
        "%d of %d; differ: %s" % (same, len(new), "; ".join(differ) or "none"))
    s_new, s_ref = spreads(l1_dir), spreads(ref_dir)
    chaotic = sorted(int(j) for j, r in new.items() if r["dynamics"] == "chaotic" and ref[j]["dynamics"] == "chaotic")
    if chaotic:
        ratios = sorted((s_new[j][0] / s_ref[j][0], j) for j in chaotic if s_ref[j][0] > 0)
        mid = chaotic[len(chaotic) // 2]
        r_mid = s_new[mid][0] / s_ref[mid][0]
        r_med = statistics.median(x for x, _ in ratios)
        add("spread_ratio_median", "%.3f" % r_med, "", "0.9–1.1", str(abs(r_med - 1) <= 0.1).lower(),
            "median over %d speeds both call chaotic; %d vs %d points; range %.3f–%.3f"
            % (len(chaotic), s_new[mid][1], s_ref[mid][1], ratios[0][0], ratios[-1][0]))
        add("spread_ratio_at_median_speed", "%.3f" % r_mid, "", "", "",
            "at %s r/min, the median of those speeds" % new[str(mid)]["speed_rpm"])
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print("%-28s %10s %-2s target %-8s met %-5s %s" % (r["metric"], r["value"], r["unit"], r["target"], r["met"],
                                                           r["detail"]))


if __name__ == "__main__":
    main()
