#!/usr/bin/env bash
# tier: fast
# The README's command synopsis (the code block under "## Commands") and the program's
# usage text (`gearsweep --help`) list the same commands with the same options.
set -u
bin=${GEARSWEEP:-build/gearsweep}
usage=$("$bin" --help | sed -n 's/^  \([a-z][a-z]*\) /\1 /p' | tr -s ' ' | sort)
# the synopsis is the section's first code block (the lines before its closing fence)
readme=$(sed -n '/^## Commands/,/^## /p' README.md | awk '/^```/ { n++; next } n == 1' |
         sed -n 's/^gearsweep  *//p' | tr -s ' ' | sort)
if [ -z "$usage" ] || [ -z "$readme" ]; then
  echo "FAIL: no synopsis found (usage: ${#usage} chars, README: ${#readme} chars)"; exit 1
fi
if [ "$usage" != "$readme" ]; then
  echo "FAIL: README's command synopsis differs from gearsweep --help (< README, > usage):"
  diff <(echo "$readme") <(echo "$usage") | sed 's/^/    /'
  exit 1
fi
echo "PASS: README's synopsis of $(echo "$usage" | wc -l) commands matches gearsweep --help"
