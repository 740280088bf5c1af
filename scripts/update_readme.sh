#!/usr/bin/env bash
# Replace the README's generated parts with their sources: the parameter table (between the
# params markers) with the program's own; the harmonic-balance bifurcation paragraph
# (between the hbm-bifurcations markers) with results/hbm/bifurcations.md, which
# scripts/hbm_figures.py computes from the run of the README's `hbm` command; and each
# shipped file shown between <!-- file:PATH --> and <!-- file:end --> with PATH.
set -euo pipefail
bin=${1:-build/gearsweep}
table=$(mktemp)
trap 'rm -f "$table"' EXIT
"$bin" params --markdown > "$table"
/usr/bin/env awk -v table="$table" -v bif="results/hbm/bifurcations.md" '
  /<!-- params:begin -->/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
  /<!-- params:end -->/ { skip = 0 }
  /<!-- hbm-bifurcations:begin -->/ { print; while ((getline line < bif) > 0) print line; skip = 1; next }
  /<!-- hbm-bifurcations:end -->/ { skip = 0 }
  !skip { print }' README.md |
/usr/bin/env awk '
  skip && /^<!-- file:end -->$/ { skip = 0 }
  !skip && /^<!-- file:.* -->$/ && $0 != "<!-- file:end -->" {
    print; f = $0; sub(/^<!-- file:/, "", f); sub(/ -->$/, "", f)
    print "```bash"; while ((getline line < f) > 0) print line; close(f); print "```"
    skip = 1; next }
  !skip { print }' > README.md.new
mv README.md.new README.md
