#!/usr/bin/env bash
# Install the Debian packages gearsweep builds, tests and plots with — only those missing.
# Usage: scripts/install_deps.sh [build|test|plot|slurm|fuzz|sundials|bench]...   (default: build)
# A Python package counts as present only when /usr/bin/python3 imports its module (the
# scripts and tests run that interpreter); dpkg's word alone is not enough.
set -euo pipefail
want=(libsundials-dev libfftw3-dev libinih-dev liblapack-dev make gcc pkg-config)
for group in "${@:-build}"; do
  case "$group" in
    build) ;;
    test) want+=(libcmocka-dev python3-numpy python3-matplotlib valgrind) ;;
    plot) want+=(python3-numpy python3-matplotlib) ;;
    slurm) want+=(slurm-wlm munge python3) ;;
    fuzz) want+=(clang libclang-rt-14-dev) ;;
    sundials) want+=(cmake dpkg-dev xz-utils) ;;
    bench) want+=(valgrind xppaut python3-numpy) ;;
    *) echo "install_deps.sh: unknown group '$group' (build, test, plot, slurm, fuzz, sundials, bench)" >&2; exit 2 ;;
  esac
done
py=/usr/bin/python3
module_of() { case "$1" in python3-numpy) echo numpy ;; python3-matplotlib) echo matplotlib ;; esac; }
imports() { [ -x "$py" ] && "$py" -c "import $1" >/dev/null 2>&1; }
missing=() broken=() modules=()
for p in $(printf '%s\n' "${want[@]}" | awk '!seen[$0]++'); do
  m=$(module_of "$p")
  [ -n "$m" ] && modules+=("$m")
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  elif [ -n "$m" ] && ! imports "$m"; then
    broken+=("$p")   # installed by dpkg, yet the interpreter cannot import it
  fi
done
[ ${#missing[@]} -eq 0 ] && [ ${#broken[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
export DEBIAN_FRONTEND=noninteractive
# slurm-wlm and munge would start their system services on install: the test cluster
# (tests/slurm/) runs its own, so a policy-rc.d forbids service starts while apt-get runs
if [ ! -e /usr/sbin/policy-rc.d ] && printf '%s\n' "${missing[@]}" | grep -qE '^(slurm-wlm|munge)$'; then
  printf '#!/bin/sh\nexit 101\n' | $SUDO tee /usr/sbin/policy-rc.d >/dev/null
  $SUDO chmod 755 /usr/sbin/policy-rc.d
  trap '$SUDO rm -f /usr/sbin/policy-rc.d' EXIT
fi
# Another apt or dpkg (unattended-upgrades, a second install) may hold the package locks:
# wait up to lock_wait seconds for them instead of failing.  apt-get install waits by itself
# (DPkg::Lock::Timeout); apt-get update's lock on the package lists does not heed that
# option (apt 2.6), so an update that fails on a lock is tried again every 5 s.
lock_wait=${GS_APT_LOCK_WAIT:-600}
apt_opts=(-o "DPkg::Lock::Timeout=$lock_wait")
apt_update() {
  local waited=0 log
  log=$(mktemp)
  until $SUDO apt-get "${apt_opts[@]}" update -qq 2>"$log"; do
    if ! grep -q 'Could not get lock' "$log" || [ "$waited" -ge "$lock_wait" ]; then
      cat "$log" >&2
      rm -f "$log"
      return 1
    fi
    [ "$waited" -eq 0 ] && echo "install_deps.sh: waiting up to $lock_wait s for $(grep -m1 -o 'lock [^ ]*\. It is held by .*' "$log")" >&2
    sleep 5
    waited=$((waited + 5))
  done
  rm -f "$log"
}
apt_update
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}" >&2
  $SUDO apt-get "${apt_opts[@]}" install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if [ ${#broken[@]} -gt 0 ]; then
  echo "reinstalling (installed, but $py cannot import them): ${broken[*]}" >&2
  $SUDO apt-get "${apt_opts[@]}" install -y -qq --no-install-recommends --reinstall "${broken[@]}" >/dev/null
fi
for m in "${modules[@]}"; do
  imports "$m" || { echo "install_deps.sh: $py still cannot import $m: $("$py" -c "import $m" 2>&1 | tail -1)" >&2; exit 1; }
done
