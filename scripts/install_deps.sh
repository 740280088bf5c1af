#!/usr/bin/env bash
# Install the Debian packages gearsweep builds, tests and plots with — only those missing.
# Usage: scripts/install_deps.sh [build|test|plot|slurm]...   (default: build)
set -euo pipefail
want=(libsundials-dev libfftw3-dev libinih-dev liblapack-dev make gcc pkg-config)
for group in "${@:-build}"; do
  case "$group" in
    build) ;;
    test) want+=(libcmocka-dev python3-numpy valgrind) ;;
    plot) want+=(python3-numpy python3-matplotlib) ;;
    slurm) want+=(slurm-wlm munge python3) ;;
    *) echo "install_deps.sh: unknown group '$group' (build, test, plot, slurm)" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "installing: ${missing[*]}" >&2
if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
export DEBIAN_FRONTEND=noninteractive
# slurm-wlm and munge would start their system services on install: the test cluster
# (tests/slurm/) runs its own, so a policy-rc.d forbids service starts while apt-get runs
if [ ! -e /usr/sbin/policy-rc.d ] && printf '%s\n' "${missing[@]}" | grep -qE '^(slurm-wlm|munge)$'; then
  printf '#!/bin/sh\nexit 101\n' | $SUDO tee /usr/sbin/policy-rc.d >/dev/null
  $SUDO chmod 755 /usr/sbin/policy-rc.d
  trap '$SUDO rm -f /usr/sbin/policy-rc.d' EXIT
fi
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
