#!/usr/bin/env bash
# Install the Debian packages gearsweep builds, tests and plots with — only those missing.
# Usage: scripts/install_deps.sh [build|test|plot]...   (default: build)
set -euo pipefail
want=(libsundials-dev libfftw3-dev libinih-dev liblapack-dev make gcc pkg-config)
for group in "${@:-build}"; do
  case "$group" in
    build) ;;
    test) want+=(libcmocka-dev python3-numpy valgrind) ;;
    plot) want+=(python3-numpy python3-matplotlib) ;;
    *) echo "install_deps.sh: unknown group '$group' (build, test, plot)" >&2; exit 2 ;;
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
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
