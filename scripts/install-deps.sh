#!/bin/bash
# Installs the Debian 12 packages magcald needs to build, test and run its demo.
# Idempotent and non-interactive; needs root (or sudo) and Debian's package mirrors.
#   --packaging  also what the Debian package build and its tests use (scripts/build-deb.sh,
#                scripts/test-deb.sh, scripts/test-vm.sh): debhelper, lintian, mmdebstrap, and for the VM
#                qemu-system-x86, qemu-utils, e2fsprogs. scripts/test.sh installs them here,
#                before anything runs in the background, so no two apt-get runs ever overlap.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache
  libeigen3-dev libgeographiclib-dev geographiclib-tools
  libi2c-dev i2c-tools
  libsdbus-c++-dev libsdbus-c++-bin
  libspdlog-dev libfmt-dev
  libsystemd-dev systemd
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  dbus-daemon dbus-bin libglib2.0-bin
  clang libclang-rt-14-dev
  chromium
  python3
  gpsd gpsd-clients
)
if [ "${1:-}" = --packaging ]; then
  PACKAGES+=(dpkg-dev debhelper fakeroot lintian mmdebstrap qemu-system-x86 qemu-utils e2fsprogs)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
