#!/bin/bash
# Shared harness of the magcald-bridge tests (sourced; builds on daemon_harness.sh: private dbus-daemon,
# real magcald on the emulation, everything stopped on exit). The emulated world here is a still, level
# platform at a known yaw (YAW_DEG, default 100) with HMC5843s without distortion (A = I, b = 0) and
# almost no noise, and every sensor gets the identity calibration by ImportCalibration, so magcald has a
# steady heading and true heading (declination from [location]) within a second of starting, without a
# 75 s calibration sweep.
#
# Environment (tests/integration/bridge_tests.cmake): those of daemon_harness.sh, and
#   BRIDGE   path of magcald-bridge
source "$(dirname "${BASH_SOURCE[0]}")/daemon_harness.sh"
: "${BRIDGE:?}"

BRIDGE_PID=""
BRIDGE_LOG="$WORK/bridge.log"
BRIDGE_CONF="$WORK/bridge.conf"
YAW_DEG=${YAW_DEG:-100}

# On exit (daemon_harness.sh's cleanup, which then stops EXTRA_PIDS, magcald and the bus): the bridge
# first, so it releases its claim while magcald is still there; its log's tail when the test failed.
bridge_cleanup() {
    stop_pids 5 $BRIDGE_PID
    BRIDGE_PID=""
    if [ "$HARNESS_RC" -ne 0 ] && [ -f "$BRIDGE_LOG" ]; then
        echo "---- last lines of magcald-bridge's log ----" >&2
        tail -n 30 "$BRIDGE_LOG" >&2
    fi
}
on_exit bridge_cleanup

# In CI the real clients must be there: a missing one fails the test. Elsewhere it skips (exit 77).
require_program() {
    local what=$1 path=$2
    if [ -x "$path" ] || command -v "$path" >/dev/null 2>&1; then return 0; fi
    if [ "${CI:-}" = true ]; then fail "$what is not installed ($path); scripts/install-nav-clients.sh installs it"; fi
    echo "SKIP: $what is not installed ($path); run scripts/install-nav-clients.sh" >&2
    exit 77
}

# free_port [tcp|udp]: a loopback port nobody uses right now.
free_port() {
    python3 -c 'import socket,sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM if sys.argv[1] == "udp" else socket.SOCK_STREAM)
s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])' "${1:-tcp}"
}

# The still, undistorted world and magcald's config for it: the first WORLD_SENSORS (default 2) sensors of
# the paper platform, same buses, muxes and mountings, with A = I, b = 0. The noise (0.01 µT) is below
# one count (0.077 µT at gain 1), so most samples repeat exactly: the stuck-chip detector is set out of reach.
WORLD_SENSORS=${WORLD_SENSORS:-2}
write_bridge_world() {
    use_world --platform 'trajectory = "still"' --platform "attitude_deg = [0, 0, $YAW_DEG]" --platform 'seed = 7' \
        --sensors "$WORLD_SENSORS" --A identity --b zero --noise 0.01
    no_stuck_detector
}

# magcald up, every sensor calibrated (import_identity: σ̂ 0.05 µT, the world's 0.01 µT noise and one
# count's quantisation, rounded up; a σ̂ of 0 would make HeadingAccuracy NaN and the bridge withhold every
# heading). Its headings are live only while a client streams (the bridge).
start_world() {
    start_bus
    write_bridge_world
    start_magcald
    import_identity
}

# magcald_headings [N]: medians of N reads (0.25 s apart) of magcald's Heading, TrueHeading and
# Declination, "magnetic true declination" in degrees; needs a stream claim to be held (the bridge's).
magcald_headings() {
    local n=${1:-8} i
    for i in $(seq "$n"); do
        printf '%s %s %s\n' "$(mprop Heading | awk '{print $2}')" "$(mprop TrueHeading | awk '{print $2}')" \
            "$(mprop Declination | awk '{print $2}')"
        sleep 0.25
    done | python3 -c 'import sys, statistics as st
rows = [list(map(float, l.split())) for l in sys.stdin if l.strip()]
print(" ".join("%.4f" % st.median(c) for c in zip(*rows)))'
}

# wait_heading SECONDS: until magcald's TrueHeading is a number (someone holds a claim and sensors run).
wait_heading() {
    has_heading() { local v; v=$(mprop TrueHeading | awk '{print $2}'); [ -n "$v" ] && [ "$v" != nan ] && [ "$v" != "-nan" ]; }
    wait_for "$1" "magcald's TrueHeading to be known" has_heading
}

# start_bridge: runs magcald-bridge on $BRIDGE_CONF and waits for "ready". BRIDGE_AS: a command prefix
# (e.g. setpriv to another uid, prlimit) that execs the bridge, so $! is still its pid.
BRIDGE_AS=()
start_bridge() {
    "${BRIDGE_AS[@]}" "$BRIDGE" --config "$BRIDGE_CONF" >>"$BRIDGE_LOG" 2>&1 &
    BRIDGE_PID=$!
    local _
    for _ in $(seq 100); do
        grep -q "ready:" "$BRIDGE_LOG" 2>/dev/null && { log "magcald-bridge (pid $BRIDGE_PID) ready"; return 0; }
        kill -0 "$BRIDGE_PID" 2>/dev/null || fail "magcald-bridge exited at start: $(cat "$BRIDGE_LOG")"
        sleep 0.05
    done
    fail "magcald-bridge not ready within 5 s"
}

# stop_bridge: SIGTERM; it must release its claim and exit 0 within 5 s.
stop_bridge() {
    [ -n "$BRIDGE_PID" ] || return 0
    local pid=$BRIDGE_PID rc=0
    BRIDGE_PID=""
    kill -TERM "$pid"
    for _ in $(seq 50); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
    done
    kill -0 "$pid" 2>/dev/null && { kill -KILL "$pid"; fail "magcald-bridge did not exit within 5 s of SIGTERM"; }
    wait "$pid" || rc=$?
    [ $rc -eq 0 ] || fail "magcald-bridge exited with $rc after SIGTERM"
}

# start_gpsd: a real gpsd (Debian's), in the foreground, serving 127.0.0.1:$GPSD_PORT and reading NMEA
# from udp://127.0.0.1:$GPSD_UDP (gpsd_ports: free ones unless set), until it listens. GPSD_AS: a command
# prefix that execs it (e.g. timeout S). stop_gpsd: SIGTERM, reaped.
GPSD_PID=""
GPSD_AS=()
gpsd_ports() { : "${GPSD_PORT:=$(free_port tcp)}" "${GPSD_UDP:=$(free_port udp)}"; }
start_gpsd() {
    gpsd_ports
    "${GPSD_AS[@]}" gpsd -N -n -S "$GPSD_PORT" -F "$WORK/gpsd.sock" -P "$WORK/gpsd.pid" "udp://127.0.0.1:$GPSD_UDP" \
        >>"$WORK/gpsd.log" 2>&1 &
    GPSD_PID=$!
    EXTRA_PIDS+=("$GPSD_PID")
    for _ in $(seq 50); do
        (exec 3<>"/dev/tcp/127.0.0.1/$GPSD_PORT") 2>/dev/null && return 0
        kill -0 "$GPSD_PID" 2>/dev/null || fail "gpsd exited: $(cat "$WORK/gpsd.log")"
        sleep 0.1
    done
    fail "gpsd not listening on $GPSD_PORT within 5 s"
}
stop_gpsd() { kill "$GPSD_PID"; wait "$GPSD_PID" 2>/dev/null || true; }

# write_gnss_bridge_conf [TOML]: $BRIDGE_CONF with [gnss] reading that gpsd (min_speed_mps 3), then TOML.
write_gnss_bridge_conf() {
    gpsd_ports
    printf '[dbus]\nbus = "%s"\n[gnss]\ngpsd = "127.0.0.1:%s"\nmin_speed_mps = 3\n%s' "$BUS_ADDR" "$GPSD_PORT" "${1:+$1
}" >"$BRIDGE_CONF"
}

# in_tolerance A B TOL [MOD]: |A - B| <= TOL, angles compared modulo MOD (default 360).
in_tolerance() {
    python3 -c 'import sys
a, b, tol = map(float, sys.argv[1:4]); m = float(sys.argv[4])
d = abs((a - b + m / 2) % m - m / 2)
sys.exit(0 if d <= tol else 1)' "$1" "$2" "$3" "${4:-360}"
}
