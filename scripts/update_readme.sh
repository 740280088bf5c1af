#!/usr/bin/env bash
# Replace the README's parameter table (between the params markers) with the program's own.
set -euo pipefail
bin=${1:-build/gearsweep}
table=$(mktemp)
"$bin" params --markdown > "$table"
/usr/bin/env awk -v table="$table" '
  /<!-- params:begin -->/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
  /<!-- params:end -->/ { skip = 0 }
  !skip { print }' README.md > README.md.new
mv README.md.new README.md
rm -f "$table"
