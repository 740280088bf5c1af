#!/usr/bin/env bash
# tier: fast
# The model is stated in the README (## The model, one "### §N" heading per section), so a
# clone stands alone: every section that the code, scripts, specs, tests or the README cite —
# as "MODEL.md §N" in comments, "§N" in user-facing text — must be one of its headings.
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root" || exit 1
have=$(sed -n '/^## The model/,/^## [^T]/p' README.md | sed -n 's/^### §\([0-9][0-9]*\) .*/\1/p' | sort -n | uniq)
if [ -z "$have" ]; then echo "FAIL: README.md has no '## The model' part with '### §N' headings"; exit 1; fi
cited=$( { grep -rhoE 'MODEL\.md §[0-9]+(–§?[0-9]+)?' src include scripts tests sweeps Makefile
           grep -hoE '§[0-9]+(–§?[0-9]+)?' README.md scripts/plot.py; } |
         grep -oE '[0-9]+(–§?[0-9]+)?' | tr -d '§' |
         awk -F'–' '{ if (NF == 2) for (i = $1; i <= $2; i++) print i; else print $1 }' | sort -n | uniq)
missing=$(comm -13 <(echo "$have") <(echo "$cited"))
if [ -n "$missing" ]; then
  echo "FAIL: sections cited but not in README's model part: §$(echo $missing | sed 's/ /, §/g')"
  exit 1
fi
echo "PASS: README states the model in §$(echo $have | sed 's/ /, §/g'); every cited section ($(echo $cited | wc -w)) is there"
