#!/usr/bin/env bash
# tier: fast, threads=2
# test_sim_outputs.sh — output directories that protect themselves: `sim` and `hbm` refuse a
# directory that holds another command's results even with --force (and leave it as it
# was), overwrite their own only with --force; `merge` into a used directory names no
# --force it lacks; `sim` and `hbm` write manifest.json (command, command line, version,
# every parameter as run, the keys given), and plot.py titles a sim by it.
. "$(dirname "$0")/sweep_common.inc"
have_numpy || fail "$NUMPY cannot import numpy (make test installs python3-numpy)"
SIM="--set t_end=0.05 --set record_from=0.04"
HBM="--set torque_fluct=0 --set bearing_clearance_um=0"
snapshot() { (cd "$1" && find . -type f | sort | xargs sha256sum) > "$2"; }

tiny_spec "$T/tiny.ini"
"$G" run "$T/tiny.ini" -o "$T/sweep" -j 2 --quiet || fail "run"
"$G" hbm $HBM -o "$T/hbm" > /dev/null || fail "hbm"
# shellcheck disable=SC2086
"$G" sim $SIM -o "$T/sim" > /dev/null || fail "sim"
for victim in sweep hbm sim; do snapshot "$T/$victim" "$T/$victim.before"; done

refused() { # refused NAME WHO DIR CMD...: exit 2, the message names WHO's results, DIR unchanged
  local name=$1 who=$2 dir=$3; shift 3
  "$@" > "$T/out" 2> "$T/err"; local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2 ($(cat "$T/err"))"
  grep -qF "holds the results of \`gearsweep $who\`" "$T/err" || fail "$name: message: $(cat "$T/err")"
  snapshot "$T/$dir" "$T/$dir.after"
  cmp -s "$T/$dir.before" "$T/$dir.after" || fail "$name: $dir was changed"
  ok "$name: $(cat "$T/err")"
}
# shellcheck disable=SC2086
refused "sim --force into a sweep" run sweep "$G" sim $SIM -o "$T/sweep" --force
# shellcheck disable=SC2086
refused "sim into a sweep" run sweep "$G" sim $SIM -o "$T/sweep"
# shellcheck disable=SC2086
refused "sim --force into an hbm directory" hbm hbm "$G" sim $SIM -o "$T/hbm" --force
# shellcheck disable=SC2086
refused "hbm --force into a sweep" run sweep "$G" hbm $HBM -o "$T/sweep" --force
# shellcheck disable=SC2086
refused "hbm --force into a sim directory" sim sim "$G" hbm $HBM -o "$T/sim" --force
# a sweep directory whose manifest is gone is still a sweep's (its journal)
cp -r "$T/sweep" "$T/sweep2"; rm "$T/sweep2/manifest.json"; snapshot "$T/sweep2" "$T/sweep2.before"
# shellcheck disable=SC2086
refused "sim --force into a sweep without manifest" run sweep2 "$G" sim $SIM -o "$T/sweep2" --force

# its own results: refused without --force, overwritten with it
# shellcheck disable=SC2086
"$G" sim $SIM -o "$T/sim" > /dev/null 2> "$T/err" && fail "sim over its own results without --force"
grep -qF -- "--force overwrites them" "$T/err" || fail "sim over its own results: $(cat "$T/err")"
# shellcheck disable=SC2086
"$G" sim $SIM --set speed_rpm=1200 -o "$T/sim" --force > /dev/null || fail "sim --force over its own results"
ok "sim overwrites its own results with --force only"

# merge into a used directory: refused, and the message offers no --force
"$G" run "$T/tiny.ini" -o "$T/sh1" --shard 1/2 --quiet && "$G" run "$T/tiny.ini" -o "$T/sh2" --shard 2/2 --quiet ||
  fail "shards"
mkdir -p "$T/used" && echo keep > "$T/used/notes.txt"
"$G" merge "$T/sh1" "$T/sh2" -o "$T/used" > /dev/null 2> "$T/err" && fail "merge into a used directory"
grep -q -- "--force" "$T/err" && fail "merge suggests a --force it does not have: $(cat "$T/err")"
[ "$(cat "$T/used/notes.txt")" = keep ] || fail "merge changed the used directory"
ok "merge into a used directory: $(cat "$T/err")"

# the manifests: valid JSON, what ran, what was given, how it was called
"$NUMPY" - "$T/sim/manifest.json" "$T/hbm/manifest.json" "$G" <<'PY' || fail "manifests"
import json, subprocess, sys
sim, hbm = (json.load(open(p)) for p in sys.argv[1:3])
version = subprocess.run([sys.argv[3], "--version"], capture_output=True, text=True).stdout.splitlines()[0].split()[-1]
for m, cmd in ((sim, "sim"), (hbm, "hbm")):
    assert m["program"] == "gearsweep" and m["command"] == cmd and m["version"] == version, m
    assert (" %s " % cmd) in m["command_line"], m["command_line"]
    assert set(m["parameters"]) == {"model", "run", "hbm", "shoot"}, m["parameters"].keys()
# the SUNDIALS the process ran on (test_sundials_info.sh checks it against the loader's)
assert sim["sundials"]["version"] and hbm["sundials"] == sim["sundials"], (sim["sundials"], hbm.get("sundials"))
assert sim["parameters"]["model"]["speed_rpm"] == 1200 and sim["given"]["speed_rpm"] == 1200, sim["given"]
assert sim["parameters"]["run"]["t_end"] == 0.05 and sim["set"][-1] == "speed_rpm=1200", sim["set"]
assert "te_um" not in sim["given"] and sim["parameters"]["model"]["te_um"] == 20
assert hbm["given"] == {"bearing_clearance_um": 0, "torque_fluct": 0}, hbm["given"]
assert hbm["parameters"]["hbm"]["from"] is None        # NaN (one point) as JSON null
print("ok: manifests of sim and hbm (%d keys as run)" % sum(len(v) for v in sim["parameters"].values()))
PY
# a spec's text and hash go in as well
printf '[model]\nte_um = 15\n' > "$T/one.ini"
# shellcheck disable=SC2086
"$G" sim "$T/one.ini" $SIM -o "$T/sim_spec" > /dev/null || fail "sim SPEC"
"$NUMPY" -c "
import json, sys
m = json.load(open('$T/sim_spec/manifest.json'))
assert m['spec'] == open('$T/one.ini').read() and m['spec_hash'].startswith('fnv1a64:'), m
assert m['given'] == {'te_um': 15, 't_end': 0.05, 'record_from': 0.04}, m['given']
" || fail "sim manifest of a spec"
ok "sim SPEC: the manifest holds the spec's text and hash"

# plot titles come from the manifest, not the directory's name
if "$NUMPY" -c 'import matplotlib' 2>/dev/null; then
  "$NUMPY" -c "
import sys; sys.path.insert(0, 'scripts')
import plot
label, fixed = plot.sim_label('$T/sim')
assert label == 'gearsweep sim' and 'n = 1200 r/min' in fixed and 'sim' not in fixed, (label, fixed)
print('ok: plot title of a sim: %s, %s' % (label, fixed))
" || fail "plot.py's sim title"
else
  fail "$NUMPY cannot import matplotlib (make test installs it)"
fi
echo "PASS: sim and hbm outputs protect themselves and record how they were made"
