#!/bin/sh
# bench.sh — single-job benchmark of the integrator (issue 2).
#
# Builds build/bench_sim (make bench) and runs it: the paper's protocol job and the same
# job with bearing_clearance_um = 0, engine (default method, rtol 1e-8) beside the floor
# (plain Dormand–Prince 5(4) and plain fixed-step RK4 written in scripts/bench_sim.c),
# all in one run.  Prints the table and writes results/bench/sim.csv.
# Extra arguments go to bench_sim (e.g. --reps 3, --set switch_roots=false, --engine-only).
set -eu
cd "$(dirname "$0")/.."
make -s bench
mkdir -p results/bench
exec build/bench_sim --csv results/bench/sim.csv "$@"
