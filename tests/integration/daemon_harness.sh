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

# Everything the test started stops on every way out: a failed check (fail), a command failing under
# set -e, SIGTERM/SIGHUP/SIGINT (trapped below, they exit through the EXIT trap), the end of the script. The
# cleanup itself runs without set -e and never calls fail (an exit inside the EXIT trap would end it
# there, leaving magcald and the bus running: a failed test's `(exit $rc)` once did exactly that), and
# it never waits without bound: what does not stop on SIGTERM within a few seconds gets SIGKILL.
# (ctest's TIMEOUT SIGKILLs the test's whole process tree, which leaves nothing to clean.)
#   on_exit 'COMMAND'  runs COMMAND first on exit (HARNESS_RC holds the exit status; e.g. a log to show)
#   EXTRA_PIDS+=(PID)  processes to stop; every background job of the script is stopped too
EXTRA_PIDS=()
EXIT_HOOKS=()
HARNESS_RC=0
on_exit() { EXIT_HOOKS+=("$1"); }

# own_child PID: PID is a process this shell started and has not reaped (a pid that exited long ago may
# be another's by now: never signalled).
own_child() {
    local s
    read -r s 2>/dev/null <"/proc/$1/stat" || return 1
    s=${s##*) }    # after "pid (comm) ": "state ppid ..."
    s=${s#* }
    [ "${s%% *}" = "$$" ]
}

# stop_pids SECONDS PID...: SIGTERM to each still running, SIGKILL to those left after SECONDS, all reaped.
# Only this shell's own children are signalled.
stop_pids() {
    local secs=$1 p alive mine=()
    shift
    for p in "$@"; do own_child "$p" && mine+=("$p"); done
    set -- "${mine[@]}"
    [ $# -gt 0 ] || return 0
    kill -TERM "$@" 2>/dev/null
    for _ in $(seq $((secs * 10))); do
        alive=""
        for p in "$@"; do kill -0 "$p" 2>/dev/null && alive=1 && break; done
        [ -n "$alive" ] || break
        sleep 0.1
    done
    for p in "$@"; do
        if kill -0 "$p" 2>/dev/null; then
            echo "pid $p ($(tr '\0' ' ' <"/proc/$p/cmdline" 2>/dev/null | cut -c1-120)) ignored SIGTERM for ${secs}s: SIGKILL" >&2
            kill -KILL "$p" 2>/dev/null
        fi
    done
    for p in "$@"; do wait "$p" 2>/dev/null; done
    return 0
}

harness_cleanup() {
    HARNESS_RC=$?
    set +e
    trap '' TERM HUP INT    # a second signal must not cut the cleanup short
    local hook p
    for hook in "${EXIT_HOOKS[@]}"; do eval "$hook"; done
    local others=()
    for p in "${EXTRA_PIDS[@]}" $(jobs -p); do
        [ "$p" = "$MAGCALD_PID" ] || [ "$p" = "$BUS_PID" ] || others+=("$p")
    done
    stop_pids 5 "${others[@]}"
    if [ -n "$MAGCALD_PID" ]; then
        terminate_magcald || {
            printf 'FAIL: %s\n' "$MAGCALD_STOP_ERROR" >&2
            [ "$HARNESS_RC" -ne 0 ] || HARNESS_RC=1
        }
    fi
    [ -z "$BUS_PID" ] || stop_pids 5 "$BUS_PID"
    if [ "$HARNESS_RC" -eq 0 ] && [ -z "${KEEP_WORK:-}" ]; then rm -rf "$WORK"; else echo "test files kept in $WORK" >&2; fi
    exit "$HARNESS_RC"
}
trap harness_cleanup EXIT
trap 'exit 143' TERM
trap 'exit 129' HUP
trap 'exit 130' INT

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

# use_world ARGS...: the test's own world, derived from the paper platform by paper_world.py ARGS (its
# motion, sensors, distortion, noise, events), made EMULATION ($WORK/world.toml), and magcald's config
# for it: write_config with only the world's sensors in sensors.d.
use_world() {
    python3 "$SOURCE_DIR/tests/integration/paper_world.py" "$SOURCE_DIR/config/emulation/paper-platform.toml" "$@" \
        >"$WORK/world.toml" || fail "paper_world.py $* failed"
    EMULATION="$WORK/world.toml"
    write_config
    local keep f
    keep=$(grep -oE '^name = "[a-z0-9_]+"' "$EMULATION" | cut -d'"' -f2)
    for f in "$CONF"/sensors.d/*.conf; do
        grep -qx "$(basename "$f" .conf)" <<<"$keep" || rm -f "$f"
    done
}

# no_stuck_detector: for a still world whose noise is below a count, where most samples repeat exactly.
no_stuck_detector() { printf '[acquisition]\nstuck_after_samples = 1000000\n' >>"$CONF/magcald.conf"; }

# Identity calibrations for every sensor (of a world without distortion), imported as root, with
# σ̂ = $1 µT, default 0.05: a σ̂ of 0 is "unknown", and so is HeadingAccuracy then.
import_identity() {
    local s sigma=${1:-0.05}
    for s in $(sensor_names); do
        mcall ImportCalibration sadadddsb "$s" 3 0 0 0 9 1 0 0 0 1 0 0 0 1 0 "$sigma" identity true >/dev/null ||
            fail "ImportCalibration $s failed"
    done
}

# watch_stream SECONDS: `magcalctl watch` holds a stream claim (the sensors' headings live) for SECONDS
# in the background (WATCH; stopped on exit); its errors go to $WORK/watch.err.
watch_stream() {
    : "${MAGCALCTL:?}"
    "$MAGCALCTL" --bus "$BUS_ADDR" watch --json --rate 1 --seconds "$1" >/dev/null 2>>"$WORK/watch.err" &
    WATCH=$!
    EXTRA_PIDS+=("$WATCH")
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

# terminate_magcald: SIGTERM to magcald (MAGCALD_PID, then cleared), SIGKILL if it has not exited within
# 10 s. Returns 1 with the reason in MAGCALD_STOP_ERROR unless it exited 0 in time (no fail: the EXIT
# trap uses it too; no $(...): wait needs the shell that started magcald).
terminate_magcald() {
    [ -n "$MAGCALD_PID" ] || return 0
    local pid=$MAGCALD_PID rc=0
    MAGCALD_PID=""
    kill -0 "$pid" 2>/dev/null || { wait "$pid" 2>/dev/null; return 0; }
    kill -TERM "$pid"
    for _ in $(seq 100); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
    done
    if kill -0 "$pid" 2>/dev/null; then
        kill -KILL "$pid"
        wait "$pid" 2>/dev/null
        MAGCALD_STOP_ERROR="magcald did not exit within 10 s of SIGTERM"
        return 1
    fi
    wait "$pid" || rc=$?
    [ $rc -eq 0 ] || { MAGCALD_STOP_ERROR="magcald exited with $rc after SIGTERM (expected 0)"; return 1; }
}

# stop_magcald: SIGTERM, and the daemon must exit 0 within 10 s.
stop_magcald() { terminate_magcald || fail "$MAGCALD_STOP_ERROR"; }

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
