#!/usr/bin/env bash
# tier: fast
# Plain `gearsweep params` (what a terminal shows): every key's line (by section) holds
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
keys, md_section = {}, None
for row in md:
    if row.startswith("**["):
        md_section = row.split("**")[1]
    cells = [c.strip() for c in row.split(" | ")]
    if row.startswith("| `") and len(cells) == 6:
        keys[(md_section, cells[0].strip("|` "))] = (cells[2], cells[3], cells[4].replace("\\|", "|"), cells[5].rstrip(" |"))
check(len(keys) > 30, "%d keys in the Markdown tables" % len(keys))
section, starts, missing = None, {}, []
for line in plain:
    if line.startswith("["):
        section = line.split("]")[0] + "]"
        continue
    name = line.split("=")[0].strip()
    if section in ("[model]", "[run]", "[hbm]", "[shoot]") and (section, name) in keys:
        unit, value, rng, meaning = keys[(section, name)]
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
        keys[(section, name)] = None
check(not missing, "every line shows value, unit, range and meaning%s" % ("" if not missing else ": " + "; ".join(missing[:3])))
left = ["%s %s" % k for k, v in keys.items() if v is not None]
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
rc_plain=$?
# `params --json` (the key table scripts/gsresult.py reads): the same keys, symbols, units and
# values as --markdown, in its four sections; --set shows in it; the derived quantities match
# the Markdown's; --markdown with --json is refused with exit 2.
json=$(mktemp) json_set=$(mktemp)
trap 'rm -f "$plain" "$md" "$json" "$json_set"' EXIT
"$bin" params --json >"$json" || { echo "FAIL: gearsweep params --json failed"; exit 1; }
"$bin" params --json --set speed_rpm=1500 --set method=bdf --set switch_roots=true >"$json_set" ||
  { echo "FAIL: gearsweep params --json --set … failed"; exit 1; }
"$py" - "$md" "$json" "$json_set" <<'PY'
import json, math, sys
md = open(sys.argv[1], encoding="utf-8").read().split("\n")
d, ds = (json.load(open(p, encoding="utf-8")) for p in sys.argv[2:4])
fails = 0
def check(ok, msg):
    global fails
    print(("PASS: " if ok else "FAIL: ") + msg)
    fails += not ok
def same(md_value, v, rel=1e-9):
    if isinstance(v, bool):
        return md_value == ("true" if v else "false")
    if isinstance(v, str):
        return md_value == v
    if v is None:
        return md_value == "nan"
    return math.isclose(float(md_value), v, rel_tol=rel, abs_tol=0.0)
sections = {"**[model]**": "model", "**[run]**": "run", "**[hbm]**": "hbm", "**[shoot]**": "shoot", "**Derived**": "derived",
            "**Linearised": None}
section, bad, n = None, [], 0
for row in md:
    head = row.split(" ")[0]
    if head in sections:
        section = sections[head]
        continue
    cells = [c.strip() for c in row.strip("|").split(" | ")]
    if section in ("model", "run", "hbm", "shoot") and row.startswith("| `"):
        key, sym, unit, value = cells[0].strip("`"), cells[1], cells[2], cells[3]
        got = d["parameters"][section].get(key)
    elif section == "derived" and len(cells) == 4 and not row.startswith("|---") and cells[0] != "quantity":
        key, sym, unit, value = cells
        got = d["derived"].get(key)
    else:
        continue
    n += 1
    # the Markdown prints derived quantities to 6 digits (%.6g), keys as they were given
    rel = 5e-6 if section == "derived" else 1e-9
    if got is None or got["symbol"] != sym or got["unit"] != unit or not same(value, got["value"], rel):
        bad.append("%s.%s: --markdown %r, --json %r" % (section, key, (sym, unit, value), got))
count = sum(len(v) for v in d["parameters"].values()) + len(d["derived"])
check(n > 70 and not bad and n == count,
      "--json holds the %d keys and derived quantities of --markdown (%d) with their symbols, units and values%s"
      % (count, n, ": " + "; ".join(bad[:3]) if bad else ""))
check(ds["parameters"]["model"]["speed_rpm"]["value"] == 1500 and ds["parameters"]["run"]["method"]["value"] == "bdf"
      and ds["parameters"]["run"]["switch_roots"]["value"] is True
      and math.isclose(ds["derived"]["omega_m"]["value"], 45 * 2 * math.pi * 1500 / 60, rel_tol=1e-12),
      "--set shows in --json (speed_rpm 1500, method bdf, switch_roots true, ω_m = z_p 2π n / 60)")
sys.exit(1 if fails else 0)
PY
rc_json=$?
"$bin" params --json --markdown >/dev/null 2>"$json"
rc=$?
if [ $rc -eq 2 ] && grep -q -- '--markdown and --json' "$json"; then
  echo "PASS: params --json --markdown is refused (exit 2)"
else
  echo "FAIL: params --json --markdown: exit $rc, $(cat "$json")"; rc_json=1
fi
[ $rc_plain -eq 0 ] && [ $rc_json -eq 0 ]
