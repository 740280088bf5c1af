#!/usr/bin/env bash
# tier: fast, threads=2
# test_sweep_run.sh — `gearsweep run`: -j 1 and -j 2 write byte-identical summary.csv and
# poincare.npy (also with continuation = both); a failing job does not stop the others;
# the output formats (summary rows, poincare.npy rows, manifest, timing, time histories).
. "$(dirname "$0")/sweep_common.inc"
have_numpy || fail "$NUMPY cannot import numpy (make test-deps installs it)"

tiny_spec "$T/s.ini"
printf '[output]\nkeep_timeseries = 2\n' >> "$T/s.ini"
"$G" run "$T/s.ini" -o "$T/j1" -j 1 --quiet || fail "run -j 1"
"$G" run "$T/s.ini" -o "$T/j2" -j 2 --quiet || fail "run -j 2"
same "$T/j1" "$T/j2" summary.csv poincare.npy
ok "-j 1 and -j 2 byte-identical"

# summary.csv: a header and one row per job, by job id, every job ok
[ "$(head -1 "$T/j1/summary.csv" | cut -d, -f1-4)" = "job,speed_rpm,bearing_clearance_um,status" ] ||
  fail "summary header: $(head -1 "$T/j1/summary.csv")"
head -1 "$T/j1/summary.csv" | grep -q ',y_p_p2p_um,.*,period,f_dom_order,transient_s,lyap_1,lyap_1_err,dynamics,message$' ||
  fail "summary header lacks the shared/sweep columns"
[ "$(tail -n +2 "$T/j1/summary.csv" | cut -d, -f1 | tr '\n' ' ')" = "0 1 2 3 4 5 6 7 8 9 10 11 " ] ||
  fail "rows not one per job in order"
[ "$(tail -n +2 "$T/j1/summary.csv" | cut -d, -f4 | sort -u)" = "ok" ] || fail "a job failed"
[ "$(tail -n +2 "$T/j1/timing.csv" | wc -l)" -eq 12 ] || fail "timing.csv rows"
[ -s "$T/j1/timeseries_2.npy" ] && [ ! -e "$T/j1/timeseries_1.npy" ] || fail "keep_timeseries = 2"
[ -s "$T/j1/manifest.json" ] && cmp -s "$T/j1/spec.ini" "$T/s.ini" || fail "manifest/spec copy"
ok "summary rows, timing, kept time history"

"$NUMPY" - "$T/j1" "$T/s.ini" <<'PY' || fail "poincare.npy / manifest content"
import json, sys, numpy as np, math
d, spec = sys.argv[1], sys.argv[2]
a = np.load(d + "/poincare.npy")
assert a.dtype == np.float64 and a.ndim == 2 and a.shape[1] == 14, a.shape
# 12 jobs × 11 stroboscopic samples (a window of 10 mesh periods, both ends)
assert a.shape[0] == 12 * 11, a.shape
jobs = a[:, 0].astype(int)
assert (np.diff(jobs) >= 0).all() and set(jobs) == set(range(12))
for j in range(12):
    r = a[jobs == j]
    assert (r[:, 1] == np.arange(11)).all()
    speed = 800 + 100 * (j // 2)
    T = 60.0 / (speed * 45)                      # mesh period (τ = 0: the common period)
    assert np.allclose(r[:, 2], (60 + r[:, 1]) * T, rtol=1e-12), (j, r[:3, 2])
    assert np.isfinite(r).all()
m = json.load(open(d + "/manifest.json"))
assert m["spec"] == open(spec).read()
assert m["axes"][0]["name"] == "speed_rpm" and m["axes"][0]["values"] == [800, 900, 1000, 1100, 1200, 1300]
assert m["spec_hash"].startswith("fnv1a64:") and m["n_jobs"] == 12
ts = np.load(d + "/timeseries_2.npy")
assert ts.shape[1] == 13 and ts.shape[0] == 10 * 64, ts.shape
PY
ok "poincare.npy loads with numpy: rows job, k, t, state[10], delta_y"

# continuation = both: a direction column, up before down, and still schedule-independent
tiny_spec "$T/c.ini" "continuation = both"
"$G" run "$T/c.ini" -o "$T/c1" -j 1 --quiet || fail "run continuation -j 1"
"$G" run "$T/c.ini" -o "$T/c2" -j 2 --quiet || fail "run continuation -j 2"
same "$T/c1" "$T/c2" summary.csv poincare.npy
[ "$(sed -n '2,3p' "$T/c1/summary.csv" | cut -d, -f1,4 | tr '\n' ' ')" = "0,up 0,down " ] ||
  fail "continuation rows: $(sed -n '2,3p' "$T/c1/summary.csv" | cut -d, -f1-4)"
[ "$(tail -n +2 "$T/c1/summary.csv" | wc -l)" -eq 24 ] || fail "continuation: 2 rows per job"
# the chains really carry the state: an up step differs from a cold start of the same job
tail -n +2 "$T/c1/summary.csv" | grep '^2,' | cut -d, -f5- | sort -u | wc -l | grep -q 2 ||
  fail "up and down rows of job 2 are identical: no state was carried"
"$NUMPY" -c "
import numpy as np; a = np.load('$T/c1/poincare.npy')
assert a.shape == (24 * 11, 15), a.shape
assert set(a[:, 14]) == {1.0, -1.0}
" || fail "continuation poincare.npy direction column"
ok "continuation = both: direction column, deterministic"

# a method axis: each workspace switches integrators between jobs, results still per job only
printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 40\nrecord_periods = 8\n[sweep]\nspeed_rpm = 800, 900\nmethod = erk, rk4, bdf\nbearing_clearance_um = 0, 20\n' > "$T/m.ini"
"$G" run "$T/m.ini" -o "$T/m1" -j 1 --quiet || fail "method axis -j 1"
"$G" run "$T/m.ini" -o "$T/m2" -j 2 --quiet || fail "method axis -j 2"
same "$T/m1" "$T/m2" summary.csv poincare.npy
ok "method axis: -j 1 and -j 2 byte-identical"

# a job that fails (step limit) gets its status and message; the others go on
printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 20\nrecord_periods = 10\nlyapunov = 0\n[sweep]\nmax_steps = 1e8, 50\nspeed_rpm = 900, 1000\n' > "$T/f.ini"
"$G" run "$T/f.ini" -o "$T/f" -j 2 2> "$T/f.err"; rc=$?
[ $rc -eq 3 ] || fail "a sweep with failed jobs must finish and exit 3, got $rc"
[ "$(tail -n +2 "$T/f/summary.csv" | cut -d, -f4 | tr '\n' ' ')" = "ok ok step_limit step_limit " ] ||
  fail "statuses: $(cut -d, -f1-4 "$T/f/summary.csv")"
grep '^2,50,900,step_limit' "$T/f/summary.csv" | grep -q 'max_steps' || fail "failed row has no message"
grep -q "2 of 4 jobs failed" "$T/f.err" || fail "failure count not reported: $(cat "$T/f.err")"
ok "a failing job does not stop the others"

# the warning for windows with fewer than 8 stroboscopic samples, before the run
printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 5\nrecord_periods = 3\n[sweep]\nspeed_rpm = 900, 1000\n' > "$T/w.ini"
"$G" run "$T/w.ini" -o "$T/w" --quiet 2> "$T/w.err" || fail "short-window run"
grep -q "only 4 stroboscopic samples" "$T/w.err" || fail "no short-window warning: $(cat "$T/w.err")"
ok "short window warned"
