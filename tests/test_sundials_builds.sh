#!/usr/bin/env bash
# tier: ci, threads=2
# test_sundials_builds.sh — the program built against Debian's SUNDIALS and against the
# optimised one of `make sundials` gives byte-identical results (`make test-sundials`; CI
# runs it in `make check-ci`).
#
# Builds the same sources twice: build/debian-sundials/gearsweep against Debian's
# libsundials-dev (SUNDIALS_DIR= forces it) and build/gearsweep against build/sundials;
# checks that each really loads the library it was built for (gearsweep --version names
# the shared object loaded), then runs scripts/compare_builds.sh on both: the smoke sweep
# and a continuation run, summary.csv and poincare.npy compared with cmp.
#
# Why this can fail: the optimised build differs from Debian's in optimisation only
# (-O2 and link-time optimisation, no -march, so the same SSE2 arithmetic); a flag that
# changed the floating-point results (FMA contraction, -ffast-math), a different SUNDIALS
# version or configuration (index size, precision), or a build that silently linked the
# other library would show here.
set -euo pipefail
cd "$(dirname "$0")/.."
fail() { echo "FAIL: $*"; exit 1; }
make -s sundials >/dev/null
[ -e build/sundials/gearsweep-sundials.txt ] || fail "make sundials left no build/sundials"
make -s -j"$(nproc)" BUILD=build/debian-sundials SUNDIALS_DIR= build/debian-sundials/gearsweep
make -s -j"$(nproc)" build/gearsweep

deb=$(build/debian-sundials/gearsweep --version | sed -n 2p)
opt=$(build/gearsweep --version | sed -n 2p)
echo "Debian's:  $deb"
echo "optimised: $opt"
case $deb in "SUNDIALS "*"(Debian package libsundials-dev"*) ;; *) fail "the Debian build does not run on Debian's SUNDIALS: $deb" ;; esac
case $opt in "SUNDIALS "*"$PWD/build/sundials/lib/"*"C flags -O2"*) ;; *) fail "the optimised build does not run on build/sundials: $opt" ;; esac
[ "${deb%%,*}" = "${opt%%,*}" ] || fail "the two builds run on different SUNDIALS versions: ${deb%%,*} and ${opt%%,*}"
scripts/compare_builds.sh build/debian-sundials/gearsweep build/gearsweep || fail "the two builds' results differ"
echo "ok: Debian's and the optimised SUNDIALS give byte-identical results"
