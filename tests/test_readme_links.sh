#!/usr/bin/env bash
# tier: fast
# test_readme_links.sh — every relative link and image of the repository's Markdown files points
# at a file that exists, and every #anchor at a heading of its file (GitHub's anchors:
# lower case, punctuation dropped, spaces as hyphens, a repeated heading's anchor suffixed -1,
# -2, …).  Links to other sites (http:, https:, mailto:) are not followed.
# Usage: tests/test_readme_links.sh [ROOT]   (ROOT: the tree to check, by default this repository)
set -u
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root" || exit 1
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  files=$(git ls-files -co --exclude-standard '*.md')
else
  files=$(find . -name '*.md' -not -path './build/*' -not -path './.git/*' | sed 's|^\./||')
fi
/usr/bin/python3 - $files <<'PY'
import os, re, sys

def anchors(path):
    seen, out = {}, set()
    fence = False
    for line in open(path, encoding="utf-8"):
        if line.startswith("```"):
            fence = not fence
        m = None if fence else re.match(r"#{1,6} +(.*?) *#* *$", line)
        if not m:
            continue
        slug = re.sub(r"[^\w\- ]", "", m.group(1).lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out

bad, n = [], 0
cache = {}
for path in sys.argv[1:]:
    text = open(path, encoding="utf-8").read()
    text = re.sub(r"^```.*?^```", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S | re.M)
    text = re.sub(r"`[^`\n]*`", lambda m: " " * len(m.group(0)), text)
    for m in re.finditer(r"!?\[[^\]]*\]\(([^)\s]+)\)", text):
        target = m.group(1)
        if re.match(r"[a-z]+:", target):
            continue
        n += 1
        line = text.count("\n", 0, m.start()) + 1
        name, _, frag = target.partition("#")
        dest = os.path.normpath(os.path.join(os.path.dirname(path), name)) if name else path
        if not os.path.exists(dest):
            bad.append(f"{path}:{line}: {target}: no such file")
            continue
        if frag:
            if not dest.endswith(".md"):
                bad.append(f"{path}:{line}: {target}: an anchor into a file that is not Markdown")
                continue
            if dest not in cache:
                cache[dest] = anchors(dest)
            if frag not in cache[dest]:
                bad.append(f"{path}:{line}: {target}: no heading with that anchor in {dest}")
if bad:
    print("FAIL: broken links:\n  " + "\n  ".join(bad))
    sys.exit(1)
print(f"PASS: all {n} relative links of {len(sys.argv) - 1} Markdown files resolve")
PY
