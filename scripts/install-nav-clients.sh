#!/bin/bash
# Installs the navigation programs the bridge is tested against (tests/bridge): gpsd and gpspipe from
# Debian, and Signal K server from npm into a fixed prefix outside the repository. Idempotent,
# non-interactive; needs root (or sudo), Debian's mirrors and the npm registry.
#   MAGCAL_SIGNALK_PREFIX  where signalk-server goes (default /opt/magcald-test/signalk)
set -euo pipefail

SIGNALK_VERSION=2.23.0   # the newest release whose engines field accepts Debian 12's Node.js 20 line
PREFIX=${MAGCAL_SIGNALK_PREFIX:-/opt/magcald-test/signalk}
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

PACKAGES=(gpsd gpsd-clients)
command -v npm >/dev/null || PACKAGES+=(nodejs npm)   # the machine image may bring its own Node.js 20 with npm
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-nav-clients: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get -o DPkg::Lock::Timeout=600 update -qq
  # --no-install-recommends: no gpsd.socket enabled for hardware we do not have
  $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

installed=$(node -e "try{console.log(require('$PREFIX/node_modules/signalk-server/package.json').version)}catch(e){}" 2>/dev/null || true)
if [ "$installed" = "$SIGNALK_VERSION" ]; then
  echo "install-nav-clients: gpsd and signalk-server $SIGNALK_VERSION present"
  exit 0
fi
echo "install-nav-clients: installing signalk-server $SIGNALK_VERSION into $PREFIX"
$SUDO mkdir -p "$PREFIX"
$SUDO npm install --prefix "$PREFIX" --no-audit --no-fund --omit=dev --loglevel=error "signalk-server@$SIGNALK_VERSION"
echo "install-nav-clients: done"
