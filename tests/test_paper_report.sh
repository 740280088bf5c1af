#!/usr/bin/env bash
# tier: fast
# scripts/paper_report.py (the `make paper` report, MODEL.md §10) around its criteria (those
# are tests/test_paper_criteria.py's): every spec of sweeps/paper/ expands (`gearsweep
# expand`), so do the dynamic-thrust variants the report writes, and the report refuses a
# missing run directory with exit 2.
# Fails where /usr/bin/python3 (or $GS_PLOT_PYTHON) lacks numpy or matplotlib (the report
# draws its figures with it): `make test` installs both.
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${GEARSWEEP:-build/gearsweep}
case "$bin" in /*) ;; *) bin="$PWD/$bin" ;; esac
cd "$root" || exit 1
py=${GS_PLOT_PYTHON:-/usr/bin/python3}
if ! [ -x "$py" ] || ! "$py" -c 'import numpy, matplotlib' 2>/dev/null; then
  echo "FAIL: $py cannot import numpy and matplotlib (make test-deps installs them)"
  exit 1
fi
fails=0

if [ ! -x "$bin" ]; then
  echo "FAIL: $bin not built (make): sweeps/paper specs not expanded"; fails=$((fails + 1))
else
  for spec in sweeps/paper/*.ini; do
    case "$spec" in *_hbm.ini) continue ;; esac   # an [hbm] spec, not a sweep
    if "$bin" expand "$spec" >/dev/null 2>&1; then echo "PASS: expand $spec"
    else echo "FAIL: expand $spec"; "$bin" expand "$spec" 2>&1 | sed 's/^/    /'; fails=$((fails + 1)); fi
  done
  # the figure specs' dynamic-thrust variants that the report runs (dynamic_spec_text)
  vtmp=$(mktemp -d)
  for spec in $("$py" -c 'import sys; sys.path.insert(0, "scripts"); import paper_report as p; print(" ".join(p.AXIAL_SPECS))'); do
    "$py" -c 'import sys; sys.path.insert(0, "scripts"); import paper_report as p; sys.stdout.write(p.dynamic_spec_text(open(sys.argv[1]).read()))' \
      "sweeps/paper/$spec.ini" > "$vtmp/$spec.ini"
    if "$bin" expand "$vtmp/$spec.ini" >/dev/null 2>&1; then echo "PASS: expand the axial_force = dynamic variant of $spec"
    else echo "FAIL: expand the axial_force = dynamic variant of $spec"; "$bin" expand "$vtmp/$spec.ini" 2>&1 | sed 's/^/    /'; fails=$((fails + 1)); fi
  done
  rm -rf "$vtmp"
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$py" scripts/paper_report.py --skip-runs --build "$tmp/none" --out "$tmp/out" >/dev/null 2>"$tmp/err"; rc=$?
if [ $rc -eq 2 ] && ! grep -q Traceback "$tmp/err"; then echo "PASS: missing runs: exit 2: $(cat "$tmp/err")"
else echo "FAIL: missing runs: exit $rc"; sed 's/^/    /' "$tmp/err"; fails=$((fails + 1)); fi

[ "$fails" -eq 0 ]
