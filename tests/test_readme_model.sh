#!/usr/bin/env bash
# tier: fast
# test_readme_model.sh — the model is stated in src/MODEL.md, one "## N. Title" heading per
# section, and every section the repository cites exists there.  Comments cite it as
# "MODEL.md §N" (the one MODEL.md of the repository), the READMEs, `params`, plot titles and
# specs as "§N"; ranges read "§2–4" or "§3–§6".  A "§N.M" is a section of the paper (src/MODEL.md's
# table of sources cites the paper's §3.1), not of the model, and is left alone.
# Usage: tests/test_readme_model.sh [ROOT]   (ROOT: the tree to check, by default this repository)
set -u
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root" || exit 1
fail() { echo "FAIL: $*"; exit 1; }
model=src/MODEL.md
[ -f "$model" ] || fail "$model is missing"
others=$(find . -name MODEL.md -not -path ./$model -not -path './build/*' -not -path './.git/*')
[ -z "$others" ] || fail "more than one MODEL.md: $others (citations say \"MODEL.md\": there must be one)"
have=$(sed -n 's/^## \([0-9][0-9]*\)\. .*/\1/p' "$model" | sort -n | uniq)
[ -n "$have" ] || fail "$model has no '## N. Title' section headings"
# every text file of the tree: the repository's files, and new ones not yet committed
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  files=$(git ls-files -co --exclude-standard)
else
  files=$(find . -type f -not -path './build/*' -not -path './.git/*' | sed 's|^\./||')
fi
# FILE:LINE:§N or §N–M or §N–§M, each expanded to FILE:LINE N, one line per section
cited=$(tr '\n' '\0' <<< "$files" | xargs -0 grep -nIoE '§[0-9]+(\.[0-9]|(–§?[0-9]+))?' -- 2>/dev/null |
        awk -F: '{ s = $NF; if (s ~ /\.[0-9]$/) next
                   sub(/^§/, "", s); gsub(/§/, "", s); n = split(s, r, "–")
                   for (i = r[1]; i <= r[n]; i++) print $1 ":" $2, i }')
[ -n "$cited" ] || fail "no § citation found anywhere (the search is broken)"
bad=$(awk 'NR == FNR { ok[$1] = 1; next } !($2 in ok) { print "  " $1 ": §" $2 }' <(echo "$have") <(echo "$cited"))
if [ -n "$bad" ]; then
  echo "FAIL: cited sections that are no heading of $model (it has §$(echo $have | sed 's/ /, §/g')):"
  echo "$bad"
  exit 1
fi
n=$(wc -l <<< "$cited")
secs=$(awk '{ print $2 }' <<< "$cited" | sort -n | uniq | tr '\n' ' ')
echo "PASS: $model states §$(echo $have | sed 's/ /, §/g'); all $n citations (of sections ${secs% }) are among them"
