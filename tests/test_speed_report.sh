#!/usr/bin/env bash
# tier: fast
# scripts/speed_report.py: the period and dynamics ranges, jumps and up/down differences it
# reports are computed right on a synthetic summary whose answer is known (standard library only).
set -u
/usr/bin/python3 - <<'PY'
import importlib.util, sys
spec = importlib.util.spec_from_file_location("speed_report", "scripts/speed_report.py")
sr = importlib.util.module_from_spec(spec); spec.loader.exec_module(sr)
fails = total = 0
def check(what, got, want):
    global fails, total
    total += 1
    ok = got == want
    print(("ok: " if ok else "FAIL: ") + what + ("" if ok else f": got {got!r}, want {want!r}"))
    fails += not ok
row = lambda p2p, period: {"y_p_p2p_um": str(p2p), "period": period, "status": "ok"}
# up: period 1 at 400-402, period 2 at 403-404, aperiodic at 405; jump 402 -> 403 (10 -> 20)
up = {400.0: row(10, "1"), 401.0: row(10.5, "1"), 402.0: row(10, "1"), 403.0: row(20, "2"),
      404.0: row(21, "2"), 405.0: row(22, "aperiodic")}
# down equals up except at 402-403 (a hysteresis band of two speeds) and 405
down = dict(up); down[402.0] = row(19, "2"); down[403.0] = row(20.5, "2"); down[405.0] = row(22.5, "aperiodic")
check("ranges", sr.ranges(up), [["period 1", 400.0, 402.0, 3], ["period 2", 403.0, 404.0, 2], ["aperiodic", 405.0, 405.0, 1]])
check("jumps", [(a, b) for a, b, _, _ in sr.jumps(up)], [(402.0, 403.0)])
check("hysteresis band", sr.hysteresis({"up": up, "down": down}), [[402.0, 402.0, 1]])
down[403.0] = row(25, "2")
check("hysteresis band of two speeds", sr.hysteresis({"up": up, "down": down}), [[402.0, 403.0, 2]])
check("undetermined period", sr.period_class(row(1, "")), "undetermined")
for n, dyn in zip(sorted(up), ("periodic", "periodic", "periodic", "chaotic", "chaotic", "quasiperiodic")):
    up[n] = dict(up[n], dynamics=dyn)
check("dynamics ranges", sr.ranges(up, sr.dynamics_class),
      [["periodic", 400.0, 402.0, 3], ["chaotic", 403.0, 404.0, 2], ["quasiperiodic", 405.0, 405.0, 1]])
check("runs with dynamics", (sr.has_dynamics({"up": up, "down": {}}), sr.has_dynamics({"up": down, "down": {}})), (True, False))
# a thinned sweep (10 r/min steps): neighbouring speeds of one band still join
th = lambda p2p: row(p2p, "1")
tu = {400.0: th(10), 410.0: th(10), 420.0: th(10)}
td = {400.0: th(10), 410.0: th(20), 420.0: th(20)}
check("hysteresis on 10 r/min steps", sr.hysteresis({"up": tu, "down": td}), [[410.0, 420.0, 2]])
print(f"speed_report: {total - fails} passed, {fails} failed")
sys.exit(1 if fails else 0)
PY
