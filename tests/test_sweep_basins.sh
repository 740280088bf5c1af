#!/usr/bin/env bash
# tier: fast, threads=2
# test_sweep_basins.sh — [basins]: every sweep point becomes n_starts jobs whose starting states
# `expand` shows and the jobs really start from (the first Poincaré row of a window at t = 0
# is the start); the states are a function of (seed, point, start) alone, so -j 1, -j 2, a
# resume and 3 merged shards write the same summary.csv, poincare.npy, attractors.csv and
# basins.npy; bad keys and values are refused with FILE:LINE: KEY and exit 2, and so are bad
# arguments to `gearsweep attractors` (another spec's journal leaves attractors.csv alone).
. "$(dirname "$0")/sweep_common.inc"
have_numpy || fail "needs $NUMPY with numpy (make test-deps)"

basins_spec() { # basins_spec FILE SPEEDS [basins] lines...
  {
    printf '[model]\ntorque_fluct = 0\n[run]\ntransient_periods = 60\nrecord_periods = 10\n'
    printf '[sweep]\nspeed_rpm = %s\n[basins]\n' "$2"
    printf '%s\n' "${@:3}"
  } > "$1"
}
expect_refused() { # expect_refused NAME PATTERN CMD...: exit 2 and PATTERN in the message
  local name=$1 pat=$2; shift 2
  "$@" > "$T/out" 2> "$T/err"; local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2 ($(cat "$T/err"))"
  grep -q -- "$pat" "$T/err" || fail "$name: message lacks '$pat': $(cat "$T/err")"
}

# ---- expand: points × starts, the grid's ends, random states inside the box ----
basins_spec "$T/g.ini" "800, 900" "y_p = -30, 30" "v_x = -0.5, 0.5" "grid = 3, 4"
"$G" expand "$T/g.ini" > "$T/g.csv" 2> "$T/g.err" || fail "expand grid: $(cat "$T/g.err")"
[ "$(head -1 "$T/g.csv")" = "job,speed_rpm,start,start_y_p_um,start_v_x_m_s" ] || fail "grid header: $(head -1 "$T/g.csv")"
[ "$(tail -n +2 "$T/g.csv" | wc -l)" -eq 24 ] || fail "grid: $(tail -n +2 "$T/g.csv" | wc -l) jobs, expected 2 × 12"
grep -q "2 sweep points × 12 starts" "$T/g.err" || fail "expand does not count starts: $(cat "$T/g.err")"
[ "$(sed -n 2p "$T/g.csv")" = "0,800,0,-30,-0.5" ] || fail "grid first start: $(sed -n 2p "$T/g.csv")"
[ "$(sed -n 13p "$T/g.csv")" = "11,800,11,30,0.5" ] || fail "grid last start: $(sed -n 13p "$T/g.csv")"
[ "$(sed -n 14p "$T/g.csv")" = "12,900,0,-30,-0.5" ] || fail "grid at the second point: $(sed -n 14p "$T/g.csv")"
[ "$(sed -n 3p "$T/g.csv")" = "1,800,1,-30,-0.166666666667" ] || fail "grid second start: $(sed -n 3p "$T/g.csv")"
ok "expand: a 3 × 4 grid at 2 points is 24 jobs, the box's ends included"

basins_spec "$T/r.ini" "800, 900" "x = 10, 20" "v_y_p = -1, 1" "random = 50" "seed = 3"
"$G" expand "$T/r.ini" > "$T/r.csv" 2>/dev/null || fail "expand random"
"$G" expand "$T/r.ini" > "$T/r2.csv" 2>/dev/null || fail "expand random again"
cmp -s "$T/r.csv" "$T/r2.csv" || fail "random starts differ between two expansions"
"$NUMPY" - "$T/r.csv" <<'EOF' || fail "random starts"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 100, len(rows)
x = [float(r['start_x_um']) for r in rows]; v = [float(r['start_v_y_p_m_s']) for r in rows]
assert all(10 <= a <= 20 for a in x) and all(-1 <= b <= 1 for b in v), "outside the box"
assert len(set(x)) == 100, "repeated states"
# both halves of each box are drawn (a uniform draw of 50 leaves neither empty)
for vals, mid in ((x[:50], 15), (v[:50], 0)):
    assert 10 <= sum(a < mid for a in vals) <= 40, vals
assert [r['start'] for r in rows[:3]] == ['0', '1', '2'] and rows[50]['start'] == '0'
EOF
sed 's/seed = 3/seed = 4/' "$T/r.ini" > "$T/r4.ini"
"$G" expand "$T/r4.ini" > "$T/r4.csv" 2>/dev/null || fail "expand seed 4"
[ "$(sed -n 2p "$T/r4.csv")" != "$(sed -n 2p "$T/r.csv")" ] || fail "seed 4 draws seed 3's states"
ok "expand: random starts inside the box, the same every time, another seed other states"

# ---- the job starts where expand says: window from t = 0, its first Poincaré row ----
basins_spec "$T/s0.ini" "900" "y_p = -30, 30" "x = 0, 60" "v_x = -0.5, 0.5" "random = 3"
sed -i 's/transient_periods = 60/transient_periods = 0/' "$T/s0.ini"
"$G" expand "$T/s0.ini" > "$T/s0.csv" 2>/dev/null || fail "expand s0"
"$G" run "$T/s0.ini" -o "$T/S0" --quiet || fail "run s0"
"$NUMPY" - "$T/s0.csv" "$T/S0/poincare.npy" <<'EOF' || fail "the jobs do not start from their states"
import csv, sys, numpy as np
rows = list(csv.DictReader(open(sys.argv[1]))); pc = np.load(sys.argv[2])
for r in rows:
    j = int(r['job']); first = pc[(pc[:, 0] == j) & (pc[:, 1] == 0)][0]
    assert first[2] == 0.0, first[2]                    # t = 0
    s = first[3:13]
    want = np.zeros(10); want[0] = float(r['start_y_p_um']) * 1e-6
    want[4] = float(r['start_x_um']) * 1e-6; want[9] = float(r['start_v_x_m_s'])
    assert np.allclose(s, want, rtol=1e-11, atol=1e-18), (j, s, want)
EOF
ok "each job starts from its own state (first Poincaré row at t = 0)"

# ---- determinism: -j 1, -j 2, a resume and 3 merged shards ----
basins_spec "$T/d.ini" "800, 900" "y_p = -30, 20" "x = 0, 80" "random = 5" "seed = 9"
"$G" run "$T/d.ini" -o "$T/D1" -j 1 --quiet || fail "run -j 1"
"$G" run "$T/d.ini" -o "$T/D2" -j 2 --quiet || fail "run -j 2"
for k in 1 2 3; do "$G" run "$T/d.ini" -o "$T/Ds$k" --shard $k/3 -j 1 --quiet || fail "shard $k/3"; done
"$G" merge "$T/Ds1" "$T/Ds2" "$T/Ds3" -o "$T/DM" 2>/dev/null || fail "merge"
# a resume: half of -j 1's journal kept (the rest a torn tail), the other units run again
cp -r "$T/D1" "$T/DR" && rm -f "$T/DR/summary.csv" "$T/DR/poincare.npy"
truncate -s $(( $(stat -c %s "$T/DR/journal.bin") / 2 )) "$T/DR/journal.bin"
"$G" run "$T/d.ini" -o "$T/DR" --resume -j 2 --quiet || fail "resume"
for d in D1 D2 DM DR; do "$G" attractors "$T/$d" > /dev/null 2> "$T/a.err" || fail "attractors $d: $(cat "$T/a.err")"; done
for d in D2 DM DR; do same "$T/D1" "$T/$d" summary.csv poincare.npy attractors.csv basins.npy; done
[ "$(tail -n +2 "$T/D1/summary.csv" | wc -l)" -eq 10 ] || fail "determinism run: not 10 jobs"
ok "-j 1, -j 2, a resume and 3 merged shards: summary.csv, poincare.npy, attractors.csv, basins.npy identical"

# ---- hostile [basins] ----
one() { # one NAME PATTERN [basins] lines...: the spec is refused with PATTERN
  local name=$1 pat=$2; shift 2
  basins_spec "$T/h.ini" "800, 900" "$@"
  expect_refused "$name" "$pat" "$G" expand "$T/h.ini"
}
one "unknown key" "h.ini:9: speed: unknown key of \[basins\]" "speed = 1" "random = 3"
one "a coordinate without a box" "h.ini:9: y_p: '-30': expected the box as two numbers lo, hi (μm)" "y_p = -30" "random = 3"
one "a box of words" "h.ini:9: x: 'a, b': expected the box" "x = a, b" "random = 3"
one "an empty box" "h.ini:9: y_p: '5, 5': the box needs lo < hi" "y_p = 5, 5" "random = 3"
one "metres for micrometres" "h.ini:9: y_p: '-0.00003, 30000': beyond ±10000 μm" "y_p = -0.00003, 30000" "random = 3"
one "velocity out of range" "h.ini:9: v_x: '-500, 500': beyond ±100 m/s" "v_x = -500, 500" "random = 3"
one "a coordinate twice" "h.ini:10: y_p: given twice (first at line 9)" "y_p = -1, 1" "y_p = -2, 2" "random = 3"
one "random not whole" "h.ini:10: random: '2.5' is not a whole number (starts per sweep point: 1 … 1000000000)" "y_p = -1, 1" "random = 2.5"
one "random zero" "h.ini:10: random: '0' is out of range (starts per sweep point: 1 … 1000000000)" "y_p = -1, 1" "random = 0"
one "random twice" "h.ini:11: random: given twice (first at line 10)" "y_p = -1, 1" "random = 3" "random = 4"
one "negative seed" "h.ini:11: seed: '-1' is out of range (the random states' seed: 0 … 9007199254740992)" "y_p = -1, 1" "random = 3" "seed = -1"
one "grid of three counts" "h.ini:11: grid: 3 counts for 2 varied coordinates" "y_p = -1, 1" "x = 0, 1" "grid = 3, 3, 3"
one "grid counts mismatch" "h.ini:11: grid: 1 count for 2 varied coordinates" "y_p = -1, 1" "x = 0, 1" "grid = 3"
one "grid over three coordinates" "h.ini:12: grid: a grid varies one or two coordinates, not 3" "y_p = -1, 1" "x = 0, 1" "v_x = 0, 1" "grid = 3, 3"
one "grid and random" "h.ini:11: random: a grid is given too (line 10)" "y_p = -1, 1" "grid = 3" "random = 4"
one "neither grid nor random" "h.ini:9: \[basins\]: needs grid = … or random = N" "y_p = -1, 1"
one "no coordinate" "h.ini:9: \[basins\]: no coordinate to vary" "random = 4"
basins_spec "$T/h.ini" "800, 900" "y_p = -1, 1" "random = 600"
expect_refused "too many jobs" "h.ini:10: \[basins\]: 2 sweep points × 600 starts = 1200 jobs, more than --max-jobs = 1000" \
  "$G" expand "$T/h.ini" --max-jobs 1000
basins_spec "$T/h.ini" "800, 900" "y_p = -1, 1" "random = 4"
sed -i 's/^\[run\]$/[run]\ncontinuation = both/' "$T/h.ini"
expect_refused "continuation" "h.ini:4: continuation: \[basins\] (line 10) starts every job from a state of its own" \
  "$G" run "$T/h.ini" -o "$T/H" --quiet
[ ! -e "$T/H" ] || fail "a refused spec created its output directory"
expect_refused "attractors of no run" "spec.ini" "$G" attractors "$T/nothing"
expect_refused "attractors: unknown option" "unknown option '--foo'" "$G" attractors "$T/D1" --foo
expect_refused "attractors: no directory" "usage: gearsweep attractors DIR" "$G" attractors
expect_refused "attractors: two directories" "unexpected argument" "$G" attractors "$T/D1" "$T/D2"
cp -r "$T/D1" "$T/DX" && cp "$T/g.ini" "$T/DX/spec.ini"
expect_refused "attractors: another spec's journal" "journal belongs to another spec" "$G" attractors "$T/DX"
cmp -s "$T/D1/attractors.csv" "$T/DX/attractors.csv" || fail "a refused attractors run changed attractors.csv"
ok "hostile [basins] keys and values, and bad arguments to attractors: refused (FILE:LINE: KEY), exit 2"
