#!/usr/bin/env bash
# tier: fast
# scripts/gsresult.py names the columns as the program writes them: its TS_COLS are the
# header of a sim's timeseries.csv, its PC_COLS the manifest's poincare_columns, and every
# <obs>_<stat>_um of its OBS × STATS is a column of summary.csv (src/observe.c holds the C list).
. "$(dirname "$0")/sweep_common.inc"
"$G" sim --set speed_rpm=1000 --set t_end=0.02 --set record_from=0.01 --csv -o "$T/sim" --force >/dev/null ||
  fail "sim did not run"
printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 5\nrecord_periods = 2\n[sweep]\nspeed_rpm = 1000\n' > "$T/one.ini"
"$G" run "$T/one.ini" -o "$T/run" -j 1 --quiet 2>/dev/null || fail "run did not run"
/usr/bin/python3 - "$T" <<'PY' || fail "gsresult.py's names differ from the program's"
import json, sys
sys.path.insert(0, "scripts")
import gsresult
t = sys.argv[1]
bad = 0
def check(what, got, want):
    global bad
    ok = got == want
    print(("ok: " if ok else "FAIL: ") + what + ("" if ok else ": %r != %r" % (got, want)))
    bad += not ok
check("TS_COLS = timeseries.csv header", gsresult.TS_COLS, open(t + "/sim/timeseries.csv").readline().strip().split(","))
check("PC_COLS = manifest poincare_columns", gsresult.PC_COLS, json.load(open(t + "/run/manifest.json"))["poincare_columns"])
check("poincare_names reads the manifest", gsresult.poincare_names(t + "/run", len(gsresult.PC_COLS)), gsresult.PC_COLS)
head = open(t + "/run/summary.csv").readline().strip().split(",")
check("OBS x STATS in summary.csv", [c for c in head if c.endswith("_um")],
      ["%s_%s_um" % (o, s) for o in gsresult.OBS for s in gsresult.STATS])
check("read_summary: one row", len(gsresult.read_summary(t + "/run")), 1)
sys.exit(1 if bad else 0)
PY
ok "gsresult.py's column names are the program's"
