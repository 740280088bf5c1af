"""bench_sweep.py RUNDIR CSV — the analysis half of scripts/bench_sweep.sh (the sweep benchmark).

RUNDIR holds runs.csv (one line per `gearsweep run`: config, threads, rep, wall_s, cpu_s,
load averages, md5 of summary.csv) and the run directories CONFIG_jJ_rR.  Writes CSV (one
row per figure: metric, config, threads, jobs, reps, value, unit, target, met, load1, detail)
and prints the same as a table.  Standard library only; numpy is used if present to read the
end of each job's window from poincare.npy (the simulated time a job integrates).
"""
import csv
import os
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gsresult  # noqa: E402  (scripts/gsresult.py: the shared reader of result directories)

FULL_JOBS = 3601          # sweeps/speed.ini: 400:4000:1
T_END_FIXED = 3.0         # the paper protocol integrates 0–3 s (MODEL.md §7, run protocol) ...
RECORD_FROM_FIXED = 2.95  # ... and records from 2.95 s: its transient is 2.95 s


def med(xs):
    return statistics.median(xs)


def main():
    rundir, out = sys.argv[1], sys.argv[2]
    runs = gsresult.read_csv(os.path.join(rundir, "runs.csv"))
    by = {}
    for r in runs:
        by.setdefault((r["config"], int(r["threads"])), []).append(r)
    reps = max(len(v) for v in by.values())
    rows = []
    problems = []

    def add(metric, config, threads, jobs, value, unit, detail="", target="", met="", load=""):
        rows.append(dict(metric=metric, config=config, threads=threads, jobs=jobs, reps=reps,
                         value=value, unit=unit, target=target, met=met, load1=load, detail=detail))

    def rundirs(config, threads):
        return [os.path.join(rundir, "%s_j%d_r%s" % (config, threads, r["rep"])) for r in by[(config, threads)]]

    def wall(config, threads):
        return med([float(r["wall_s"]) for r in by[(config, threads)]])

    def load(config, threads):
        return "%.2f" % med([float(r["load1"]) for r in by[(config, threads)]])

    # the summaries must not depend on -j or on the repeat (the runner is deterministic, sweep.c)
    for config in sorted({c for c, _ in by}):
        sums = {r["summary_md5"] for (c, _), v in by.items() if c == config for r in v}
        if len(sums) != 1:
            problems.append("%s: summary.csv differs between runs (%d versions)" % (config, len(sums)))

    njobs = len(gsresult.read_summary(rundirs("overnight", 1)[0]))

    # wall time, CPU time and jobs/s of every run configuration
    for (config, threads), v in sorted(by.items()):
        walls = sorted(float(r["wall_s"]) for r in v)
        cpus = [float(r["cpu_s"]) for r in v]
        w = med(walls)
        add("wall", config, threads, njobs, "%.2f" % w, "s",
            "runs %s; CPU %.1f s (median), CPU/(wall*threads) = %.2f"
            % (" ".join("%.2f" % x for x in walls), med(cpus), med(cpus) / (w * threads)),
            load=load(config, threads))
        add("jobs_per_s", config, threads, njobs, "%.3f" % (njobs / w), "1/s", load=load(config, threads))

    # parallel efficiency t1 / (2 t2), overall and paired within each repeat
    t1, t2 = wall("overnight", 1), wall("overnight", 2)
    eff = t1 / (2 * t2)
    w1 = {r["rep"]: float(r["wall_s"]) for r in by[("overnight", 1)]}
    paired = [w1[r["rep"]] / (2 * float(r["wall_s"])) for r in by[("overnight", 2)] if r["rep"] in w1]
    add("parallel_efficiency", "overnight", "1 vs 2", njobs, "%.3f" % eff, "",
        "t1/(2 t2) of the medians; per repeat %s" % " ".join("%.3f" % x for x in paired),
        ">= 0.9", "yes" if eff >= 0.9 else "no", load("overnight", 2))

    # The machine is shared and the noise only ever slows a run down, so the fastest repeat
    # is the better estimate of the unloaded time: the same ratio from the minima.  (CPU
    # time is no way out: under contention it grows too.)  The schedule itself: busy time of the
    # two threads from timing.csv / (2 x the busier one) = the idle tail of dynamic scheduling.
    m1 = min(float(r["wall_s"]) for r in by[("overnight", 1)])
    m2 = min(float(r["wall_s"]) for r in by[("overnight", 2)])
    add("parallel_efficiency_min", "overnight", "1 vs 2", njobs, "%.3f" % (m1 / (2 * m2)), "",
        "t1/(2 t2) of the fastest repeats (%.2f s, %.2f s)" % (m1, m2), load=load("overnight", 2))
    bal = []
    for d in rundirs("overnight", 2):
        busy = {}
        for r in gsresult.read_timing(d):
            busy[r["thread"]] = busy.get(r["thread"], 0.0) + float(r["wall_s"])
        bal.append(sum(busy.values()) / (2 * max(busy.values())) if len(busy) == 2 else 0.5)
    add("schedule_balance", "overnight", 2, njobs, "%.3f" % med(bal), "",
        "sum of per-job wall / (2 x the busier thread's), per repeat %s: the bound dynamic "
        "scheduling puts on the efficiency" % " ".join("%.3f" % x for x in bal))

    # per-job wall of one configuration: median over the repeats of DIR/timing.csv
    def job_walls(config, threads):
        per = {}
        for d in rundirs(config, threads):
            for r in gsresult.read_timing(d):
                per.setdefault(int(r["job"]), []).append(float(r["wall_s"]))
        return {j: med(v) for j, v in per.items()}

    def summary(config, threads):
        return {int(r["job"]): r for r in gsresult.read_summary(rundirs(config, threads)[0])}

    def window_end(config, threads):
        """last stroboscopic time of each job = the simulated time it integrated (numpy needed)"""
        try:
            p = gsresult.load_poincare(rundirs(config, threads)[0])
        except ImportError:
            return {}
        ends = {}
        for row in p:
            ends[int(row[0])] = max(ends.get(int(row[0]), 0.0), float(row[2]))
        return ends

    def speeds(jobs, summ):
        """compact list of the speeds of some jobs: runs of consecutive job ids as a–b"""
        out, run = [], []
        for j in sorted(jobs):
            if run and j != run[-1] + 1:
                out.append(run)
                run = []
            run.append(j)
        if run:
            out.append(run)
        sp = lambda j: "%g" % float(summ[j]["speed_rpm"])
        return ", ".join(sp(r[0]) if len(r) == 1 else "%s-%s" % (sp(r[0]), sp(r[-1])) for r in out)

    # transient = auto vs fixed on the jobs the auto run calls periodic
    for auto, fixed, label, with_target in (("auto_bb0", "paper_bb0", "b_b = 0", True),
                                            ("auto_bb0_tau0", "paper_bb0_tau0", "b_b = 0, tau = 0", False),
                                            ("overnight", "paper", "b_b default", False)):
        if (auto, 2) not in by or (fixed, 2) not in by:
            continue
        sa, sf = summary(auto, 2), summary(fixed, 2)
        ta, tf = job_walls(auto, 2), job_walls(fixed, 2)
        per = [j for j in sorted(sa) if sa[j]["status"] == "ok" and sa[j]["period"] not in ("", "aperiodic")]
        if sorted(sa) != sorted(sf) or any(sa[j]["speed_rpm"] != sf[j]["speed_rpm"] for j in sa):
            problems.append("%s and %s have different job tables" % (auto, fixed))
        whole = wall(fixed, 2) / wall(auto, 2)
        add("auto_speedup_whole_run", auto, 2, njobs, "%.2f" % whole, "x",
            "%s: wall(%s -j2) / wall(%s -j2), medians" % (label, fixed, auto), load=load(auto, 2))
        if not per:
            add("auto_speedup_periodic", auto, 2, 0, "", "x", "%s: no job has a numeric period" % label,
                ">= 10" if with_target else "", "no" if with_target else "")
            continue
        ratio = sum(tf[j] for j in per) / sum(ta[j] for j in per)
        pj = sorted(tf[j] / ta[j] for j in per)
        add("auto_speedup_periodic", auto, 2, len(per), "%.2f" % ratio, "x",
            "%s: sum of per-job median wall (timing.csv) fixed/auto over the %d jobs with a numeric "
            "period in the auto run (speeds %s); per job median %.2f, min %.2f, max %.2f"
            % (label, len(per), speeds(per, sa), med(pj), pj[0], pj[-1]),
            ">= 10" if with_target else "", ("yes" if ratio >= 10 else "no") if with_target else "",
            load(auto, 2))
        # load-free figures from the deterministic columns: steps, and the simulated time
        st = sum(float(sf[j]["steps"]) for j in per) / sum(float(sa[j]["steps"]) for j in per)
        us = lambda s_, t_: 1e6 * sum(t_[j] for j in per) / sum(float(s_[j]["steps"]) for j in per)
        add("auto_steps_ratio_periodic", auto, "", len(per), "%.2f" % st, "x",
            "%s: sum of steps fixed/auto over the same jobs (independent of the load); wall per "
            "step %.2f us auto, %.2f us fixed (auto observes a longer window)" % (label, us(sa, ta), us(sf, tf)))
        ends = window_end(auto, 2)
        if ends and all(j in ends for j in per):
            sim = sum(T_END_FIXED for j in per) / sum(ends[j] for j in per)
            trans = [float(sa[j]["transient_s"]) for j in per]
            add("auto_simtime_ratio_periodic", auto, "", len(per), "%.2f" % sim, "x",
                "%s: simulated time fixed (%g s) / auto (transient + window) over the same jobs; "
                "auto transient median %.3f s (min %.3f), window %.3f-%.3f s"
                % (label, T_END_FIXED, med(trans), min(trans),
                   min(ends[j] - float(sa[j]["transient_s"]) for j in per),
                   max(ends[j] - float(sa[j]["transient_s"]) for j in per)))
        # the transient alone (what the settle detection saves, the window aside)
        rf = float(sf[per[0]]["transient_s"]) if sf[per[0]]["transient_s"] else RECORD_FROM_FIXED
        tr = sum(rf for j in per) / sum(float(sa[j]["transient_s"]) for j in per)
        # the auto transients in stroboscopic periods (shaft periods 60/n s with torque
        # fluctuation, mesh periods 60/(z_p n) s without; z_p the default, as in speed.ini)
        tau0 = "tau0" in auto
        z_p = float(gsresult.param_default("teeth_pinion"))
        hist = {}
        for j in per:
            T = 60.0 / float(sa[j]["speed_rpm"]) / (z_p if tau0 else 1.0)
            k = int(round(float(sa[j]["transient_s"]) / T))
            hist[k] = hist.get(k, 0) + 1
        add("auto_transient_ratio_periodic", auto, "", len(per), "%.2f" % tr, "x",
            "%s: simulated transient fixed (%.2f s) / auto over the same jobs; auto transients in %s "
            "periods: %s" % (label, rf, "mesh" if tau0 else "shaft",
                             ", ".join("%d x%d" % (k, hist[k]) for k in sorted(hist))))
        aper = [j for j in sorted(sa) if sa[j]["period"] == "aperiodic"]
        if aper:
            add("aperiodic_jobs", auto, "", len(aper), len(aper), "jobs",
                "%s: speeds %s (integrated to t_end, then recorded)" % (label, speeds(aper, sa)))

    # the overnight sweep: 3601 jobs on 2 cores at the measured -j 2 rate
    for config, what in (("overnight", "speed.ini as shipped (transient = auto)"),
                         ("paper", "speed.ini with the paper protocol (transient = fixed)")):
        rate = njobs / wall(config, 2)
        sec = FULL_JOBS / rate
        add("projected_full_sweep", config, 2, FULL_JOBS, "%.2f" % (sec / 3600), "h",
            "%s: %d jobs / %.3f jobs/s = %.0f s = %dh%02dm"
            % (what, FULL_JOBS, rate, sec, int(sec // 3600), int(sec % 3600 // 60)),
            load=load(config, 2))

    up = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    lo = min(float(r["load1"]) for r in runs)
    hi = max(float(r["load1"]) for r in runs)
    add("load", "", "", "", "%.2f-%.2f" % (lo, hi), "",
        "1-min load average before each run ranged %.2f-%.2f on %d cores; at the end: %s"
        % (lo, hi, os.cpu_count() or 0, up))
    for p in problems:
        add("problem", "", "", "", "", "", p)

    fields = ["metric", "config", "threads", "jobs", "reps", "value", "unit", "target", "met", "load1", "detail"]
    with open(out + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    os.replace(out + ".tmp", out)

    print("%-30s %-10s %-7s %5s %9s %-4s %-6s %-4s %6s  %s"
          % ("metric", "config", "-j", "jobs", "value", "unit", "target", "met", "load1", "detail"))
    for r in rows:
        print("%-30s %-10s %-7s %5s %9s %-4s %-6s %-4s %6s  %s"
              % (r["metric"], r["config"], r["threads"], r["jobs"], r["value"], r["unit"],
                 r["target"], r["met"], r["load1"], r["detail"]))
    print("(%d repeat(s); medians; written to %s)" % (reps, out))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
