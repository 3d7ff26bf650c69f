#!/bin/bash
# Bad configuration files give the promised messages ("FILE:LINE: KEY: what is expected"), from
# `magcald --check-config` (exit non-zero) and from the daemon itself (refuses to start); a valid one exits 0.
# SIGHUP with an invalid config keeps the running one; valid changes are applied (s11 disabled; s10's file
# deleted -> its D-Bus object disappears and Sensors lists 11).
source "$(dirname "$0")/daemon_harness.sh"

start_bus
write_config
good="$WORK/good"
cp -r "$CONF" "$good"

out=$("$MAGCALD" --config "$good" --check-config 2>&1) || fail "valid config rejected: $out"
grep -q "valid (12 sensors)" <<<"$out" || fail "valid config: unexpected output: $out"
log "valid config: exit 0, '$out'"

case_n=0
# expect_bad NAME PATTERN EDIT-COMMAND...: copy the good config, apply the edit, expect exit != 0 and PATTERN.
expect_bad() {
    local what=$1 pattern=$2
    shift 2
    local dir="$WORK/bad$case_n"
    case_n=$((case_n + 1))
    rm -rf "$dir"
    cp -r "$good" "$dir"
    (cd "$dir" && eval "$@")
    local out rc=0
    out=$("$MAGCALD" --config "$dir" --check-config 2>&1) || rc=$?
    [ $rc -ne 0 ] || fail "$what: --check-config exited 0"
    grep -qE "$pattern" <<<"$out" || fail "$what: message does not match /$pattern/: $out"
    log "$what: ${out%%$'\n'*}"
}

expect_bad "unknown key" '^magcald\.conf:[0-9]+: daemon\.colour: unknown key' \
    "sed -i 's/^\[daemon\]$/[daemon]\ncolour = \"blue\"/' magcald.conf"
expect_bad "wrong type" '^sensors\.d/s03\.conf:[0-9]+: rate_hz: expected' \
    "sed -i 's/^rate_hz = .*/rate_hz = \"fast\"/' sensors.d/s03.conf"
expect_bad "out of range" '^sensors\.d/s04\.conf:[0-9]+: rate_hz: expected one of' \
    "sed -i 's/^rate_hz = .*/rate_hz = 100/' sensors.d/s04.conf"
expect_bad "bad mux channel" '^sensors\.d/s05\.conf:[0-9]+: mux\.channel' \
    "sed -i 's/channel = [0-9]*/channel = 9/' sensors.d/s05.conf"
expect_bad "syntax error" '^sensors\.d/s06\.conf:[0-9]+' \
    "echo 'mounting = [[1,0,0],[0,1,0]' >> sensors.d/s06.conf"
expect_bad "duplicate sensor location" 's00|s07' \
    "sed -e 's/^name = .*/name = \"s99\"/' sensors.d/s00.conf > sensors.d/s99.conf"
expect_bad "one bus, two spellings" '^sensors\.d/s01\.conf:[0-9]+: device: "/dev/i2c/1" is the same bus as "/dev/i2c-1" of s00 \(sensors\.d/s00\.conf:[0-9]+\)' \
    "sed -i 's|^device = .*|device = \"/dev/i2c/1\"|' sensors.d/s01.conf"
expect_bad "one bus, a doubled slash" '^sensors\.d/s02\.conf:[0-9]+: device: "/dev//i2c-1" is the same bus' \
    "sed -i 's|^device = .*|device = \"/dev//i2c-1\"|' sensors.d/s02.conf"
expect_bad "missing sensors.d" 'sensors\.d' "rm -rf sensors.d"
expect_bad "not a text file" 's08\.conf' "printf 'name = \"s08\"\0\1\2' > sensors.d/s08.conf"

# The daemon itself refuses an invalid config with the same message and a non-zero exit.
bad="$WORK/bad1"   # the wrong-type case
rc=0
out=$("$MAGCALD" --config "$bad" 2>&1) || rc=$?
[ $rc -ne 0 ] || fail "magcald started with an invalid config"
grep -qE 'sensors\.d/s03\.conf:[0-9]+: rate_hz: expected' <<<"$out" || fail "daemon's message: $out"
# Exit 78 (EX_CONFIG), which the unit's RestartPreventExitStatus= names: a bad configuration stops the
# unit instead of restarting it every RestartSec.
[ $rc -eq 78 ] || fail "magcald exited $rc on an invalid config (expected 78, the unit's RestartPreventExitStatus)"
grep -qx 'RestartPreventExitStatus=78' "$SOURCE_DIR/systemd/magcald.service.in" || fail "the unit does not name exit 78"
log "magcald itself refuses it (exit $rc)"

# SIGHUP: invalid -> refused, daemon keeps running; valid -> applied.
start_magcald
echo 'rate_hz = "fast"' >>"$CONF/sensors.d/s02.conf"
kill -HUP "$MAGCALD_PID"
wait_for 5 "reload refused in the log" grep -q "reload refused" "$LOG"
kill -0 "$MAGCALD_PID" || fail "magcald died on an invalid reload"
[ "$(sprop s02 Name)" = 's "s02"' ] || fail "s02 vanished after a refused reload"
cp "$good/sensors.d/s02.conf" "$CONF/sensors.d/s02.conf"
sed -i 's/^enabled = .*/enabled = false/' "$CONF/sensors.d/s11.conf"
kill -HUP "$MAGCALD_PID"
disabled() { [ "$(sprop s11 State)" = 's "disabled"' ]; }
wait_for 10 "s11 disabled after a valid reload" disabled
rm "$CONF/sensors.d/s10.conf"
kill -HUP "$MAGCALD_PID"
gone() { ! "${BUSCTL[@]}" get-property $NAME $MPATH/sensors/s10 $SIFACE Name >/dev/null 2>&1 && [ "$(mprop Sensors | awk '{print $2}')" = 11 ]; }
wait_for 10 "s10's object removed after its file was deleted" gone
log "SIGHUP: invalid config refused (daemon kept running), valid ones applied (s11 disabled, s10 removed)"
stop_magcald
log "PASS"
