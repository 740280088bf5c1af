#!/usr/bin/python3
"""speed_report.py — results/speed/ from the overnight bifurcation runs (results/speed/README.md).

Usage: speed_report.py OUT_DIR NAME=RUN_DIR[:WALL_S] ...
  e.g. speed_report.py results/speed defaults=build/speed/def:1500 bb0=build/speed/bb0:1400

For every run (a `gearsweep run` directory of a speed sweep with continuation = both) it
copies summary.csv to OUT_DIR/summary_NAME.csv, draws the bifurcation diagrams of y_p and z_p
(up and down overlaid, scripts/plot.py) and writes OUT_DIR/SUMMARY.md with what the diagrams
show, computed from the summaries: the speed ranges of each detected period per branch, where
the up and down branches differ (hysteresis), and where a branch jumps between neighbouring
speeds.  Needs /usr/bin/python3 with numpy + matplotlib for the figures only.
"""
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gsresult  # noqa: E402  (scripts/gsresult.py: the shared reader of result directories)

HERE = os.path.dirname(os.path.abspath(__file__))
# up and down differ "visibly" when their p2p(y_p) differ by more than this (relative)
BRANCH_TOL = 0.05
# a jump: p2p(y_p) changes by more than this (relative) from one speed to the next
JUMP_TOL = 0.2


# the shared readers: a summary by branch, its rows' period and verdict, their speed ranges
read_summary = gsresult.read_branches
period_class = gsresult.period_class
dynamics_class = gsresult.dynamics_class
ranges = gsresult.ranges


def has_dynamics(runs):
    return any("dynamics" in r for b in runs.values() for r in b.values())


def hysteresis(runs):
    """Speed intervals where the up and down branches' p2p(y_p) differ by > BRANCH_TOL."""
    up, down = runs["up"], runs["down"]
    bad = []
    for n in sorted(set(up) & set(down)):
        a, b = float(up[n]["y_p_p2p_um"]), float(down[n]["y_p_p2p_um"])
        if abs(a - b) > BRANCH_TOL * max(abs(a), abs(b), 1e-12):
            bad.append(n)
    ns = sorted(set(up) & set(down))
    step = min((b - a for a, b in zip(ns, ns[1:])), default=1.0)
    out = []
    for n in bad:
        if out and n - out[-1][1] <= step + 1e-9:
            out[-1][1] = n
            out[-1][2] += 1
        else:
            out.append([n, n, 1])
    return out


def jumps(branch):
    """Neighbouring speeds between which p2p(y_p) changes by more than JUMP_TOL."""
    ns = sorted(branch)
    out = []
    for a, b in zip(ns, ns[1:]):
        pa, pb = float(branch[a]["y_p_p2p_um"]), float(branch[b]["y_p_p2p_um"])
        if abs(pb - pa) > JUMP_TOL * max(pa, pb, 1e-12):
            out.append((a, b, pa, pb))
    return out


def figures(name, run_dir, out_dir, lyapunov):
    """The diagrams of y_p and z_p; with the exponents, λ₁ under each (plot.py --lyapunov)."""
    made = []
    for coord in ("y_p", "z_p"):
        png = os.path.join(out_dir, f"bifurcation_{coord}_{name}.png")
        cmd = ["/usr/bin/python3", os.path.join(HERE, "plot.py"), "bifurcation", run_dir, "--coord", coord,
               "--size", "12x7" if lyapunov else "12x5", "--dot-size", "1", "-o", png] + (["--lyapunov"] if lyapunov else [])
        if subprocess.call(cmd) != 0:
            sys.exit(f"speed_report.py: plot.py failed for {run_dir} ({coord})")
        made.append(png)
    return made


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    out_dir = argv[1]
    os.makedirs(out_dir, exist_ok=True)
    md = ["# The overnight speed sweeps", "",
          "Continuation up and down (`sweeps/speed_both.ini`: model "
          "defaults; `sweeps/speed_both_bb0.ini`: bearing_clearance_um = 0), written by "
          "`scripts/speed_report.py` from the runs' summaries. Period = distinct Poincaré points "
          "(stroboscopic period = the shaft period, τ = 0.05) over a 16-shaft-period window (32 for a "
          "response that does not repeat); dynamics = the verdict of README \"Dynamics\" where the runs "
          "computed λ₁. Axial means float inside the bearing clearance (MODEL.md §6): read z_p's diagram "
          "for its spread, not its level.", ""]
    for arg in argv[2:]:
        name, _, rest = arg.partition("=")
        run_dir, _, wall = rest.partition(":")
        runs = read_summary(os.path.join(run_dir, "summary.csv"))
        shutil.copyfile(os.path.join(run_dir, "summary.csv"), os.path.join(out_dir, f"summary_{name}.csv"))
        lyap = has_dynamics(runs)
        pngs = figures(name, run_dir, out_dir, lyap)
        n_jobs = sum(len(b) for b in runs.values())
        speeds = sorted(set(runs["up"]) | set(runs["down"]))
        step = min((b - a for a, b in zip(speeds, speeds[1:])), default=0)
        md += [f"## {name}", "",
               f"{speeds[0]:g}–{speeds[-1]:g} r/min in {step:g} r/min steps: {n_jobs} jobs ok" +
               (f", {float(wall) / 60:.1f} min wall on {os.cpu_count()} cores" if wall else ""), ""]
        md += [f"![{os.path.basename(p)}]({os.path.basename(p)})" for p in pngs] + [""]
        for d in ("up", "down"):
            md += [f"**{d}** branch — speed ranges by detected period:", "", "| period | from r/min | to r/min | speeds |",
                   "|---|---|---|---|"]
            md += [f"| {c} | {a:g} | {b:g} | {k} |" for c, a, b, k in ranges(runs[d]) if k >= 1]
            md += [""]
            if lyap:
                md += [f"**{d}** branch — speed ranges by dynamics:", "", "| dynamics | from r/min | to r/min | speeds |",
                       "|---|---|---|---|"]
                md += [f"| {c} | {a:g} | {b:g} | {k} |" for c, a, b, k in ranges(runs[d], dynamics_class)]
                md += [""]
            js = jumps(runs[d])
            md += [f"{d}: {len(js)} jumps of p2p(y_p) by more than {JUMP_TOL:.0%} between neighbouring speeds" +
                   (": " + "; ".join(f"{a:g}→{b:g} r/min ({pa:.3g}→{pb:.3g} μm)" for a, b, pa, pb in js[:12]) if js else "") +
                   (" …" if len(js) > 12 else ""), ""]
        hy = hysteresis(runs)
        md += [f"Up and down differ (p2p(y_p) by more than {BRANCH_TOL:.0%}) over {sum(k for _, _, k in hy)} speeds" +
               (": " + ", ".join(f"{a:g}–{b:g}" for a, b, _ in hy[:20]) + (" …" if len(hy) > 20 else "") + " r/min"
                if hy else ""), ""]
    with open(os.path.join(out_dir, "SUMMARY.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print(f"speed_report.py: wrote {out_dir}/SUMMARY.md")


if __name__ == "__main__":
    main(sys.argv)
