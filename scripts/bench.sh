#!/bin/sh
# bench.sh — the benchmarks: single job of the integrator, the sweep, and the tolerances.
#
# Single job: builds build/bench_sim (make bench) and runs it: the paper's protocol job and
# the same job with bearing_clearance_um = 0, engine (default method, rtol 1e-8) beside the
# floor (plain Dormand–Prince 5(4) and plain fixed-step RK4 written in scripts/bench_sim.c),
# all in one run.  Prints the table and writes results/bench/sim.csv; then the engine and
# the DP5 floor alone at rtol 1e-9 (results/bench/sim_rtol1e-9.csv).
# Sweep: scripts/bench_sweep.sh (sweeps/speed.ini thinned to 73 speeds, -j 1 / -j 2, fixed
# vs auto transient); prints its table and writes results/bench/sweep.csv (~10 min).
# Tolerances: scripts/bench_tol.sh (the same 73 speeds at the default tolerances, rtol 1e-6
# and the uniform atol_um = 1e-6, against rtol 1e-10); writes results/bench/tolerance.csv (~4 min).
#
# SUNDIALS: --sundials runs scripts/bench_sundials.sh instead (one job on Debian's and on
# the optimised SUNDIALS against the floor, XPPAUT as a peer, the overnight sweep on both
# builds; results/bench/sundials_job.csv, peer.csv, sundials_sweep.csv); the arguments
# after it go to that script (e.g. --reps 7 --baseline BIN).
#
# Usage: scripts/bench.sh [--sim-only | --sweep-only | --tol-only] [--sweep-reps N] [bench_sim args...]
#        scripts/bench.sh --sundials [bench_sundials.sh args...]
# Other arguments go to bench_sim (e.g. --reps 3, --set switch_roots=false, --engine-only).
set -eu
cd "$(dirname "$0")/.."
sim=1 sweep=1 tol=1 sweep_reps=3
while [ $# -gt 0 ]; do
  case $1 in
    --sim-only) sweep=0; tol=0; shift ;;
    --sweep-only) sim=0; tol=0; shift ;;
    --tol-only) sim=0; sweep=0; shift ;;
    --sundials) shift; exec scripts/bench_sundials.sh "$@" ;;
    --sweep-reps) sweep_reps=$2; shift 2 ;;
    *) break ;;
  esac
done
mkdir -p results/bench
if [ "$sim" = 1 ]; then
  make -s bench
  build/bench_sim --csv results/bench/sim.csv "$@"
  # the floor at a tighter rtol, to compare the default with it at the same accuracy
  build/bench_sim --core --set rtol=1e-9 --csv results/bench/sim_rtol1e-9.csv "$@"
fi
if [ "$sweep" = 1 ]; then
  scripts/bench_sweep.sh --reps "$sweep_reps"
fi
if [ "$tol" = 1 ]; then
  scripts/bench_tol.sh --reps "$sweep_reps"
fi
