#!/usr/bin/env bash
# tier: fast
# test_readme_slurm.sh — scripts/slurm/README.md explains the scripts beside it without copying
# them: it names every file of scripts/slurm/, quotes each script's usage line exactly as the
# script's header states it (the "#   USAGE" line under its title), names no scripts/slurm/
# file that does not exist, and holds no three consecutive lines of any script.
# Usage: tests/test_readme_slurm.sh [ROOT]   (ROOT: the tree to check, by default this repository)
set -u
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root" || exit 1
readme=scripts/slurm/README.md
fail() { echo "FAIL: $*"; exit 1; }
[ -f "$readme" ] || fail "$readme is missing"
n=0
for f in scripts/slurm/*; do
  [ "$f" = "$readme" ] && continue
  name=${f#scripts/slurm/}
  grep -qF "\`$name\`" "$readme" || fail "$readme does not name $name"
  # the usage line: the first "#   ..." line of the header, without a trailing "  (…)" note
  usage=$(sed -n '2,6{/^#   [^ ]/{s/^#   //;s/  *(.*$//;p;q}}' "$f")
  [ -n "$usage" ] || fail "$f has no usage line (#   USAGE) in its header"
  grep -qF "\`$usage\`" "$readme" || fail "$readme does not quote $name's usage exactly: \`$usage\`"
  # no three consecutive non-blank lines of the script in the README
  copied=$(awk 'BEGIN { r = "\n" } NR == FNR { r = r $0 "\n"; next }
                NF { w[++k] = $0 }
                END { for (i = 1; i + 2 <= k; i++)
                        if (index(r, "\n" w[i] "\n" w[i+1] "\n" w[i+2] "\n")) { print i ": " w[i]; exit } }' "$readme" "$f")
  [ -z "$copied" ] || fail "$readme copies lines of $name (from its non-blank line $copied)"
  n=$((n + 1))
done
for p in $(grep -oE 'scripts/slurm/[A-Za-z0-9_.]+' "$readme" | sort -u); do
  [ -e "$p" ] || fail "$readme names $p, which does not exist"
done
echo "PASS: $readme names and quotes the usage of all $n scripts of scripts/slurm/ and copies none"
