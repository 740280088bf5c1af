#!/usr/bin/python3
"""Print the columns an engineer reads first from a gearsweep summary.csv, as a table.

Usage: summary_table.py DIR/summary.csv   (standard library only)
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gsresult  # noqa: E402  (scripts/gsresult.py: the shared reader of result directories)

WANT = ["status", "y_p_p2p_um", "z_p_p2p_um", "delta_y_p2p_um", "force_ratio", "regime", "period", "f_dom_order"]


def main(path):
    try:
        rows = gsresult.read_csv(path)
    except OSError as e:
        sys.exit(f"summary_table.py: {path}: {e.strerror}")
    if not rows:
        sys.exit(f"summary_table.py: {path}: no rows")
    names = list(rows[0].keys())
    # the axis columns sit between `job` and `status`
    axes = names[1:names.index("status")] if "status" in names else []
    cols = ["job"] + axes + [c for c in WANT if c in names]

    def cell(r, c):
        v = r.get(c, "")
        try:
            return f"{float(v):.4g}" if c.endswith("_um") or c in ("force_ratio", "f_dom_order") else v
        except ValueError:
            return v

    table = [cols] + [[cell(r, c) for c in cols] for r in rows]
    widths = [max(len(row[i]) for row in table) for i in range(len(cols))]
    for row in table:
        print("  ".join(v.rjust(w) for v, w in zip(row, widths)))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
