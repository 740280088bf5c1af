#!/usr/bin/env bash
# fresh_check.sh — the README's two commands on a brand-new minimal Debian 12 machine.
#
# Creates a Debian 12 root with mmdebstrap (--variant=apt: the Essential packages and apt),
# mounts /proc, /sys, /dev, /dev/pts and a /dev/shm into it, installs git and make there and
# nothing else, clones this checkout's committed HEAD into /root/gearsweep, and runs there
# (FRESH_CHECK_FORM):
#   light (the default)  `make demo`, then `make test-deps sundials` and `make check`: both
#                        README commands' installs from nothing (the optimised SUNDIALS
#                        that `make test` builds first among them), the demo and the fast
#                        tier.  CI uses it: its `make test` on the host has just run the
#                        sanitizer pass and the slow tier, which need no package more.
#   full                 `make demo`, then `make test`, exactly as the README writes them.
#   check                `make test-deps`, then `make check` only (tests/test_fresh_check_interrupt.sh;
#                        two commands: a make that starts before the packages are installed
#                        has looked for SUNDIALS already).
# It passes only when each command exits 0, the demo printed its table and two PNG paths that
# are PNG files, its output passes tests/demo_check.py (the ranges it prints, its figures
# read back), and no line of any output reports a skipped test.  Every mount is undone and
# the root deleted on exit, whatever the exit.  Interrupted (SIGINT, SIGTERM, SIGHUP), it
# kills every process inside the root at once, then undoes the mounts and deletes the root.
#
# Needs root, git and a reachable Debian mirror; mmdebstrap is installed with apt-get when
# missing.  The root (about 2.3 GB once everything is installed) lives on a tmpfs when
# 8 GiB of memory are available, else on disk under FRESH_CHECK_DIR.  A host without them
# is told so with exit 2: nothing is reported as passing that did not run.
#
# Usage: scripts/fresh_check.sh
#   FRESH_CHECK_DIR=DIR      where the root is made (default /var/tmp)
#   FRESH_CHECK_TMPFS=0      the root on disk even when the memory would hold it
#   FRESH_CHECK_KEEP=1       keep the root (unmounted, on disk) for inspection
#   FRESH_CHECK_MIRROR='M…'  mirror arguments for mmdebstrap (default: its own, deb.debian.org)
#   FRESH_CHECK_TIMEOUT=S    limit of each command in the root, in seconds (default 2400)
#   FRESH_CHECK_FORM=F       light (default), full or check: the commands above
# Exit: 0 pass, 1 fail, 2 this host cannot run the check, 130 interrupted.
set -euo pipefail

# A background job of a shell without job control starts with SIGINT ignored, and bash can
# neither trap nor reset a signal ignored on entry: start again with SIGINT at its default,
# so that an interrupt cleans up however the script was started.
if [ -z "${FRESH_CHECK_SIGINT:-}" ] && (( 0x$(awk '/^SigIgn:/ { print $2 }' /proc/$$/status) & 2 )); then
  FRESH_CHECK_SIGINT=default exec env --default-signal=INT "$BASH" "$0" "$@"
fi

say() { echo "fresh_check: $*"; }
cannot() { say "cannot run here: $*" >&2; exit 2; }
case ${FRESH_CHECK_FORM:=light} in
  light) commands=("make demo" "make test-deps sundials" "make check") ;;
  full) commands=("make demo" "make test") ;;
  check) commands=("make test-deps" "make check") ;;
  *) echo "fresh_check: FRESH_CHECK_FORM=$FRESH_CHECK_FORM: light, full or check" >&2; exit 2 ;;
esac

[ "$(id -u)" -eq 0 ] || cannot "it must run as root (it creates a chroot and mounts into it)"
# a new machine has no mmdebstrap: install it as the README's commands install their packages
if ! command -v mmdebstrap >/dev/null && command -v apt-get >/dev/null; then
  say "installing mmdebstrap"
  { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends mmdebstrap; } \
    >/dev/null 2>&1 || cannot "mmdebstrap is not installed and apt-get could not install it"
fi
for c in mmdebstrap git chroot mount umount timeout realpath; do
  command -v "$c" >/dev/null || cannot "$c is not installed$([ "$c" = mmdebstrap ] && echo ' (apt-get install mmdebstrap)')"
done
repo=$(git -C "$(dirname "$0")/.." rev-parse --show-toplevel 2>/dev/null) || cannot "$(dirname "$0")/.. is not a git checkout"
head=$(git -C "$repo" rev-parse HEAD)
[ -z "$(git -C "$repo" status --porcelain --untracked-files=no)" ] ||
  say "note: $repo has uncommitted changes; the check runs the committed HEAD only"

work=$(realpath "$(mktemp -d "${FRESH_CHECK_DIR:-/var/tmp}/gearsweep-fresh.XXXXXX")")
root=$work/root
limit=${FRESH_CHECK_TIMEOUT:-2400}
mounts=()
child=

# Ends what still runs — first every process inside the root (SIGKILL, again until none is
# left: make starts new ones meanwhile), then mmdebstrap or the command's pipeline outside
# it — undoes the mounts (ours last first, then any other left below the root, deepest
# first), then deletes the root — only when nothing is mounted under it any more, and never
# across a file system boundary.
cleanup() {
  local rc=$? i m t_clean=$SECONDS
  trap - EXIT INT TERM HUP
  set +e   # a step that fails here (a process already gone) must not end the clean-up
  for ((i = 0; i < 50; i++)); do kill_in_root || break; sleep 0.1; done
  if [ -n "$child" ]; then
    kill -TERM "$child" 2>/dev/null
    # alive and not a zombie (this shell reaps it only when it waits)
    for ((i = 0; i < 60; i++)); do
      [ "$(sed 's/.*) //; s/ .*//' "/proc/$child/stat" 2>/dev/null || echo Z)" != Z ] || break
      sleep 0.5
    done
  fi
  for ((i = 0; i < 50; i++)); do kill_in_root || break; sleep 0.1; done
  for ((i = ${#mounts[@]} - 1; i >= 0; i--)); do
    m=${mounts[i]}
    umount "$m" 2>/dev/null || umount -l "$m" || say "could not unmount $m" >&2
  done
  below() { awk -v r="$root/" 'index($2 "/", r) == 1 { print $2 }' /proc/self/mounts | sort -r; }
  for m in $(below); do umount "$m" 2>/dev/null || umount -l "$m"; done
  if [ -n "$(below)" ]; then
    say "something is still mounted under $root: left in place, remove it by hand" >&2
    [ "$rc" -eq 0 ] && rc=1
  elif [ "${FRESH_CHECK_KEEP:-0}" = 1 ]; then
    say "root kept in $root"
  else
    rm -rf --one-file-system "$work"
  fi
  [ "$rc" -eq 0 ] || say "cleaned up in $((SECONDS - t_clean)) s"
  exit "$rc"
}
kill_in_root() { # SIGKILL to every process whose root is the new root; false when there was none
  local p found=1
  for p in /proc/[0-9]*; do
    [ "$p/root" -ef "$root" ] && [ "${p#/proc/}" != $$ ] && { kill -KILL "${p#/proc/}" 2>/dev/null; found=0; }
  done
  return $found
}
trap cleanup EXIT
trap 'say "interrupted: cleaning up" >&2; exit 130' INT TERM HUP

mount_in() { # mount_in TARGET MOUNT-ARGS...: mount and remember it for the clean-up
  local target=$root$1
  shift
  mount "$@" "$target" || return
  mounts+=("$target")
}

# in_root LOG COMMAND: bash -c COMMAND in the root with a clean environment, its output to
# stdout and LOG.  In the background, so that an interrupt reaches the trap at once.
in_root() {
  local log=$1 cmd=$2 rc
  {
    timeout --kill-after=30 "$limit" chroot "$root" /usr/bin/env -i HOME=/root LANG=C.UTF-8 TERM=dumb \
      PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin ${CI:+CI=$CI} \
      /bin/bash -c "$cmd" </dev/null 2>&1 | tee "$log"
    exit "${PIPESTATUS[0]}"
  } &
  child=$!
  wait "$child" && rc=0 || rc=$?
  child=
  [ "$rc" -ne 124 ] || say "timed out after $limit s (FRESH_CHECK_TIMEOUT)" >&2
  return "$rc"
}

t0=$SECONDS
phase() { say "$(printf '%-28s %4d s' "$1" $((SECONDS - t_phase)))"; times+=("$1 $((SECONDS - t_phase)) s"); }
times=()

mkdir "$root"
where="on disk"
avail_kb=$(awk '/^MemAvailable:/ { print $2 }' /proc/meminfo)
if [ "${FRESH_CHECK_TMPFS:-1}" != 0 ] && [ "${FRESH_CHECK_KEEP:-0}" != 1 ] && [ "${avail_kb:-0}" -ge $((8 * 1024 * 1024)) ]; then
  mount_in "" -t tmpfs -o size=6g,mode=755 tmpfs && where="on a tmpfs"
fi
say "checking $repo at ${head:0:12} in a fresh Debian 12 root $where in $root"
t_phase=$SECONDS
# shellcheck disable=SC2086  # FRESH_CHECK_MIRROR is a list of arguments
mmdebstrap --variant=apt bookworm "$root" ${FRESH_CHECK_MIRROR:-} >"$work/mmdebstrap.log" 2>&1 &
child=$!
if ! wait "$child"; then
  child=
  sed 's/^/    /' "$work/mmdebstrap.log" | tail -20 >&2
  cannot "mmdebstrap could not create the root (log above)"
fi
child=
phase "mmdebstrap"

[ -s "$root/etc/resolv.conf" ] || cp --remove-destination -L /etc/resolv.conf "$root/etc/resolv.conf"
mount_in /proc -t proc proc
mount_in /sys -t sysfs sysfs 2>/dev/null || mount_in /sys --bind /sys
mount_in /dev --bind /dev
mount --make-rslave "$root/dev"   # mounts below the root's /dev stay the root's
mount_in /dev/pts --bind /dev/pts
mount_in /dev/shm -t tmpfs -o mode=1777,nosuid,nodev tmpfs

git -C "$repo" bundle create "$root/root/gearsweep.bundle" HEAD 2>"$work/bundle.log" ||
  { cat "$work/bundle.log" >&2; exit 1; }
t_phase=$SECONDS
in_root "$work/setup.log" 'set -e
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends git make >/dev/null
  git -c advice.detachedHead=false clone -q /root/gearsweep.bundle /root/gearsweep
  rm /root/gearsweep.bundle
  echo "root: $(dpkg-query -W -f="\${db:Status-Abbrev}\n" | grep -c "^ii") packages; $(git --version); $(make --version | head -1)"
  git -C /root/gearsweep log -1 --format="clone: %h %s"' ||
  { say "FAIL: installing git and make or cloning in the root failed"; exit 1; }
phase "git, make and the clone"

fails=() logs=() pngs=
for ((k = 0; k < ${#commands[@]}; k++)); do
  cmd=${commands[k]} log=$work/command$k.log
  logs+=("$log")
  say "in the root: $cmd"
  t_phase=$SECONDS
  in_root "$log" "cd /root/gearsweep && $cmd" || fails+=("$cmd exited $?")
  phase "$cmd"
  [ "$cmd" = "make demo" ] || continue
  pngs=$(grep -E '^build/demo/.+\.png$' "$log" || true)
  [ "$(grep -c . <<<"$pngs")" -eq 2 ] || fails+=("make demo printed $(grep -c . <<<"$pngs") PNG paths, not 2")
  for f in $pngs; do
    [ "$(head -c 8 "$root/root/gearsweep/$f" 2>/dev/null | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] ||
      fails+=("make demo's $f is not a PNG file")
  done
  grep -q '^== build/demo/summary.csv' "$log" || fails+=("make demo printed no summary table")
  cp "$log" "$root/root/demo.log"
  in_root "$work/demo_check.log" 'cd /root/gearsweep && /usr/bin/python3 tests/demo_check.py /root/demo.log build/demo /tmp' ||
    fails+=("make demo's output fails tests/demo_check.py (its ranges table or figures; log above)")
done

# A skip report in any wording and case (SKIP:, [  SKIPPED ], "skipped …"), but not an
# option name such as --skip-runs.
skip_re='(^|[^[:alnum:]_-])skip(ped|ping|s)?([^[:alnum:]_-]|$)'
skips=$(cat "${logs[@]}" | grep -iE "$skip_re" || true)
[ -z "$skips" ] || fails+=("$(grep -c . <<<"$skips") line(s) report a skip")
summary=$(grep -hE '^test programs: ' "${logs[@]}" || true)

echo
say "== summary: ${head:0:12} on a fresh Debian 12 root (mmdebstrap --variant=apt bookworm), form $FRESH_CHECK_FORM"
for t in "${times[@]}"; do say "  $t"; done
say "  total $((SECONDS - t0)) s"
[ -n "$summary" ] && while read -r l; do say "  $l"; done <<<"$summary"
for f in $pngs; do say "  demo figure: $f"; done
if [ -n "$skips" ]; then
  say "  skip lines:"
  while IFS= read -r l; do say "    $l"; done <<<"$skips"
else
  say "  skip lines: none"
fi
if [ ${#fails[@]} -gt 0 ]; then
  for f in "${fails[@]}"; do say "FAIL: $f"; done
  exit 1
fi
say "PASS: $(printf '%s, ' "${commands[@]}" | sed 's/, $//') on a fresh Debian 12 root, nothing skipped"
