#!/usr/bin/env bash
# tier: fast, threads=2
# `gearsweep shoot` on the command line (b_b = 0, τ = 0: mesh-period orbits, seconds each):
#  - bad input is refused with a message naming the key, exit 2, and nothing is written:
#    p ≤ 0, only one of from/to, the [model] value outside from … to, an unknown option;
#  - no periodic orbit found (a chaotic speed, three Newton iterations): exit 1, a message
#    naming the parameter, and the files written;
#  - a start from a sweep's job (--from RUNDIR --job N) whose run had another [model] key is
#    refused (exit 2); from the run's own configuration one orbit at the job's speed, named
#    in branches.csv, whose y_p p2p (the observer of `sim`) equals `sim --job N`'s to 1e-5;
#  - a continuation both ways (two tasks) writes the same branch.csv, bifurcations.csv and
#    states.npy with -j 1 and -j 2 (results independent of the thread count), its rows are
#    continuous in the parameter, and it finds the period doubling near 893.3 r/min;
#  - an existing result directory is not overwritten without --force (exit 2), nor another
#    command's with it;
#  - a long continuation sent SIGTERM (twice at once, as timeout(1) does) stops at its next
#    point, writes the points it found (branch.csv short of the bound, branches.csv's end
#    saying "interrupted") and exits 130.
source "$(dirname "$0")/shoot_common.inc"

expect_refusal() { # what, expected text, args…
  local what=$1 text=$2
  shift 2
  local out=$tmp/refused
  rm -rf "$out"
  "$bin" shoot "$@" -o "$out" >"$tmp/stdout" 2>"$tmp/stderr"
  local rc=$?
  if [ "$rc" -eq 2 ] && grep -q -- "$text" "$tmp/stderr" && [ ! -e "$out/branch.csv" ]; then
    pass "$what: exit 2, '$(head -c 150 "$tmp/stderr")'"
  else
    fail "$what: exit $rc, stderr '$(cat "$tmp/stderr")' (wanted exit 2 naming '$text', nothing written)"
  fi
}
expect_refusal "period = 0" "period" "${base[@]}" --set period=0
expect_refusal "from without to" "give both from and to" "${base[@]}" --set from=700
expect_refusal "start outside the range" "outside from" "${base[@]}" --set from=700 --set to=900
expect_refusal "unknown option" "unknown option" "${base[@]}" --frobnicate

# no orbit: a chaotic speed of the defaults, Newton given three iterations
"$bin" shoot --set speed_rpm=1500 --set max_iters=3 -o "$tmp/none" >"$tmp/stdout" 2>"$tmp/stderr"
rc=$?
if [ "$rc" -eq 1 ] && grep -q "speed_rpm = 1500" "$tmp/stderr" && grep -q "no periodic orbit" "$tmp/stderr" &&
   [ -f "$tmp/none/branch.csv" ] && [ -f "$tmp/none/manifest.json" ]; then
  pass "no orbit: exit 1, '$(head -c 160 "$tmp/stderr")', files written"
else
  fail "no orbit: exit $rc, stderr '$(cat "$tmp/stderr")'"
fi

# a sweep's job as the start
shot_spec "$tmp/sweep.ini" $'t_end = 0.5\nrecord_from = 0.45\nlyapunov = 0' 'speed_rpm = 800, 810'
"$bin" run "$tmp/sweep.ini" -o "$tmp/sweep" --quiet >/dev/null 2>&1 || fail "the sweep for --from did not run"
expect_refusal "--from another configuration" "belongs to another configuration" --from "$tmp/sweep" --job 1 \
  --set backlash_um=20
"$bin" shoot --from "$tmp/sweep" --job 1 -o "$tmp/fromjob" >"$tmp/stdout" 2>"$tmp/stderr"
rc=$?
"$bin" sim "$tmp/sweep/spec.ini" --job 1 -o "$tmp/simjob" >/dev/null 2>&1
"$py" - "$tmp/fromjob" "$rc" "$tmp/simjob" <<'PY' || fails=$((fails + 1))
import csv, sys
d, rc, sim = sys.argv[1], int(sys.argv[2]), sys.argv[3]
rows = list(csv.DictReader(open(d + "/branch.csv")))
br = list(csv.DictReader(open(d + "/branches.csv")))
want = float(list(csv.DictReader(open(sim + "/summary.csv")))[0]["y_p_p2p_um"])
got = float(rows[0]["y_p_p2p_um"]) if rows else float("nan")
ok = rc == 0 and len(rows) == 1 and rows[0]["speed_rpm"] == "810" and "job 1" in br[0]["start_from"] \
     and abs(got - want) <= 1e-5 * want
print(("PASS" if ok else "FAIL") + ": --from RUNDIR --job 1: exit %d, one orbit at %s r/min, from %r, y_p p2p %.9g um "
      "(sim --job 1: %.9g um)" % (rc, rows[0]["speed_rpm"] if rows else "?", br[0]["start_from"] if br else "?", got, want))
sys.exit(0 if ok else 1)
PY

# a continuation both ways, one thread and two
for j in 1 2; do
  "$bin" shoot "${base[@]}" --set speed_rpm=893 --set from=890 --set to=896 --set step=0.5 -j $j \
    -o "$tmp/cont$j" >"$tmp/stdout$j" 2>"$tmp/stderr$j" || fail "continuation -j $j: exit $?: $(cat "$tmp/stderr$j")"
done
same=1
for f in branch.csv bifurcations.csv branches.csv states.npy multipliers.npy; do
  cmp -s "$tmp/cont1/$f" "$tmp/cont2/$f" || { same=0; fail "-j 1 and -j 2 differ in $f"; }
done
[ "$same" -eq 1 ] && pass "-j 1 and -j 2 write the same branch.csv, bifurcations.csv, branches.csv, states.npy, multipliers.npy"
"$py" - "$tmp/cont1" <<'PY' || fails=$((fails + 1))
import csv, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(d + "/branch.csv")))
lam = [float(r["speed_rpm"]) for r in rows]
bifs = [r for r in csv.DictReader(open(d + "/bifurcations.csv")) if r["kind"] == "pd"]
steps = [b - a for a, b in zip(lam, lam[1:])]
ok = abs(lam[0] - 890) < 1e-9 and abs(lam[-1] - 896) < 1e-9 and all(s > 0 for s in steps) and len(bifs) == 1 \
     and abs(float(bifs[0]["speed_rpm"]) - 893.31) < 0.05
print(("PASS" if ok else "FAIL") + ": 890–896 r/min both ways from 893: %d points from %.6g to %.6g, rising; "
      "period doublings at %s" % (len(rows), lam[0], lam[-1], [b["speed_rpm"] for b in bifs]))
sys.exit(0 if ok else 1)
PY

# the directory guard
"$bin" shoot "${base[@]}" --set speed_rpm=800 -o "$tmp/cont1" >/dev/null 2>"$tmp/stderr"
rc=$?
[ "$rc" -eq 2 ] && grep -q -- "--force" "$tmp/stderr" && pass "an existing shoot directory needs --force (exit 2)" ||
  fail "an existing shoot directory: exit $rc, $(cat "$tmp/stderr")"
"$bin" shoot "${base[@]}" --set speed_rpm=800 -o "$tmp/sweep" --force >/dev/null 2>"$tmp/stderr"
rc=$?
[ "$rc" -eq 2 ] && grep -q "gearsweep run" "$tmp/stderr" && [ -f "$tmp/sweep/journal.bin" ] &&
  pass "a sweep's directory is refused even with --force (exit 2), its files kept" ||
  fail "a sweep's directory with --force: exit $rc, $(cat "$tmp/stderr")"

# SIGTERM in a long continuation (700 → 4000 r/min in small steps: minutes): within 30 s
# exit 130, and what was found is written.  It comes twice at once, as timeout(1) sends it
# (to the command and to its process group): the second is the same one, not a request to
# exit at once
"$bin" shoot "${base[@]}" --set speed_rpm=700 --set from=700 --set to=4000 --set step=0.5 -o "$tmp/term" \
  >"$tmp/stdout" 2>"$tmp/stderr" &
pid=$!
sleep 4
kill -TERM $pid
kill -TERM $pid
for _ in $(seq 30); do kill -0 $pid 2>/dev/null || break; sleep 1; done
if kill -0 $pid 2>/dev/null; then
  kill -KILL $pid
  fail "SIGTERM: still running 30 s later"
else
  wait $pid
  rc=$?
  if [ "$rc" -eq 130 ] && grep -q "interrupted: the points found so far are written" "$tmp/stderr" &&
    "$py" - "$tmp/term" <<'EOF'
import csv, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(d + "/branch.csv")))
br = list(csv.DictReader(open(d + "/branches.csv")))
lam = [float(r["speed_rpm"]) for r in rows]
sys.exit(0 if len(rows) >= 2 and lam[0] == 700 and lam[-1] < 4000 and len(br) == 1 and "interrupted" in br[0]["end"]
         else 1)
EOF
  then
    pass "SIGTERM: exit 130 with $(($(wc -l <"$tmp/term/branch.csv") - 1)) points written, the branch ended 'interrupted'"
  else
    fail "SIGTERM: exit $rc, stderr '$(cat "$tmp/stderr")', files: $(ls "$tmp/term" 2>&1)"
  fi
fi
[ "$fails" -eq 0 ]
