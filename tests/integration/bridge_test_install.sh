#!/bin/bash
# `cmake --install` ships the bridge: /usr/sbin/magcald-bridge, its unit (ExecStart running the installed
# binary on /etc/magcald/bridge.conf, its own static user magcald-bridge, no devices, only AF_UNIX/AF_INET/AF_INET6) and the
# example /etc/magcald/bridge.conf; the installed unit verifies silently; magcald's own unit keeps
# PrivateNetwork=yes.
set -euo pipefail
BUILD=${1:?build dir}
DEST=$(mktemp -d /tmp/magcald-bridge-install.XXXXXX)
trap 'rm -rf "$DEST"' EXIT
fail() { echo "FAIL: $*" >&2; find "$DEST" -type f >&2; exit 1; }
for d in systemd daemon/bridge; do
    DESTDIR="$DEST" cmake -DCMAKE_INSTALL_PREFIX=/usr -P "$BUILD/$d/cmake_install.cmake" >/dev/null
done
unit="$DEST/lib/systemd/system/magcald-bridge.service"
for f in /usr/sbin/magcald-bridge /lib/systemd/system/magcald-bridge.service /etc/magcald/bridge.conf; do
    [ -f "$DEST$f" ] || fail "$f not installed"
    echo "installed $f"
done
grep -qx 'ExecStart=/usr/sbin/magcald-bridge --config /etc/magcald/bridge.conf' "$unit" || fail "$(grep ExecStart "$unit")"
for line in User=magcald-bridge PrivateDevices=yes DevicePolicy=closed 'RestrictAddressFamilies=AF_UNIX AF_INET AF_INET6'; do
    grep -qx "$line" "$unit" || fail "the bridge unit lacks $line"
done
grep -qx PrivateNetwork=yes "$DEST/lib/systemd/system/magcald.service" || fail "magcald.service lost PrivateNetwork=yes"
# The bridge's user is in the control group (Manager1.SetCourseReference is privileged): a sysusers
# membership, which the checks reading the user database see too (SupplementaryGroups= would not be).
sysusers=$(find "$DEST" -path '*sysusers.d/magcald.conf' | head -1)
grep -qx 'm magcald-bridge magcal' "$sysusers" || fail "sysusers does not put magcald-bridge in group magcal: $(cat "$sysusers")"
"$DEST/usr/sbin/magcald-bridge" --config "$DEST/etc/magcald/bridge.conf" --check-config || fail "the installed bridge.conf is invalid"
mkdir "$DEST/verify"
sed "s|/usr/sbin/magcald-bridge|$DEST/usr/sbin/magcald-bridge|; s|/etc/magcald/bridge.conf|$DEST/etc/magcald/bridge.conf|" "$unit" >"$DEST/verify/magcald-bridge.service"
out=$(systemd-analyze verify --man=no "$DEST/verify/magcald-bridge.service" 2>&1) || fail "$out"
[ -z "$out" ] || fail "systemd-analyze verify printed: $out"
echo "PASS: bridge binary, unit and config in Debian's places; the installed unit verifies silently"
