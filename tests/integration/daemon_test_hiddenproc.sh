#!/bin/bash
# The caller's credentials come from the bus (GetConnectionCredentials), not from /proc/<caller>: magcald
# runs as an unprivileged uid (65533) in a mount namespace whose /proc is mounted hidepid=invisible — what
# the unit's User=magcald + ProtectProc=invisible give it — so it cannot see its callers' processes.
# Known answers: root's CancelCalibration -> org.magcald.Error.NotRunning (allowed, nothing to cancel);
# uid 65534 with group "users" (gid 100) as a supplementary group may start and cancel a sweep; uid 65534
# without groups is denied. Reading credentials from /proc denied all three ("credentials unavailable").
[ "$(id -u)" = 0 ] || { echo "SKIP: a private /proc mount and other uids (setpriv) need root"; exit 77; }
unshare -m sh -c 'mount -t proc -o hidepid=invisible proc /proc' 2>/dev/null ||
    { echo "SKIP: cannot mount a private /proc with hidepid=invisible here"; exit 77; }
source "$(dirname "$0")/daemon_harness.sh"

DAEMON_UID=65533
CONTROL_GROUP=users
gid=$(getent group "$CONTROL_GROUP" | cut -d: -f3)
[ -n "$gid" ] || fail "group $CONTROL_GROUP does not exist on this machine"
start_bus
write_config
printf '[acquisition]\nrealtime_priority = 0   # SCHED_FIFO needs privileges this uid has not\n' >>"$CONF/magcald.conf"
mkdir -p "$MAGCALD_EMULATION_STATE"
chown -R "$DAEMON_UID:$DAEMON_UID" "$STATE" "$MAGCALD_EMULATION_STATE"

# unshare and sh exec: the daemon keeps this pid, so the harness's stop_magcald signals it directly.
LD_PRELOAD_LIB="$EMU_PRELOAD" unshare -m --propagation private sh -c '
    mount -t proc -o hidepid=invisible proc /proc || exit 99
    exec setpriv --reuid='"$DAEMON_UID"' --regid='"$DAEMON_UID"' --clear-groups \
        env LD_PRELOAD="$LD_PRELOAD_LIB" MAGCALD_EMULATION="'"$EMULATION"'" "'"$MAGCALD"'" --config "'"$CONF"'"' >>"$LOG" 2>&1 &
MAGCALD_PID=$!
for _ in $(seq 200); do
    "${BUSCTL[@]}" get-property "$NAME" "$MPATH" "$MIFACE" Version >/dev/null 2>&1 && break
    kill -0 "$MAGCALD_PID" 2>/dev/null || fail "magcald exited before owning $NAME"
    sleep 0.1
done
"${BUSCTL[@]}" get-property "$NAME" "$MPATH" "$MIFACE" Version >/dev/null 2>&1 || fail "magcald did not own $NAME"
[ "$(stat -c %u /proc/$MAGCALD_PID)" = "$DAEMON_UID" ] || fail "magcald does not run as uid $DAEMON_UID"
log "magcald (pid $MAGCALD_PID) runs as uid $DAEMON_UID under /proc hidepid=invisible"

send() { dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME "$MPATH" "$@" 2>&1; }
as_nobody() { setpriv --reuid=65534 --regid=65534 --clear-groups "$@"; }
as_member() { setpriv --reuid=65534 --regid=65534 --groups="$gid" "$@"; }

out=$(send $MIFACE.CancelCalibration) || true
grep -q org.magcald.Error.NotRunning <<<"$out" || fail "root CancelCalibration: expected NotRunning, got: $out"
log "root: allowed (NotRunning)"

as_member dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME "$MPATH" $MIFACE.StartCalibration array:string:s00 >/dev/null 2>&1 ||
    fail "group member could not start a calibration: $(grep 'denied' "$LOG" | tail -1)"
out=$(as_member dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME "$MPATH" $MIFACE.CancelCalibration 2>&1) ||
    fail "group member could not cancel: $out"
log "uid 65534 in group $CONTROL_GROUP: Start + Cancel allowed"

out=$(as_nobody dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME "$MPATH" $MIFACE.CancelCalibration 2>&1) &&
    fail "uid 65534 without groups was allowed"
grep -q org.freedesktop.DBus.Error.AccessDenied <<<"$out" || fail "nobody: expected AccessDenied, got: $out"
grep -q "not root and not in group" "$LOG" || fail "nobody's denial is not the group decision: $(grep denied "$LOG" | tail -1)"
! grep -q "credentials unavailable" "$LOG" || fail "credentials were unavailable: $(grep 'credentials unavailable' "$LOG" | head -1)"
log "uid 65534 without groups: denied by the group decision"
stop_magcald
log "PASS"
