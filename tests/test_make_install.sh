#!/usr/bin/env bash
# tier: fast, serial
# `make install` puts the built program at $(DESTDIR)$(PREFIX)/bin/gearsweep (executable,
# the same bytes as the build's), and `make uninstall` removes it again.
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${GEARSWEEP:-build/gearsweep}
case "$bin" in /*) ;; *) bin="$PWD/$bin" ;; esac
build=$(dirname "$bin")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
check() { if eval "$2"; then echo "PASS: $1"; else echo "FAIL: $1"; fails=$((fails + 1)); fi; }
make -s -C "$root" install BUILD="$build" DESTDIR="$tmp/stage" PREFIX=/opt/gs >"$tmp/log" 2>&1
rc=$?
dest="$tmp/stage/opt/gs/bin/gearsweep"
check "make install DESTDIR=… PREFIX=/opt/gs: exit 0" '[ $rc -eq 0 ] || { sed "s/^/    /" "$tmp/log"; false; }'
check "installed at DESTDIR/PREFIX/bin/gearsweep, executable" '[ -x "$dest" ]'
check "the same bytes as $bin" 'cmp -s "$dest" "$bin"'
check "the installed program runs" '"$dest" --version | grep -q "^gearsweep "'
make -s -C "$root" uninstall BUILD="$build" DESTDIR="$tmp/stage" PREFIX=/opt/gs >"$tmp/log" 2>&1
check "make uninstall removes it" '[ ! -e "$dest" ]'
[ "$fails" -eq 0 ]
