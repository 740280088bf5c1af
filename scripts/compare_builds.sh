#!/usr/bin/env bash
# compare_builds.sh — do two gearsweep binaries give the same results, byte for byte?
#
# Runs the reference runs with both binaries and compares every result file with cmp:
#   smoke         sweeps/smoke.ini, -j 2 (summary.csv, poincare.npy, timeseries_3.npy)
#   continuation  sweeps/speed_both.ini (continuation = both, transient = auto, λ₁ on)
#                 thinned to 800:1600:100 r/min, -j 2 (summary.csv, poincare.npy)
# and with --full also
#   sim_*         `sim` of the defaults and of its levers: b_b = 0 with atol_um = 1e-6,
#                 switch_roots = true, erk_table = dormand_prince, method = rk4,
#                 method = bdf, the rectangular mesh stiffness, transient = auto with
#                 λ₁ (summary.csv, timeseries.npy, spectrum.csv)
#   overnight     sweeps/speed.ini thinned to 400:4000:50 (73 jobs), -j 2, λ₁ on
# Manifests and timing.csv differ by nature (command line, SUNDIALS, wall times) and are
# not compared.  Prints one line per run; exit 0 when every file is identical, 1 when one
# differs (named), 2 on bad usage.
#
# Usage: scripts/compare_builds.sh [--full] BIN_A BIN_B
#   e.g. Debian's SUNDIALS against the optimised one (tests/test_sundials_builds.sh), or a
#   change of the engine against the build before it.
set -euo pipefail
cd "$(dirname "$0")/.."
full=0
[ "${1:-}" = --full ] && { full=1; shift; }
[ $# -eq 2 ] || { echo "usage: scripts/compare_builds.sh [--full] BIN_A BIN_B" >&2; exit 2; }
a=$(realpath "$1") b=$(realpath "$2")
for x in "$a" "$b"; do [ -x "$x" ] || { echo "compare_builds: $x is not an executable" >&2; exit 2; }; done
tmp=$(mktemp -d "${TMPDIR:-/tmp}/gearsweep-compare.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

# thinned SPEC NEW_AXIS OUT: SPEC with its [sweep] speed_rpm replaced
thinned() { sed "s/^speed_rpm[ \t]*=.*/speed_rpm = $2/" "$1" > "$3"; }
thinned sweeps/speed_both.ini 800:1600:100 "$tmp/continuation.ini"
thinned sweeps/speed.ini 400:4000:50 "$tmp/overnight.ini"

differ=0
# same NAME FILE...: cmp each FILE of the run NAME between the two binaries' directories
same() {
  local name=$1 f bad=
  shift
  for f in "$@"; do
    [ -e "$tmp/A/$name/$f" ] || [ -e "$tmp/B/$name/$f" ] || continue
    cmp -s "$tmp/A/$name/$f" "$tmp/B/$name/$f" || bad="$bad $f"
  done
  if [ -n "$bad" ]; then echo "compare_builds: $name: DIFFERENT:$bad"; differ=1; else echo "compare_builds: $name: identical ($*)"; fi
}
# both NAME ARGS...: `gearsweep ARGS -o DIR` with each binary
both() {
  local name=$1 side bin
  shift
  for side in A B; do
    bin=$a
    [ $side = B ] && bin=$b
    mkdir -p "$tmp/$side"
    "$bin" "$@" -o "$tmp/$side/$name" > "$tmp/$side/$name.log" 2>&1 ||
      { cat "$tmp/$side/$name.log" >&2; echo "compare_builds: $name failed with $bin" >&2; exit 1; }
  done
}

both smoke run sweeps/smoke.ini -j 2 --quiet
same smoke summary.csv poincare.npy timeseries_3.npy
both continuation run "$tmp/continuation.ini" -j 2 --quiet
same continuation summary.csv poincare.npy
if [ "$full" = 1 ]; then
  sims=("defaults|"
        "bb0_atol|--set bearing_clearance_um=0 --set atol_um=1e-6"
        "switch_roots|--set switch_roots=true"
        "dormand_prince|--set erk_table=dormand_prince"
        "rk4|--set method=rk4"
        "bdf|--set method=bdf --set t_end=0.5 --set record_from=0.45"
        "rectangular|--set mesh_k_shape=rectangular"
        "auto_lyapunov|--set transient=auto --set record_periods=8 --set lyapunov=1")
  for c in "${sims[@]}"; do
    name=sim_${c%%|*}
    # shellcheck disable=SC2086
    both "$name" sim ${c#*|}
    same "$name" summary.csv timeseries.npy spectrum.csv
  done
  both overnight run "$tmp/overnight.ini" -j 2 --quiet
  same overnight summary.csv poincare.npy
fi
exit "$differ"
