# shoot_common.inc — shared set-up of the `gearsweep shoot` shell tests (test_shoot_cli.sh,
# test_shoot_curves.sh, test_plot_branches.sh; sourced, not run): the program, the Debian
# Python, a scratch directory removed on exit, a failure count, and the model they shoot
# (b_b = 0, τ = 0: mesh-period orbits, seconds each).
set -u
bin=${GEARSWEEP:-build/gearsweep}
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
pass() { echo "PASS: $*"; }
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
base=(--set bearing_clearance_um=0 --set torque_fluct=0)
# shot_spec FILE RUN SWEEP: a run spec of that model into FILE, RUN and SWEEP the lines of
# its [run] and [sweep] sections (newline-separated).
shot_spec() {
  printf '[model]\nbearing_clearance_um = 0\ntorque_fluct = 0\n[run]\n%s\n[sweep]\n%s\n' "$2" "$3" >"$1"
}
