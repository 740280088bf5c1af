#!/usr/bin/env bash
# tier: fast, threads=2
# test_basins_sim_job.sh — `sim SPEC --job N` and `sim RUNDIR --job N` of a [basins] sweep
# run the job from its own starting state, as the sweep did: for every job of a 2 × 2 grid
# at two speeds and of a random-start sweep, sim's summary row is the sweep's row byte for
# byte, and the manifest records the state it started from.  A run directory of another
# spec is refused (exit 2) for a spec without continuation too.
. "$(dirname "$0")/sweep_common.inc"

check_rows() { # check_rows NAME SPEC RUNDIR: every job by sim SPEC --job and sim RUNDIR --job
  local name=$1 spec=$2 dir=$3 n j want got
  n=$(($(wc -l < "$dir/summary.csv") - 1))
  for j in $(seq 0 $((n - 1))); do
    want=$(awk -F, -v j="$j" 'NR > 1 && $1 == j' "$dir/summary.csv")
    for src in "$spec" "$dir"; do
      rm -rf "$T/sim"
      "$G" sim "$src" --job "$j" -o "$T/sim" > "$T/out" 2> "$T/err" || fail "$name: sim $src --job $j: $(cat "$T/err")"
      got=$(tail -n +2 "$T/sim/summary.csv")
      [ "$got" = "$want" ] || fail "$name: sim $src --job $j differs from the sweep's row:
    sim:   $got
    sweep: $want"
      grep -q "starts from start .* of its \[basins\]" "$T/out" || fail "$name: sim --job $j does not say its start: $(cat "$T/out")"
      grep -q '"start_state": \[' "$T/sim/manifest.json" || fail "$name: job $j: the manifest lacks start_state"
    done
  done
  echo "$n"
}

basins_spec "$T/g.ini" "900, 1000" "y_p = -30, 30" "x = -20, 20" "grid = 2, 2"
"$G" run "$T/g.ini" -o "$T/G" -j 2 --quiet || fail "run grid"
n=$(check_rows grid "$T/g.ini" "$T/G") || exit 1
ok "2 × 2 [basins] grid at 900 and 1000 r/min: all $n jobs re-run by sim SPEC/RUNDIR --job equal their rows"

basins_spec "$T/r.ini" "900, 1100" "y_p = -30, 30" "v_x = -0.5, 0.5" "random = 3" "seed = 5"
"$G" run "$T/r.ini" -o "$T/R" -j 2 --quiet || fail "run random"
n=$(check_rows random "$T/r.ini" "$T/R") || exit 1
ok "random-start sweep: all $n jobs re-run by sim SPEC/RUNDIR --job equal their rows"

# another spec's run directory: refused, also without continuation
tiny_spec "$T/other.ini"
"$G" run "$T/other.ini" -o "$T/O" --quiet || fail "run other"
for spec in "$T/g.ini" "$T/other.ini"; do
  other=$T/O; [ "$spec" = "$T/other.ini" ] && other=$T/G
  "$G" sim "$spec" --job 3 --from "$other" -o "$T/x" > "$T/out" 2> "$T/err"; rc=$?
  [ $rc -eq 2 ] || fail "sim $spec --job 3 --from another spec's run: exit $rc ($(cat "$T/err"))"
  grep -q "journal of another spec" "$T/err" || fail "--from another spec: $(cat "$T/err")"
  [ -e "$T/x" ] && fail "a refused sim created $T/x"
done
"$G" sim "$T/g.ini" --job 3 --from "$T/G" -o "$T/f3" > /dev/null || fail "sim --job 3 --from its own run"
[ "$(tail -n +2 "$T/f3/summary.csv")" = "$(awk -F, 'NR > 1 && $1 == 3' "$T/G/summary.csv")" ] || fail "--from its run: row differs"
ok "--from a run of another spec refused (exit 2) with and without continuation; of its own, the row"
echo "PASS: sim --job of a [basins] sweep re-runs the job from its own start"
