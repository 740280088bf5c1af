#!/usr/bin/env bash
# tier: fast
# The docs' generated parts must be what they are generated from (regenerate them with
# `make readme`): the parameter table of sweeps/README.md is `gearsweep params --markdown`,
# the harmonic-balance bifurcation paragraph of results/hbm/README.md is
# results/hbm/bifurcations.md (scripts/hbm_figures.py), and scripts/params.json, the key table
# scripts/gsresult.py reads, is `gearsweep params --json`.
set -u
bin=${GEARSWEEP:-build/gearsweep}
# the lines between <!-- NAME:begin --> and <!-- NAME:end --> of FILE
block() { sed -n "/^<!-- $2:begin -->\$/,/^<!-- $2:end -->\$/p" "$1" | sed '1d;$d'; }
want=$("$bin" params --markdown) || { echo "FAIL: gearsweep params --markdown failed"; exit 1; }
have=$(block sweeps/README.md params)
if [ -z "$have" ] || [ "$want" != "$have" ]; then
  echo "FAIL: sweeps/README.md's parameter table is missing or stale; run 'make readme'. Differences:"
  diff <(echo "$have") <(echo "$want") | head -20
  exit 1
fi
echo "PASS: sweeps/README.md's parameter table matches gearsweep params --markdown"
want=$("$bin" params --json) || { echo "FAIL: gearsweep params --json failed"; exit 1; }
if [ "$want" != "$(cat scripts/params.json 2>/dev/null)" ]; then
  echo "FAIL: scripts/params.json is missing or stale; run 'make readme'. Differences:"
  diff <(cat scripts/params.json 2>/dev/null) <(echo "$want") | head -10
  exit 1
fi
echo "PASS: scripts/params.json is gearsweep params --json"
want=$(cat results/hbm/bifurcations.md) || { echo "FAIL: results/hbm/bifurcations.md missing"; exit 1; }
have=$(block results/hbm/README.md hbm-bifurcations)
if [ -z "$want" ] || [ "$want" != "$have" ]; then
  echo "FAIL: results/hbm/README.md's harmonic-balance bifurcations differ from results/hbm/bifurcations.md; run 'make readme'"
  diff <(echo "$have") <(echo "$want") | head -10
  exit 1
fi
if ! grep -qF "$want" results/hbm/README-section.md; then
  echo "FAIL: results/hbm/README-section.md does not quote results/hbm/bifurcations.md (rerun scripts/hbm_figures.py)"
  exit 1
fi
echo "PASS: results/hbm/README.md's harmonic-balance bifurcations are results/hbm/bifurcations.md"
