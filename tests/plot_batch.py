#!/usr/bin/python3
"""plot_batch.py — run many plot.py cases in one process (importing matplotlib once costs
most of a second; the test has dozens of cases) and check each.

Usage: plot_batch.py CASES_FILE

One case per line, fields separated by tabs, plot.py's arguments after a field `--`:
  draw    NAME FILE W H DPI      -- ARGS   exit 0, FILE among the paths printed, a W×H in PNG
                                           at DPI that is not blank (plot_check.check_png)
  vector  NAME FORMAT FILE       -- ARGS   exit 0, FILE an SVG/PDF (plot_check.check_vector)
  refuse  NAME REGEX             -- ARGS   exit 2, stderr matches REGEX, no traceback
  all     NAME W H DPI STEMS     -- ARGS   exit 0, nothing skipped, every printed path a valid
                                           PNG, and each comma-separated file stem in STEMS
                                           among them
Prints PASS/FAIL lines and a last line "batch: N passed, M failed"; exit 1 if any failed.
"""
import contextlib
import importlib.util
import io
import os
import re
import sys
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import plot_check  # noqa: E402

spec = importlib.util.spec_from_file_location("plot", os.path.join(HERE, "..", "scripts", "plot.py"))
plot = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot)


def run(argv):
    """plot.main(argv) as the command line would see it: (exit status, stdout, stderr).
    An uncaught exception becomes status 1 with its traceback on stderr, as in a process."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = plot.main(argv)
        except SystemExit as e:  # argparse's own errors
            rc = e.code if isinstance(e.code, int) else 1
        except Exception:
            traceback.print_exc()
            rc = 1
    return rc, out.getvalue(), err.getvalue()


def indent(text):
    return "".join("    " + line + "\n" for line in text.rstrip("\n").split("\n")) if text.strip() else ""


def case(kind, fields, argv):
    rc, out, err = run(argv)
    printed = [line for line in out.split("\n") if line]
    show = "plot.py %s" % " ".join(argv)
    if kind == "refuse":
        (pattern,) = fields
        if rc != 2:
            return False, "exit %d, expected 2 (%s)\n%s" % (rc, show, indent(err))
        if "Traceback" in err:
            return False, "traceback instead of a message\n" + indent(err)
        if not re.search(pattern, err):
            return False, "message does not match /%s/\n%s" % (pattern, indent(err))
        return True, "exit 2: " + err.strip().split("\n")[0]
    if rc != 0:
        return False, "exit %d (%s)\n%s" % (rc, show, indent(err))
    try:
        if kind == "draw":
            path, w, h, dpi = fields
            if path not in printed:
                return False, "did not report writing %s (%s)\n%s" % (path, show, indent(out + err))
            return True, plot_check.check_png(path, float(w), float(h), float(dpi))
        if kind == "vector":
            fmt, path = fields
            if path not in printed:
                return False, "did not report writing %s\n%s" % (path, indent(out))
            return True, plot_check.check_vector(fmt, path)
        if kind == "all":
            w, h, dpi, stems = fields
            if err.strip():
                return False, "figures skipped (%s)\n%s" % (show, indent(err))
            for path in printed:
                plot_check.check_png(path, float(w), float(h), float(dpi))
            names = set(os.path.splitext(os.path.basename(p))[0] for p in printed)
            missing = [s for s in stems.split(",") if s and s not in names]
            if missing:
                return False, "missing figures %s; wrote %s" % (", ".join(missing), ", ".join(sorted(names)))
            return True, "%d valid %g×%g in PNGs at %g dpi, including %s" % (len(printed), float(w), float(h),
                                                                          float(dpi), stems.replace(",", ", "))
    except plot_check.CheckFailed as e:
        return False, str(e)
    return False, "unknown case kind '%s'" % kind


def main(path):
    passed = failed = 0
    with open(path) as f:
        lines = [line.rstrip("\n") for line in f if line.strip()]
    for line in lines:
        parts = line.split("\t")
        while parts and parts[-1] == "":
            parts.pop()
        if "--" not in parts or len(parts) < 3:
            print("FAIL: malformed case line: %r" % line)
            failed += 1
            continue
        sep = parts.index("--")
        kind, name, fields, argv = parts[0], parts[1], parts[2:sep], parts[sep + 1:]
        ok, msg = case(kind, fields, argv)
        print("%s: %s: %s" % ("PASS" if ok else "FAIL", name, msg))
        passed += ok
        failed += not ok
    print("batch: %d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: plot_batch.py CASES_FILE")
    sys.exit(main(sys.argv[1]))
