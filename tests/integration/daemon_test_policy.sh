#!/bin/bash
# The shipped system bus policy (dbus/org.magcald.Magcald1.conf) in a private bus with the system bus's
# default-deny rules (as /usr/share/dbus-1/system.conf): root may own org.magcald.Magcald1 and call
# everything; uid 65534 may read properties, call History and ClaimStream, but the BUS refuses its
# StartCalibration/CancelCalibration/ResetCalibration with org.freedesktop.DBus.Error.AccessDenied
# (before magcald sees them).
[ "$(id -u)" = 0 ] || { echo "SKIP: running a client as another uid (setpriv) needs root"; exit 77; }
source "$(dirname "$0")/daemon_harness.sh"

# The system bus's default-deny rules (SYSTEM_BUS_POLICY, scripts/private-bus.sh), then the shipped policy.
launch_private_bus "$WORK/bus.conf" "$BUS_SOCKET" system "$SYSTEM_BUS_POLICY
  <include>$SOURCE_DIR/dbus/org.magcald.Magcald1.conf</include>" || fail "dbus-daemon did not start with the policy"
write_config
start_magcald   # as root: the policy lets root own the name
log "root owns $NAME under the shipped policy"

as_nobody() { setpriv --reuid=65534 --regid=65534 --clear-groups "$@"; }
as_nobody busctl --address="$BUS_ADDR" get-property $NAME $MPATH $MIFACE CalibrationState >/dev/null || fail "policy: nobody cannot read properties"
as_nobody busctl --address="$BUS_ADDR" call $NAME $MPATH/sensors/s01 $SIFACE History >/dev/null || fail "policy: nobody cannot call History"
as_nobody busctl --address="$BUS_ADDR" call $NAME $MPATH $MIFACE ClaimStream >/dev/null || fail "policy: nobody cannot ClaimStream"
as_nobody dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $MPATH org.freedesktop.DBus.ObjectManager.GetManagedObjects >/dev/null ||
    fail "policy: nobody cannot call GetManagedObjects"
log "uid 65534 reads properties, History, GetManagedObjects, ClaimStream"
for call in "$MPATH $MIFACE.StartCalibration array:string:" "$MPATH $MIFACE.CancelCalibration" \
            "$MPATH/sensors/s00 $SIFACE.ResetCalibration"; do
    # shellcheck disable=SC2086
    out=$(as_nobody dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $call 2>&1) && fail "policy let nobody call $call"
    grep -q "org.freedesktop.DBus.Error.AccessDenied" <<<"$out" || fail "policy: $call gave $out"
done
grep -q "denied to" "$LOG" && fail "the denials reached magcald; the bus policy should have refused them first"
log "the bus refuses uid 65534's StartCalibration, CancelCalibration, ResetCalibration (AccessDenied)"
mcall StartCalibration as 1 s00 || fail "policy: root cannot StartCalibration"
mcall CancelCalibration || fail "policy: root cannot CancelCalibration"
log "root may start and cancel"
stop_magcald
log "PASS"
