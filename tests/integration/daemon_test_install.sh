#!/bin/bash
# `cmake --install` puts the daemon's files where Debian 12 expects them (checked for the install rules of
# systemd/, dbus/ and daemon/magcald/ with --prefix /usr into a DESTDIR), the installed unit runs
# /usr/sbin/magcald, and `systemd-analyze verify` accepts the installed unit silently.
set -euo pipefail
BUILD=${1:?build dir}
DEST=$(mktemp -d /tmp/magcald-install.XXXXXX)
trap 'rm -rf "$DEST"' EXIT
for d in systemd dbus daemon/magcald; do
    DESTDIR="$DEST" cmake -DCMAKE_INSTALL_PREFIX=/usr -P "$BUILD/$d/cmake_install.cmake" >/dev/null
done
for f in /usr/sbin/magcald \
         /lib/systemd/system/magcald.service \
         /usr/lib/sysusers.d/magcald.conf \
         /lib/udev/rules.d/60-magcald-i2c.rules \
         /usr/share/dbus-1/system.d/org.magcald.Magcald1.conf \
         /usr/share/dbus-1/system-services/org.magcald.Magcald1.service \
         /usr/share/dbus-1/interfaces/org.magcald.Manager1.xml \
         /usr/share/dbus-1/interfaces/org.magcald.Sensor1.xml \
         /etc/magcald/magcald.conf /etc/magcald/sensors.d/00-example.conf.example; do
    [ -f "$DEST$f" ] || { echo "FAIL: $f not installed"; find "$DEST" -type f; exit 1; }
    echo "installed $f"
done
cmp -s "$DEST/etc/magcald/magcald.conf" "$(dirname "$0")/../../config/etc/magcald.conf" ||
    { echo "FAIL: the installed magcald.conf is not config/etc/magcald.conf"; exit 1; }
# A configuration error is exit 78 (magcald's main.cpp) and stops the unit instead of a restart loop.
grep -qx 'RestartPreventExitStatus=78' "$DEST/lib/systemd/system/magcald.service" ||
    { echo "FAIL: the unit does not stop on a configuration error (RestartPreventExitStatus=78)"; exit 1; }
grep -qx 'ExecStart=/usr/sbin/magcald' "$DEST/lib/systemd/system/magcald.service" ||
    { echo "FAIL: $(grep ExecStart "$DEST/lib/systemd/system/magcald.service")"; exit 1; }
# verify the installed unit, with ExecStart pointed at the staged binary (verify needs it to exist)
mkdir "$DEST/verify"
sed "s|^ExecStart=/usr/sbin/magcald|ExecStart=$DEST/usr/sbin/magcald|" "$DEST/lib/systemd/system/magcald.service" >"$DEST/verify/magcald.service"
out=$(systemd-analyze verify --man=no "$DEST/verify/magcald.service" 2>&1) || { echo "FAIL: $out"; exit 1; }
[ -z "$out" ] || { echo "FAIL: systemd-analyze verify printed: $out"; exit 1; }
echo "PASS: 10 files in Debian's places, /etc/magcald/magcald.conf = config/etc/magcald.conf, RestartPreventExitStatus=78, ExecStart=/usr/sbin/magcald, installed unit verifies silently"
