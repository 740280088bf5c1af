#!/usr/bin/python3
"""Print the columns an engineer reads first from a gearsweep summary.csv, as a table.

Usage: summary_table.py DIR/summary.csv            one line per job
       summary_table.py --ranges DIR/summary.csv   one line per speed range (standard library only)

--ranges is for a sweep along speed_rpm (make demo's sweeps/demo.ini): per continuation
branch, the consecutive speeds with the same dynamics verdict and detected period, each with
its speeds, the range of λ₁ and of y_p's p2p over it.
"""
import math
import os
import signal
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gsresult  # noqa: E402  (scripts/gsresult.py: the shared reader of result directories)

WANT = ["status", "y_p_p2p_um", "z_p_p2p_um", "delta_y_p2p_um", "force_ratio", "regime", "period", "f_dom_order",
        "lyap_1", "dynamics"]
RANGE_COLS = ["branch", "from r/min", "to r/min", "speeds", "dynamics", "period", "λ₁ [1/s]", "y_p p2p [μm]"]


def print_table(table, left=()):
    """Columns padded to their widest cell: right-aligned, those in `left` left-aligned."""
    widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
    for row in table:
        print("  ".join(v.ljust(w) if i in left else v.rjust(w) for i, (v, w) in enumerate(zip(row, widths))).rstrip())


def span(rows, col, fmt):
    """"lo … hi" of a numeric column over rows ("–" when none is a number)."""
    vals = []
    for r in rows:
        try:
            v = float(r.get(col, ""))
        except ValueError:
            continue
        if math.isfinite(v):
            vals.append(v)
    if not vals:
        return "–"
    # a rounded zero is "0", whichever side it came from
    lo, hi = (("0" if float(t) == 0 else t) for t in (fmt % min(vals), fmt % max(vals)))
    return lo if lo == hi else "%s … %s" % (lo, hi)


def range_rows(path):
    """The --ranges table's rows: [branch, first, last, count, dynamics, period, λ₁, y_p p2p]."""
    runs = gsresult.read_branches(path)
    table = []
    for d in ("up", "down"):
        b = runs[d]
        classes = gsresult.ranges(b, lambda r: (gsresult.dynamics_class(r), gsresult.period_class(r)))
        for (dyn, per), first, last, n in classes:
            rows = [b[v] for v in sorted(b) if first <= v <= last]
            period = per[len("period "):] if per.startswith("period ") else per
            table.append([d, "%g" % first, "%g" % last, str(n), dyn, period, span(rows, "lyap_1", "%+.0f"),
                          span(rows, "y_p_p2p_um", "%.3g")])
    return table


def fail(msg):
    print("summary_table.py: " + msg, file=sys.stderr)
    sys.exit(2)


def main(argv):
    ranges = argv[:1] == ["--ranges"]
    if ranges:
        argv = argv[1:]
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    path = argv[0]
    try:
        rows = gsresult.read_csv(path)
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    if not rows:
        fail(f"{path}: no rows")
    names = list(rows[0].keys())
    if "status" not in names:
        fail(f"{path}: no status column (not a gearsweep summary.csv)")
    # the axis columns sit between `job` and `status` (direction, with continuation = both, is none)
    axes = [a for a in names[1:names.index("status")] if a != "direction"]
    if ranges:
        if axes != ["speed_rpm"]:
            fail(f"{path}: --ranges needs a sweep along speed_rpm alone (its axes: {', '.join(axes) or 'none'})")
        table = range_rows(path)
        if not table:
            fail(f"{path}: no successful job")
        print_table([RANGE_COLS] + table, left=(0, 4, 5))
        return
    cols = ["job"] + axes + [c for c in WANT if c in names]

    def cell(r, c):
        v = r.get(c, "")
        try:
            return f"{float(v):.4g}" if c.endswith("_um") or c in ("force_ratio", "f_dom_order", "lyap_1") else v
        except ValueError:
            return v

    print_table([cols] + [[cell(r, c) for c in cols] for r in rows])


if __name__ == "__main__":
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `| head` ends the table quietly
    main(sys.argv[1:])
