#!/usr/bin/env bash
# tier: fast, slow, threads=2
# test_basins_branches.sh — the attractors that random starts find are the continuation branches'.
# The branches are computed here: continuation up and down over 700–1100 r/min (model
# defaults, the protocol of sweeps/speed_both.ini), grouped by `gearsweep attractors`, which
# must put up and down into two attractors at 800 and 900 r/min (inside the hysteresis band)
# and into one at 700.  Then random starts in the band: among their attractors are both
# branches', with y_p p2p within 1 % of the branch values; and at 500 r/min, where the
# branches agree, every start ends on one attractor (fraction 1).
# Slow tier (GS_TIER=slow): 200 starts at 800 and at 900 r/min, 50 at 500.  Fast tier: the
# same 18 continuation jobs, 24 starts at 900 r/min only (both branches' attractors hold
# about 0.4 and 0.6 of the starts there; at 800 the up branch's holds about 0.05, which a
# sample of a few dozen can miss) and 10 at 500.
. "$(dirname "$0")/sweep_common.inc"
have_numpy || fail "needs $NUMPY with numpy (make test-deps)"

N=24 band=900 n_low=10
[ "${GS_TIER:-fast}" = slow ] && N=200 band='800, 900' n_low=50
protocol='[run]
transient = auto
t_end = 1
record_periods = 16'
box='y_p = -40, 20
x = 0, 100
v_x = -0.2, 0.2'
printf '%s\ncontinuation = both\n[sweep]\nspeed_rpm = 700:1100:50\n' "$protocol" > "$T/branches.ini"
# The random starts leave λ₁ out: the attractors are grouped by period and y_p p2p, and at
# 500, 800 and 900 r/min the λ₁ test of a long transient (about 17 shaft periods past its
# start, 1.1 s and more) never comes before t_end = 1 s, so it changes no window; it would
# cost a sixth of every start.  The branches keep it: at 1050 and 1100 r/min, where their
# down branch starts, it can end a transient.
printf '%s\nlyapunov = 0\n[sweep]\nspeed_rpm = %s\n[basins]\n%s\nrandom = %d\nseed = 1\n' "$protocol" "$band" "$box" $N > "$T/band.ini"
printf '%s\nlyapunov = 0\n[sweep]\nspeed_rpm = 500\n[basins]\n%s\nrandom = %d\nseed = 1\n' "$protocol" "$box" $n_low > "$T/low.ini"
for s in branches band low; do
  "$G" run "$T/$s.ini" -o "$T/$s" -j 2 --quiet || fail "run $s"
  "$G" attractors "$T/$s" > "$T/$s.txt" 2> "$T/$s.err" || fail "attractors $s: $(cat "$T/$s.err")"
done
"$NUMPY" - "$T" "$band" $n_low <<'EOF' || fail "the attractors of random starts are not the branches'"
import csv, math, os, sys
T, band, n_low = sys.argv[1], sys.argv[2].split(', '), int(sys.argv[3])
rows = lambda d, f: list(csv.DictReader(open(os.path.join(T, d, f))))
# the branch values, by speed and direction
branch = {(r['speed_rpm'], r['direction']): float(r['y_p_p2p_um']) for r in rows('branches', 'summary.csv')}
att = rows('branches', 'attractors.csv')
for sp, n in (('700', 1), ('800', 2), ('900', 2)):
    here = [r for r in att if r['speed_rpm'] == sp and int(r['attractor']) >= 0]
    assert len(here) == n, (sp, [(r['attractor'], r['branch']) for r in here])
    if n == 2:
        assert sorted(r['branch'] for r in here) == ['down', 'up'], here
for sp in band:
    up, down = branch[(sp, 'up')], branch[(sp, 'down')]
    assert abs(up - down) > 0.05 * max(up, down), (sp, up, down)
    here = [r for r in rows('band', 'attractors.csv') if r['speed_rpm'] == sp]
    total = sum(int(r['jobs']) for r in here)
    n = int(round(int(here[0]['jobs']) / float(here[0]['fraction'])))
    assert total == n, (sp, total, n)
    assert abs(sum(float(r['fraction']) for r in here) - 1) < 1e-9
    for name, b in (('up', up), ('down', down)):
        hits = [r for r in here if int(r['attractor']) >= 0 and abs(float(r['y_p_p2p_um']) - b) <= 0.01 * b]
        assert len(hits) == 1, (sp, name, b, [(r['attractor'], r['y_p_p2p_um']) for r in here])
        f = float(hits[0]['fraction'])
        se = math.sqrt(f * (1 - f) / n)
        assert abs(float(hits[0]['fraction_se']) - se) < 1e-9, hits[0]
        print('%s r/min %-4s branch: y_p p2p %.4f um, attractor %s with %.4f um: %d of %d starts, '
              'fraction %.3f +- %.3f' % (sp, name, b, hits[0]['attractor'], float(hits[0]['y_p_p2p_um']),
                                          int(hits[0]['jobs']), n, f, se))
low = rows('low', 'attractors.csv')
assert len(low) == 1 and int(low[0]['attractor']) >= 0, low
assert int(low[0]['jobs']) == n_low and float(low[0]['fraction']) == 1.0 and float(low[0]['fraction_se']) == 0.0, low
print('500 r/min: one attractor, %s of %d starts, y_p p2p %s um' % (low[0]['jobs'], n_low, low[0]['y_p_p2p_um']))
EOF
ok "random starts at $band r/min ($N each) find both branches' attractors (y_p p2p within 1 %); $n_low at 500 r/min: one, fraction 1"
