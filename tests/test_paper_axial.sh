#!/usr/bin/env bash
# tier: fast
# The paper's Figs. 10–11 cases (MODEL.md §10: n = 900, 1000, 1100 r/min, τ = 0, b_b = 0, the
# paper's protocol 0–3 s from rest, window 2.95–3 s): the pinion's axial p2p rises with speed,
# as in the paper, with both forms of the cone-angle thrust (MODEL.md §3, axial_force = static
# and dynamic).  Runs the shipped spec sweeps/paper/fig10_11_speed.ini and the same with
# [model] axial_force = dynamic, as `make paper` does (about 5 s on 2 cores).
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${GEARSWEEP:-build/gearsweep}
case "$bin" in /*) ;; *) bin="$PWD/$bin" ;; esac
cd "$root" || exit 1
[ -x "$bin" ] || { echo "FAIL: $bin not built (make)"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
spec=sweeps/paper/fig10_11_speed.ini
grep -q '^\[model\]' "$spec" || { echo "FAIL: $spec has no [model] section to add axial_force to"; exit 1; }
sed 's/^\[model\]$/[model]\naxial_force = dynamic/' "$spec" > "$tmp/dynamic.ini"
fails=0
for form in static dynamic; do
  case $form in static) s=$spec ;; dynamic) s=$tmp/dynamic.ini ;; esac
  if ! "$bin" run "$s" -o "$tmp/$form" --quiet > "$tmp/$form.log" 2>&1; then
    echo "FAIL: axial_force = $form: gearsweep run $s failed"; sed 's/^/    /' "$tmp/$form.log"; fails=$((fails + 1)); continue
  fi
  # speed and z_p p2p of each job, in speed order, by the header's column names
  rows=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
                  { print $col["speed_rpm"], $col["z_p_p2p_um"] }' "$tmp/$form/summary.csv" | sort -n)
  if [ "$(echo "$rows" | wc -l)" -ne 3 ]; then
    echo "FAIL: axial_force = $form: expected 3 jobs, got: $rows"; fails=$((fails + 1)); continue
  fi
  line=$(echo "$rows" | awk '{ printf "%s%s r/min %s um", sep, $1, $2; sep = ", " }')
  if echo "$rows" | awk 'NR > 1 && !($2 > prev) { bad = 1 } { prev = $2 } END { exit bad }'; then
    echo "PASS: axial_force = $form: z_p p2p rises with speed ($line)"
  else
    echo "FAIL: axial_force = $form: z_p p2p does not rise with speed ($line)"; fails=$((fails + 1))
  fi
done
[ "$fails" -eq 0 ]
