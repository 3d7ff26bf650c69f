#!/bin/bash
# Shared harness of the daemon integration tests (sourced). It starts its OWN dbus-daemon on a socket in a
# temporary directory (never the machine's bus), writes a magcald configuration for the emulated paper
# platform, starts the real magcald binary with the LD_PRELOAD emulation, and stops everything on exit.
#
# Environment (set by tests/integration/daemon_tests.cmake):
#   MAGCALD        path of the magcald binary          MAGCALCTL   path of magcalctl (optional)
#   EMU_PRELOAD    the LD_PRELOAD emulation library    EMULATION   the emulation TOML (paper platform)
#   SOURCE_DIR     the repository                      TRUTH_CHECK path of daemon_truth_check (optional)
set -euo pipefail

: "${MAGCALD:?}" "${EMU_PRELOAD:?}" "${EMULATION:?}" "${SOURCE_DIR:?}"
source "$SOURCE_DIR/scripts/private-bus.sh"

WORK=$(mktemp -d /tmp/magcald-it.XXXXXX)
chmod 755 "$WORK"                 # tests run clients as another uid (nobody): they must reach the socket
BUS_SOCKET="$WORK/bus.sock"
BUS_ADDR="unix:path=$BUS_SOCKET"
BUS_PID=""
MAGCALD_PID=""
CONF="$WORK/etc"
STATE="$WORK/state"
LOG="$WORK/magcald.log"
export MAGCALD_EMULATION_STATE="$WORK/emu-state"   # a fresh emulated world (t = 0) per test
export DBUS_SYSTEM_BUS_ADDRESS="$BUS_ADDR" DBUS_SESSION_BUS_ADDRESS="$BUS_ADDR"
BUSCTL=(busctl --address="$BUS_ADDR")
NAME=org.magcald.Magcald1
MPATH=/org/magcald/Magcald1
MIFACE=org.magcald.Manager1
SIFACE=org.magcald.Sensor1

log() { printf '[%s] %s\n' "$(date +%H:%M:%S)" "$*"; }
fail() {
    printf 'FAIL: %s\n' "$*" >&2
    if [ -f "$LOG" ]; then
        echo "---- last lines of magcald's log ----" >&2
        tail -n 40 "$LOG" >&2
    fi
    exit 1
}

harness_cleanup() {
    local rc=$?
    stop_magcald || true
    if [ -n "$BUS_PID" ] && kill -0 "$BUS_PID" 2>/dev/null; then
        kill "$BUS_PID" 2>/dev/null || true
        wait "$BUS_PID" 2>/dev/null || true
    fi
    if [ $rc -eq 0 ] && [ -z "${KEEP_WORK:-}" ]; then rm -rf "$WORK"; else echo "test files kept in $WORK" >&2; fi
    exit $rc
}
trap harness_cleanup EXIT

# A private bus that lets every uid connect, own and call anything: authorization under test is the daemon's.
start_bus() { launch_private_bus "$WORK/bus.conf" "$BUS_SOCKET" session "$OPEN_BUS_POLICY" || fail "cannot start the test bus"; }

# write_config [EXTRA_DAEMON_TOML...]: magcald.conf for the private bus + the shipped sensors.d examples.
# The reference field is the emulation's (printed by daemon_truth_check), so fits are scaled alike.
write_config() {
    mkdir -p "$CONF/sensors.d" "$STATE"
    cp "$SOURCE_DIR"/config/sensors.d/*.conf "$CONF/sensors.d/"
    local field
    field=$("$TRUTH_CHECK" --field-toml "$EMULATION")
    cat >"$CONF/magcald.conf" <<EOF
$field
[dbus]
bus = "$BUS_ADDR"
[daemon]
state_dir = "$STATE"
log_level = "${MAGCALD_LOG_LEVEL:-info}"
control_group = "${CONTROL_GROUP:-users}"
[calibration]
auto_accept = false
timeout_s = ${SWEEP_TIMEOUT_S:-90}
EOF
}

# start_magcald: runs the daemon on the emulated hardware and waits until it owns its name.
start_magcald() {
    LD_PRELOAD="$EMU_PRELOAD" MAGCALD_EMULATION="$EMULATION" "$MAGCALD" --config "$CONF" >>"$LOG" 2>&1 &
    MAGCALD_PID=$!
    for _ in $(seq 200); do
        if "${BUSCTL[@]}" get-property "$NAME" "$MPATH" "$MIFACE" Version >/dev/null 2>&1; then
            log "magcald (pid $MAGCALD_PID) is on the bus"
            return 0
        fi
        kill -0 "$MAGCALD_PID" 2>/dev/null || fail "magcald exited before owning $NAME"
        sleep 0.1
    done
    fail "magcald did not own $NAME within 20 s"
}

# stop_magcald: SIGTERM, and the daemon must exit 0 within 10 s.
stop_magcald() {
    [ -n "$MAGCALD_PID" ] || return 0
    local pid=$MAGCALD_PID
    MAGCALD_PID=""
    kill -0 "$pid" 2>/dev/null || { wait "$pid" 2>/dev/null; return 0; }
    kill -TERM "$pid"
    for _ in $(seq 100); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
    done
    if kill -0 "$pid" 2>/dev/null; then
        kill -KILL "$pid"
        fail "magcald did not exit within 10 s of SIGTERM"
    fi
    local rc=0
    wait "$pid" || rc=$?
    [ $rc -eq 0 ] || fail "magcald exited with $rc after SIGTERM (expected 0)"
}

# Property helpers (busctl's plain output: "TYPE VALUE...").
mprop() { "${BUSCTL[@]}" get-property "$NAME" "$MPATH" "$MIFACE" "$1"; }
sprop() { "${BUSCTL[@]}" get-property "$NAME" "$MPATH/sensors/$1" "$SIFACE" "$2"; }
sprop_json() { "${BUSCTL[@]}" --json=short get-property "$NAME" "$MPATH/sensors/$1" "$SIFACE" "$2"; }
mcall() { "${BUSCTL[@]}" call "$NAME" "$MPATH" "$MIFACE" "$@"; }

# wait_for SECONDS DESCRIPTION COMMAND...: polls COMMAND every 0.2 s until it succeeds.
wait_for() {
    local secs=$1 what=$2
    shift 2
    local deadline=$((SECONDS + secs))
    while [ $SECONDS -lt $deadline ]; do
        if "$@" >/dev/null 2>&1; then return 0; fi
        kill -0 "$MAGCALD_PID" 2>/dev/null || fail "magcald died while waiting for: $what"
        sleep 0.2
    done
    fail "timed out after ${secs}s waiting for: $what"
}

sensor_names() { ls "$CONF/sensors.d" | sed 's/\.conf$//'; }

# Runs a sweep of every sensor to its end (state fitted) and accepts it as root. Fails on a failed sweep.
sweep_and_accept() {
    mcall StartCalibration as 0
    log "sweep started"
    local deadline=$((SECONDS + ${SWEEP_WAIT_S:-100})) state
    while [ $SECONDS -lt $deadline ]; do
        state=$(mprop CalibrationState | awk '{print $2}' | tr -d '"')
        case "$state" in
            fitted | accepted) break ;;
            failed | cancelled) fail "sweep ended $state: $(mprop CalibrationMessage)" ;;
        esac
        sleep 1
    done
    [ "$state" = fitted ] || fail "sweep not fitted after ${SWEEP_WAIT_S:-100}s (state $state, progress $(mprop CalibrationProgress))"
    log "sweep fitted after $((SECONDS - deadline + ${SWEEP_WAIT_S:-100}))s"
    mcall AcceptCalibration as 0 || mcall ForceAcceptCalibration as 0
    log "calibrations accepted"
}

# dump_calibrations FILE: "name <Bias json> <Correction json>" per sensor, for daemon_truth_check.
dump_calibrations() {
    : >"$1"
    for s in $(sensor_names); do
        printf '%s %s %s\n' "$s" "$(sprop_json "$s" Bias)" "$(sprop_json "$s" Correction)" >>"$1"
    done
}
