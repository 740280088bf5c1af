#!/usr/bin/env bash
# The README's parameter table must be exactly what `gearsweep params --markdown` prints
# (regenerate it with `make readme`).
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
