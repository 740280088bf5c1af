#!/usr/bin/env bash
# tier: ci, serial
# test_fresh_check_interrupt.sh — scripts/fresh_check.sh interrupted mid-test: started in the
# background of this script (so with SIGINT ignored on entry, as a CI job's children are), in
# its `check` form (`make test-deps`, then `make check` in the root, no demo), and sent SIGINT 10 s after
# the root's `make check` started its tests (the runner's first line), it must leave within
# 30 s no process whose root is the new root, no mount below the root, and no root, and exit
# 130.  Needs what fresh_check.sh needs: root, the network, about 3 min.
set -u
root_dir=$(cd "$(dirname "$0")/.." && pwd)
T=$(mktemp -d /tmp/gs_fresh_interrupt.XXXXXX)
pid= new_root=
fail() { echo "FAIL: $*"; exit 1; }
in_root() { # the pids of the processes whose root is the new root (or was: a deleted root)
  local p l
  for p in /proc/[0-9]*; do
    l=$(readlink "$p/root" 2>/dev/null) || continue
    case $l in "$new_root" | "$new_root (deleted)") echo "${p#/proc/}" ;; esac
  done
}
mounted() { awk -v r="$new_root/" 'index($2 "/", r) == 1 { print $2 }' /proc/self/mounts; }
finish() {
  # whatever happened: leave this machine as it was (after the checks have spoken)
  [ -n "$pid" ] && kill -TERM "$pid" 2>/dev/null && sleep 5
  if [ -n "$new_root" ] && [ -d "$new_root" ]; then
    for p in $(in_root); do kill -KILL "$p" 2>/dev/null; done
    for m in $(mounted | sort -r); do umount -l "$m"; done
    w=$(dirname "$new_root")
    case $w in */gearsweep-fresh.*) [ -z "$(mounted)" ] && rm -rf --one-file-system "$w" ;; esac
  fi
  rm -rf "$T"
}
trap finish EXIT
[ "$(id -u)" -eq 0 ] || fail "needs root (fresh_check.sh makes a chroot)"

FRESH_CHECK_FORM=check "$root_dir/scripts/fresh_check.sh" > "$T/out" 2>&1 &
pid=$!
for ((i = 0; i < 1800; i++)); do
  [ -z "$new_root" ] && new_root=$(sed -n 's/^fresh_check: checking .* root .* in \(\/.*\)$/\1/p' "$T/out" | head -n 1)
  grep -q '^run_tests: ' "$T/out" && break
  kill -0 "$pid" 2>/dev/null || { sed 's/^/    /' "$T/out" | tail -30; fail "fresh_check.sh ended before the root's tests started"; }
  sleep 1
done
[ -n "$new_root" ] || fail "fresh_check.sh did not say where its root is: $(head -5 "$T/out")"
grep -q '^run_tests: ' "$T/out" || fail "the root's make check did not start its tests within 30 min"
echo "ok: the root's make check runs its tests ($(grep -m1 '^run_tests: ' "$T/out"))"
sleep 10
seen=$(in_root)
busy=$(wc -w <<<"$seen")
[ "$busy" -gt 0 ] || fail "nothing runs in the root 10 s into its tests"
alive() { local p; for p in $seen $(in_root); do kill -0 "$p" 2>/dev/null && echo "$p"; done; }
kill -INT "$pid"
t0=$SECONDS
gone=0
while [ $((SECONDS - t0)) -le 30 ]; do
  if ! kill -0 "$pid" 2>/dev/null && [ -z "$(alive)" ] && [ -z "$(mounted)" ] && [ ! -e "$new_root" ]; then gone=1; break; fi
  sleep 0.5
done
secs=$((SECONDS - t0))
wait "$pid"; rc=$?
pid=
sed -n '/interrupted/,$p' "$T/out" | grep '^fresh_check: ' | sed 's/^/    /'
[ $gone = 1 ] || fail "30 s after SIGINT: $(alive | wc -l) processes of the root alive, $(mounted | wc -l) mounts below it$([ -e "$new_root" ] && echo ', the root still there')"
[ $rc -eq 130 ] || fail "fresh_check.sh exited $rc after SIGINT, not 130"
echo "ok: SIGINT 10 s into the root's tests ($busy processes in the root): within $secs s no process, no mount, no root; exit 130"
