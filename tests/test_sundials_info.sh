#!/usr/bin/env bash
# tier: fast
# test_sundials_info.sh — `gearsweep --version` and every manifest.json name the SUNDIALS the
# process runs on: the library's own version, the shared object loaded, what the build
# linked, and its C flags only when the loaded library is the linked one.
#
# Why this can fail: a result must say which SUNDIALS produced it (Debian's unoptimised one
# and an optimised or cluster build run at different speeds, and another version may give
# other digits).  A version taken from the headers at compile time, a library path taken
# from the build instead of the dynamic loader, or flags claimed for a library that
# LD_LIBRARY_PATH swapped in would all be wrong in the cases below: the manifest's library
# is compared with the one the loader maps (ldd), its version with the loaded library's
# header, and a run with a copy of the libraries elsewhere must report that copy, not
# linked, flags unknown.
set -u
cd "$(dirname "$0")/.."
G=${GEARSWEEP:-build/gearsweep}
BUILD=$(dirname "$G")
NUMPY=/usr/bin/python3
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# the arkode the loader maps for the program, and the directory the build linked
loaded=$(ldd "$G" | awk '$1 ~ /^libsundials_arkode/ { print $3 }')
libdir=$(sed -n 's/^#define GS_SUNDIALS_LIBDIR "\(.*\)"$/\1/p' "$BUILD/sundials_build.h")
[ -n "$libdir" ] || fail "$BUILD/sundials_build.h names no SUNDIALS library directory"
# the version in the headers next to that library (a prefix's include/, or Debian's /usr/include)
config=$libdir/../include/sundials/sundials_config.h
[ -f "$config" ] || config=/usr/include/sundials/sundials_config.h
want=$(sed -n 's/^#define SUNDIALS_VERSION "\(.*\)"/\1/p' "$config")

line=$("$G" --version | sed -n 2p)
case $line in "SUNDIALS $want, "*) ;; *) fail "--version's second line does not name SUNDIALS $want: $line" ;; esac
if [ -n "$loaded" ]; then
  case $line in *"$loaded"*) ;; *) fail "--version does not name the library loaded ($loaded): $line" ;; esac
fi
echo "ok: --version: $line"

"$G" sim --set t_end=0.02 --set record_from=0.01 -o "$T/sim" > /dev/null || fail "sim"
printf '[sweep]\nspeed_rpm = 800, 900\n[run]\nt_end = 0.02\nrecord_from = 0.01\n' > "$T/tiny.ini"
"$G" run "$T/tiny.ini" -o "$T/run" --quiet || fail "run"

# check MANIFEST LIBRARY LINKED CFLAGS_KNOWN: the manifest's sundials entry
check() {
  "$NUMPY" - "$1" "$2" "$3" "$4" "$want" <<'PY'
import json, os, sys
path, lib, linked, known, want = sys.argv[1:6]
s = json.load(open(path))["sundials"]
assert s["version"] == want, (path, s)
if lib:
    assert os.path.realpath(s["library"]) == os.path.realpath(lib), (path, s, lib)
    assert os.path.basename(s["library"]).startswith("libsundials_arkode"), s
else:
    assert s["library"] == "", s          # linked statically: no shared object
assert s["loaded_is_linked"] is (linked == "1"), s
assert s["origin"], s
assert (s["cflags"] == "unknown") == (known == "0"), s
print("ok: %s: SUNDIALS %s, %s, linked %s, C flags %s" % (os.path.basename(os.path.dirname(path)), s["version"],
      s["library"] or "statically", s["loaded_is_linked"], s["cflags"]))
PY
}
known=1
grep -q '^#define GS_SUNDIALS_CFLAGS "unknown"' "$BUILD/sundials_build.h" && known=0
check "$T/sim/manifest.json" "$loaded" 1 "$known" || fail "sim's manifest"
check "$T/run/manifest.json" "$loaded" 1 "$known" || fail "run's manifest"

# the same libraries loaded from a copy elsewhere: named as loaded, not the linked ones
if [ -n "$loaded" ]; then
  mkdir -p "$T/copy"
  for f in $(ldd "$G" | awk '$1 ~ /^libsundials_/ { print $3 }'); do cp -L "$f" "$T/copy/"; done
  LD_LIBRARY_PATH=$T/copy "$G" sim --set t_end=0.02 --set record_from=0.01 -o "$T/copied" > /dev/null || fail "sim on the copy"
  check "$T/copied/manifest.json" "$T/copy/$(basename "$loaded")" 0 0 || fail "the manifest of a run on a copied library"
  LD_LIBRARY_PATH=$T/copy "$G" --version | sed -n 2p | grep -q "not the one the build linked" ||
    fail "--version on the copied library does not say it is not the linked one"
fi
