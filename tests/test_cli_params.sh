#!/usr/bin/env bash
# tier: fast
# Plain `gearsweep params` (what a terminal shows): every [model] and [run] key's line holds
# its range exactly as `params --markdown` gives it, and the columns (value, unit, range,
# meaning) start at the same character column on every line — counted in characters, so
# that units written in UTF-8 (μm, kg m²) line up with ASCII ones.  Same for [derived].
set -u
bin=${GEARSWEEP:-build/gearsweep}
py=/usr/bin/python3
plain=$(mktemp) md=$(mktemp)
trap 'rm -f "$plain" "$md"' EXIT
"$bin" params >"$plain" || { echo "FAIL: gearsweep params failed"; exit 1; }
"$bin" params --markdown >"$md" || { echo "FAIL: gearsweep params --markdown failed"; exit 1; }
"$py" - "$plain" "$md" <<'PY'
import sys
plain = open(sys.argv[1], encoding="utf-8").read().split("\n")
md = open(sys.argv[2], encoding="utf-8").read().split("\n")
fails = 0
def check(ok, msg):
    global fails
    print(("PASS: " if ok else "FAIL: ") + msg)
    fails += not ok
# Markdown rows of the key tables: | `key` | symbol | unit | value | range | meaning |
keys = {}
for row in md:
    cells = [c.strip() for c in row.split(" | ")]
    if row.startswith("| `") and len(cells) == 6:
        keys[cells[0].strip("|` ")] = (cells[2], cells[3], cells[4].replace("\\|", "|"), cells[5].rstrip(" |"))
check(len(keys) > 30, "%d keys in the Markdown tables" % len(keys))
section, starts, missing = None, {}, []
for line in plain:
    if line.startswith("["):
        section = line.split("]")[0] + "]"
        continue
    name = line.split("=")[0].strip()
    if section in ("[model]", "[run]", "[hbm]") and name in keys:
        unit, value, rng, meaning = keys[name]
        cols = []
        pos = 0
        for field in (value, unit, rng, meaning):
            if field == "":
                cols.append(None)
                continue
            i = line.find(field, pos)
            if i < 0:
                missing.append("%s: %r not in %r" % (name, field, line))
                break
            cols.append(i)  # str indices count code points, not bytes
            pos = i + len(field)
        starts.setdefault(section, []).append((name, cols))
        keys[name] = None
check(not missing, "every line shows value, unit, range and meaning%s" % ("" if not missing else ": " + "; ".join(missing[:3])))
left = [k for k, v in keys.items() if v is not None]
check(not left, "every key of --markdown is listed%s" % (": missing " + ", ".join(left) if left else ""))
for section, rows in starts.items():
    for f, what in enumerate(("value", "unit", "range", "meaning")):
        at = set(c[f] for _, c in rows if len(c) > f and c[f] is not None)
        if not at and what == "unit":
            continue  # a section of unitless keys ([hbm]) has no unit column to line up
        check(len(at) == 1, "%s: the %s column starts at one character column (%s)" % (section, what, sorted(at)))
# [derived]: name = value unit symbol; the symbol column lines up whatever the unit
# (μm for h_y, deg for alpha_t, none for eps_alpha).
der, at = False, set()
for line in plain:
    if line.startswith("[derived]"):
        der = True
        continue
    if der and not line.strip():
        break
    if der:
        sym = line.split()[-1]
        at.add(line.rindex(sym))
check(len(at) == 1, "[derived]: the symbol column starts at one character column (%s)" % sorted(at))
sys.exit(1 if fails else 0)
PY
