#!/usr/bin/env bash
# Replace the generated parts of the docs with their sources: the parameter table of
# sweeps/README.md (between the params markers) with the program's own, and the
# harmonic-balance bifurcation paragraph of results/hbm/README.md (between the
# hbm-bifurcations markers) with results/hbm/bifurcations.md, which scripts/hbm_figures.py
# computes from the run of the `hbm` example; and write scripts/params.json, the key table
# (`params --json`) that scripts/gsresult.py reads.  tests/test_readme_params.sh checks all three.
set -euo pipefail
bin=${1:-build/gearsweep}
table=$(mktemp)
trap 'rm -f "$table"' EXIT
"$bin" params --markdown > "$table"
# replace FILE's block between <!-- NAME:begin --> and <!-- NAME:end --> with SOURCE's text
fill() {
  local file=$1 name=$2 source=$3
  grep -q "^<!-- $name:begin -->\$" "$file" || { echo "update_readme.sh: $file has no <!-- $name:begin --> marker" >&2; exit 1; }
  awk -v src="$source" -v b="<!-- $name:begin -->" -v e="<!-- $name:end -->" '
    $0 == b { print; while ((getline line < src) > 0) print line; skip = 1; next }
    $0 == e { skip = 0 }
    !skip { print }' "$file" > "$file.new"
  mv "$file.new" "$file"
}
fill sweeps/README.md params "$table"
fill results/hbm/README.md hbm-bifurcations results/hbm/bifurcations.md
"$bin" params --json > scripts/params.json.new
mv scripts/params.json.new scripts/params.json
