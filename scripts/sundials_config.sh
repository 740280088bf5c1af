#!/bin/sh
# sundials_config.sh — check the SUNDIALS a build is to link and name it in a C header.
#
# The Makefile calls it before compiling anything: with SUNDIALS_DIR (PREFIX) given, PREFIX
# must hold SUNDIALS 6 (include/sundials/sundials_config.h) and its libraries (LIBDIR, found
# by the Makefile in lib64/, lib/ or lib/<multiarch>/); without it, Debian's libsundials-dev
# must be installed (LIBDIR where the compiler finds libsundials_arkode.so).  Anything else
# stops the build with exit 2 and a message naming what is missing.
#
# OUT receives (rewritten only when it changes, so that an unchanged choice rebuilds nothing)
#   GS_SUNDIALS_LIBDIR  the directory linked (src/sundials_info.c compares the library
#                       loaded at run time with it)
#   GS_SUNDIALS_ORIGIN  where it comes from: PREFIX/gearsweep-sundials.txt's source line
#                       (scripts/build_sundials.sh writes it), SUNDIALS_DIR=PREFIX, or the
#                       Debian package and its version
#   GS_SUNDIALS_CFLAGS  its C flags where they can be known, else "unknown"
#
# Usage: scripts/sundials_config.sh OUT SUNDIALS_DIR LIBDIR   (SUNDIALS_DIR empty: Debian's)
set -eu
[ $# -eq 3 ] || { echo "usage: scripts/sundials_config.sh OUT SUNDIALS_DIR LIBDIR" >&2; exit 2; }
out=$1 dir=$2 libdir=$3
stop() { echo "make: $*" >&2; exit 2; }

if [ -n "$dir" ]; then
  config=$dir/include/sundials/sundials_config.h
  [ -d "$dir" ] || stop "SUNDIALS_DIR=$dir: no such directory"
  [ -f "$config" ] || stop "SUNDIALS_DIR=$dir holds no SUNDIALS: $config is missing"
  [ -n "$libdir" ] || stop "SUNDIALS_DIR=$dir holds no SUNDIALS libraries: no libsundials_arkode in $dir/lib, $dir/lib64 or $dir/lib/<multiarch>"
  major=$(sed -n 's/^#define SUNDIALS_VERSION_MAJOR[ \t]*\([0-9]*\).*/\1/p' "$config")
  version=$(sed -n 's/^#define SUNDIALS_VERSION "\(.*\)".*/\1/p' "$config")
  [ "$major" = 6 ] || stop "SUNDIALS_DIR=$dir holds SUNDIALS ${version:-of unknown version}; gearsweep is written for SUNDIALS 6 (6.4.1 API)"
  for lib in arkode cvode kinsol nvecserial sunlinsoldense sunmatrixdense generic; do
    [ -e "$libdir/libsundials_$lib.so" ] || [ -e "$libdir/libsundials_$lib.a" ] ||
      stop "SUNDIALS_DIR=$dir: $libdir has no libsundials_$lib (gearsweep links ARKODE, CVODE, KINSOL, nvecserial, the dense matrix and linear solver, and sundials_generic)"
  done
  info=$dir/gearsweep-sundials.txt
  origin=$(sed -n 's/^source = //p' "$info" 2>/dev/null || true)
  cflags=$(sed -n 's/^cflags = //p' "$info" 2>/dev/null || true)
  origin="${origin:+$origin, }SUNDIALS_DIR=$dir"
  cflags=${cflags:-unknown}
else
  [ -n "$libdir" ] ||
    stop "Debian's SUNDIALS is not installed (no libsundials_arkode.so where the compiler looks): make deps installs libsundials-dev; or give make SUNDIALS_DIR=PREFIX"
  deb=$(dpkg-query -W -f='${Version}' libsundials-dev 2>/dev/null || true)
  origin="Debian package libsundials-dev${deb:+ $deb}"
  # Debian 12's debian/rules sets CMAKE_C_FLAGS=-fcommon, which replaces dpkg's -O2
  case $deb in
    6.4.1+dfsg1-3) cflags="-fcommon (no optimisation)" ;;
    *) cflags=unknown ;;
  esac
fi

esc() { printf '%s' "$1" | sed 's/\\/\\\\/g; s/"/\\"/g'; }
tmp=$out.new
{
  echo "/* Made by scripts/sundials_config.sh: the SUNDIALS this build links (sundials_info.h). */"
  printf '#define GS_SUNDIALS_LIBDIR "%s"\n' "$(esc "$libdir")"
  printf '#define GS_SUNDIALS_ORIGIN "%s"\n' "$(esc "$origin")"
  printf '#define GS_SUNDIALS_CFLAGS "%s"\n' "$(esc "$cflags")"
} > "$tmp"
if cmp -s "$tmp" "$out"; then rm -f "$tmp"; else mv "$tmp" "$out"; fi
