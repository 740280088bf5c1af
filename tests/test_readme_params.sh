#!/usr/bin/env bash
# tier: fast
# The README's generated parts must be what they are generated from (regenerate them with
# `make readme`): the parameter table is `gearsweep params --markdown`, the harmonic-balance
# bifurcation paragraph is results/hbm/bifurcations.md (scripts/hbm_figures.py).
set -u
bin=${GEARSWEEP:-build/gearsweep}
readme=README.md
want=$("$bin" params --markdown) || { echo "FAIL: gearsweep params --markdown failed"; exit 1; }
have=$(sed -n '/<!-- params:begin -->/,/<!-- params:end -->/p' "$readme" | sed '1d;$d')
if [ "$want" != "$have" ]; then
  echo "FAIL: README.md parameter table is stale; run 'make readme'. Differences:"
  diff <(echo "$have") <(echo "$want") | head -20
  exit 1
fi
echo "PASS: README parameter table matches gearsweep params --markdown"
# the harmonic-balance bifurcation paragraph is the one scripts/hbm_figures.py computed
want=$(cat results/hbm/bifurcations.md) || { echo "FAIL: results/hbm/bifurcations.md missing"; exit 1; }
have=$(sed -n '/<!-- hbm-bifurcations:begin -->/,/<!-- hbm-bifurcations:end -->/p' "$readme" | sed '1d;$d')
if [ -z "$want" ] || [ "$want" != "$have" ]; then
  echo "FAIL: README.md's harmonic-balance bifurcations differ from results/hbm/bifurcations.md; run 'make readme'"
  diff <(echo "$have") <(echo "$want") | head -10
  exit 1
fi
if ! grep -qF "$want" results/hbm/README-section.md; then
  echo "FAIL: results/hbm/README-section.md does not quote results/hbm/bifurcations.md (rerun scripts/hbm_figures.py)"
  exit 1
fi
echo "PASS: README's harmonic-balance bifurcations are results/hbm/bifurcations.md"
