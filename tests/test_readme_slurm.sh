#!/usr/bin/env bash
# tier: fast
# test_readme_slurm.sh — every file the README shows between <!-- file:PATH --> and <!-- file:end -->
# (the scripts/slurm/ files) is shown exactly as it is in the repository (`make readme`
# copies them in), and the README shows all of scripts/slurm/.
set -u
readme=README.md
fail() { echo "FAIL: $*"; exit 1; }
shown=$(sed -n 's/^<!-- file:\(.*\) -->$/\1/p' "$readme" | grep -vx end)
for f in scripts/slurm/*; do
  grep -qx "$f" <<< "$shown" || fail "README.md does not show $f (add <!-- file:$f --> <!-- file:end -->, make readme)"
done
for f in $shown; do
  [ -f "$f" ] || fail "README.md shows $f, which does not exist"
  block=$(sed -n "\\|^<!-- file:$f -->\$|,\\|^<!-- file:end -->\$|p" "$readme" | sed '1,2d' | head -n -2)
  [ "$(sed -n "\\|^<!-- file:$f -->\$|{n;p}" "$readme")" = '```bash' ] || fail "README.md: $f is not in a bash block"
  if [ "$block" != "$(cat "$f")" ]; then
    echo "FAIL: README.md shows another text than $f; run 'make readme'. Differences:"
    diff <(echo "$block") "$f" | head -20
    exit 1
  fi
done
echo "PASS: README.md shows $(wc -w <<< "$shown") files exactly as they are: $(echo $shown)"
