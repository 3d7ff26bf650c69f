#!/bin/bash
# What `apt install magcald` + one file in /etc/magcald/sensors.d + `systemctl start magcald` does, by
# hand: no magcald.conf at all. Known answers: the daemon starts on the built-in defaults and says so
# ("running on the built-in defaults"); it takes the system bus (DBUS_SYSTEM_BUS_ADDRESS, here the private
# bus) and keeps its state in $STATE_DIRECTORY (what systemd's StateDirectory= sets): the lock file with
# its pid appears there. It once refused to start ("magcald.conf: No such file or directory") and the
# unit restart-looped.
source "$(dirname "$0")/daemon_harness.sh"

start_bus
mkdir -p "$CONF/sensors.d" "$WORK/systemd-state"
cp "$SOURCE_DIR/config/sensors.d/s00.conf" "$CONF/sensors.d/"
out=$("$MAGCALD" --config "$CONF" --check-config 2>&1) || fail "--check-config refuses a configuration without magcald.conf: $out"
log "--check-config: $out"

STATE_DIRECTORY="$WORK/systemd-state" LD_PRELOAD="$EMU_PRELOAD" MAGCALD_EMULATION="$EMULATION" \
    "$MAGCALD" --config "$CONF" >>"$LOG" 2>&1 &
MAGCALD_PID=$!
for _ in $(seq 200); do
    "${BUSCTL[@]}" get-property "$NAME" "$MPATH" "$MIFACE" Version >/dev/null 2>&1 && break
    kill -0 "$MAGCALD_PID" 2>/dev/null || fail "magcald exited without magcald.conf"
    sleep 0.1
done
mprop Version >/dev/null || fail "magcald did not own $NAME on the system bus (DBUS_SYSTEM_BUS_ADDRESS)"
grep -q "no $CONF/magcald.conf: running on the built-in defaults" "$LOG" || fail "no log line about the defaults"
[ "$(cat "$WORK/systemd-state/magcald.lock" 2>/dev/null)" = "$MAGCALD_PID" ] ||
    fail "the state is not in \$STATE_DIRECTORY ($(ls -a "$WORK/systemd-state"))"
[ "$(sprop s00 State)" != "" ] || fail "no sensor s00"
log "no magcald.conf: started on the defaults, system bus, state in \$STATE_DIRECTORY; s00 $(sprop s00 State)"
stop_magcald
log "PASS"
