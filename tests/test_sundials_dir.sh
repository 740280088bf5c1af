#!/usr/bin/env bash
# tier: fast
# test_sundials_dir.sh — `make SUNDIALS_DIR=PREFIX` with a PREFIX that holds no usable SUNDIALS
# stops the build before anything is compiled, exit 2, with a message that names PREFIX
# and what is missing.
#
# Why this can fail: a Makefile that fell back to Debian's SUNDIALS (or to whatever the
# compiler finds) would build a program on another SUNDIALS than the one asked for, and a
# cluster user would not know; a check made after compiling would leave objects behind.
# Cases: no such directory; a directory without SUNDIALS; headers but no libraries;
# SUNDIALS 7 (another API).
set -u
cd "$(dirname "$0")/.."
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
fail() { echo "FAIL: $*"; exit 1; }

# expect_refusal PREFIX TEXT: the build with SUNDIALS_DIR=PREFIX exits 2 naming PREFIX and TEXT
expect_refusal() {
  local b=$T/build$n rc
  n=$((n + 1))
  env -u MAKEFLAGS -u MAKELEVEL make -s BUILD="$b" SUNDIALS_DIR="$1" "$b/gearsweep" > "$T/out" 2>&1
  rc=$?
  [ "$rc" -eq 2 ] || fail "SUNDIALS_DIR=$1: make exited $rc, not 2: $(tail -3 "$T/out")"
  grep -qF "SUNDIALS_DIR=$1" "$T/out" || fail "SUNDIALS_DIR=$1: the message does not name it: $(cat "$T/out")"
  grep -qF "$2" "$T/out" || fail "SUNDIALS_DIR=$1: the message does not say '$2': $(cat "$T/out")"
  [ -z "$(find "$b" -name '*.o' 2>/dev/null)" ] || fail "SUNDIALS_DIR=$1: objects were compiled before the refusal"
  echo "ok: SUNDIALS_DIR=$1 refused: $(grep -F "SUNDIALS_DIR=" "$T/out" | head -1)"
}

expect_refusal "$T/none" "no such directory"
mkdir -p "$T/empty"
expect_refusal "$T/empty" "holds no SUNDIALS"
# the headers of the SUNDIALS this build uses, no libraries
mkdir -p "$T/headers/include/sundials"
printf '#define SUNDIALS_VERSION "6.4.1"\n#define SUNDIALS_VERSION_MAJOR 6\n' > "$T/headers/include/sundials/sundials_config.h"
expect_refusal "$T/headers" "no SUNDIALS libraries"
# a SUNDIALS 7 with every library gearsweep links (empty archives: never reached)
mkdir -p "$T/v7/include/sundials" "$T/v7/lib"
printf '#define SUNDIALS_VERSION "7.1.1"\n#define SUNDIALS_VERSION_MAJOR 7\n' > "$T/v7/include/sundials/sundials_config.h"
for l in arkode cvode kinsol nvecserial sunlinsoldense sunmatrixdense generic; do ar rc "$T/v7/lib/libsundials_$l.a"; done
expect_refusal "$T/v7" "SUNDIALS 7.1.1"
