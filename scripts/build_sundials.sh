#!/usr/bin/env bash
# build_sundials.sh — SUNDIALS with optimisation, from Debian's own source package, into PREFIX.
#
# Debian 12's libsundials-dev is built without optimisation: its debian/rules passes
# -DCMAKE_C_FLAGS=-fcommon, which replaces dpkg's CFLAGS (-O2 among them).  This script
# fetches the same source package (`apt-get source sundials=VERSION`, VERSION the source
# version of the installed libsundials-dev, else the suite's), unpacked with Debian's
# patches by dpkg-source, and builds it with CMake with C flags "-O2 -fcommon -flto=auto
# -fno-semantic-interposition" (Debian's flag, plus optimisation and calls inside each
# library resolved at link time; no -march, so the arithmetic is the same SSE2 code as
# Debian's and results stay bit-identical), only what gearsweep links: ARKODE, CVODE, KINSOL, the
# serial N_Vector and the dense matrix and linear solver (the small SUNMATRIX/SUNLINSOL
# modules SUNDIALS always builds come along), shared libraries only.
#
# The deb-src lines are made from the machine's own apt sources (its mirror) in a temporary
# apt directory; the system's apt configuration is not touched.  With no deb lines at all it
# uses deb.debian.org and the codename of /etc/os-release.
#
# PREFIX receives include/ and lib/ and gearsweep-sundials.txt, which records the source
# package and the flags (the Makefile reads it to name the build in `gearsweep --version`
# and every manifest).  The work directory PREFIX.work is removed on success.
#
# Usage: scripts/build_sundials.sh PREFIX
#   SUNDIALS_CFLAGS='…'   other C flags (default "-O2 -fcommon -flto=auto -fno-semantic-interposition")
# Exit: 0 built (or already built with these flags), 1 fetch or build failed, 2 bad usage.
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: scripts/build_sundials.sh PREFIX" >&2; exit 2; }
cd "$(dirname "$0")/.."
mkdir -p "$1"
prefix=$(cd "$1" && pwd)
work=$prefix.work
cflags=${SUNDIALS_CFLAGS:--O2 -fcommon -flto=auto -fno-semantic-interposition}
info=$prefix/gearsweep-sundials.txt
say() { echo "build_sundials: $*" >&2; }
fail() { say "$*"; exit 1; }

if [ -f "$info" ] && grep -qxF "cflags = $cflags" "$info" && [ -e "$prefix/include/sundials/sundials_config.h" ]; then
  say "$prefix already holds $(sed -n 's/^source = //p' "$info") built with $cflags"
  exit 0
fi

# cmake builds it; dpkg-source (dpkg-dev) unpacks and patches the source package
scripts/install_deps.sh sundials

# the version to build: the installed package's source version, so headers and libraries match Debian's
version=$(dpkg-query -W -f='${source:Version}' libsundials-dev 2>/dev/null || true)
want=sundials${version:+=$version}

rm -rf "$work"
mkdir -p "$work/apt/lists/partial" "$work/apt/cache/archives/partial" "$work/src"
trap 'say "failed; the work directory $work is left for inspection"' ERR

# deb-src twins of the machine's deb sources (one-line .list files and deb822 .sources files)
list=$work/apt/sources.list
: > "$list"
for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
  [ -f "$f" ] && sed -n 's/^[ \t]*deb[ \t]/deb-src /p' "$f" >> "$list"
done
for f in /etc/apt/sources.list.d/*.sources; do
  [ -f "$f" ] || continue
  # each stanza whose Types has deb becomes a deb-src stanza; Enabled: no stays disabled
  awk 'BEGIN { RS = ""; ORS = "\n\n" }
       /(^|\n)Types:[^\n]*(^|[ \t])deb([ \t]|\n|$)/ && !/(^|\n)Enabled:[ \t]*no/ {
         sub(/(^|\n)Types:[^\n]*/, "\nTypes: deb-src"); sub(/^\n/, ""); print }' "$f" > "$work/apt/$(basename "$f")"
done
if [ ! -s "$list" ] && ! cat "$work"/apt/*.sources 2>/dev/null | grep -q .; then
  codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-}")
  [ -n "$codename" ] || fail "no apt sources on this machine and no VERSION_CODENAME in /etc/os-release"
  echo "deb-src http://deb.debian.org/debian $codename main" > "$list"
fi
apt_opts=(-o "Dir::Etc::SourceList=$list" -o "Dir::Etc::SourceParts=$work/apt" -o "Dir::State::Lists=$work/apt/lists"
          -o "Dir::Cache=$work/apt/cache" -o "Debug::NoLocking=1")
[ "$(id -u)" -ne 0 ] || apt_opts+=(-o APT::Sandbox::User=root)

say "fetching Debian's source package $want"
if ! apt-get "${apt_opts[@]}" update > "$work/apt-update.log" 2>&1 ||
   ! (cd "$work/src" && apt-get "${apt_opts[@]}" source --download-only "$want") > "$work/apt-source.log" 2>&1; then
  trap - ERR
  tail -3 "$work"/apt-*.log >&2 || true
  fail "could not fetch Debian's source package $want (deb-src lines made from /etc/apt/sources.list*,
in $list and $work/apt/*.sources); without network or a mirror that carries sources, build
SUNDIALS elsewhere and give its prefix: make SUNDIALS_DIR=PREFIX"
fi
dsc=$(ls "$work"/src/sundials_*.dsc)
dpkg-source -x "$dsc" "$work/src/sundials" > "$work/dpkg-source.log" 2>&1 || { tail -3 "$work/dpkg-source.log" >&2; fail "dpkg-source -x $dsc failed"; }
srcversion=$(basename "$dsc" .dsc | sed 's/^sundials_//')

say "building SUNDIALS $srcversion with C flags '$cflags' into $prefix"
off=(BUILD_CVODES BUILD_IDA BUILD_IDAS BUILD_STATIC_LIBS BUILD_FORTRAN_MODULE_INTERFACE EXAMPLES_ENABLE_C
     EXAMPLES_ENABLE_CXX EXAMPLES_INSTALL BUILD_NVECTOR_MANYVECTOR BUILD_NVECTOR_OPENMP BUILD_NVECTOR_PTHREADS
     ENABLE_MPI ENABLE_OPENMP ENABLE_PTHREAD ENABLE_LAPACK ENABLE_KLU SUNDIALS_BUILD_WITH_MONITORING)
defs=()
for o in "${off[@]}"; do defs+=("-D$o=OFF"); done
cmake -S "$work/src/sundials" -B "$work/build" -DCMAKE_BUILD_TYPE=None "-DCMAKE_C_FLAGS=$cflags" \
  -DCMAKE_INSTALL_PREFIX="$prefix" -DCMAKE_INSTALL_LIBDIR=lib -DCMAKE_INSTALL_RPATH="$prefix/lib" \
  -DBUILD_ARKODE=ON -DBUILD_CVODE=ON -DBUILD_KINSOL=ON -DBUILD_SHARED_LIBS=ON \
  -DSUNDIALS_PRECISION=double -DSUNDIALS_INDEX_SIZE=64 \
  "${defs[@]}" > "$work/cmake.log" 2>&1 ||
  { tail -20 "$work/cmake.log" >&2; fail "cmake configure failed (log: $work/cmake.log)"; }
cmake --build "$work/build" -j "$(nproc)" > "$work/build.log" 2>&1 ||
  { tail -20 "$work/build.log" >&2; fail "the SUNDIALS build failed (log: $work/build.log)"; }
rm -rf "$prefix/include" "$prefix/lib"
cmake --install "$work/build" > "$work/install.log" 2>&1 ||
  { tail -20 "$work/install.log" >&2; fail "cmake --install failed (log: $work/install.log)"; }
printf 'source = Debian source package sundials %s\ncflags = %s\n' "$srcversion" "$cflags" > "$info"
trap - ERR
rm -rf "$work"
say "done: make links $prefix (its lib/ through an rpath)"
