#!/bin/bash
# Helpers of the proof tests on top of the daemon harness (tests/integration/daemon_harness.sh, sourced:
# private dbus-daemon, config for the emulated paper platform, start/stop of the real magcald).
source "$(dirname "${BASH_SOURCE[0]}")/../daemon_harness.sh"
PROOF_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

# counter SENSOR KEY: one ErrorCounts entry (0 when absent).
counter() {
    local v
    v=$("${BUSCTL[@]}" --json=short get-property "$NAME" "$MPATH/sensors/$1" "$SIFACE" ErrorCounts |
        grep -oE "\"$2\":[0-9]+" | cut -d: -f2 | head -1)
    echo "${v:-0}"
}
samples() { sprop "$1" SampleCount | awk '{print $2}'; }
missed() { sprop "$1" MissedDeadlines | awk '{print $2}'; }
state() { sprop "$1" State | awk '{print $2}' | tr -d '"'; }
alive() { kill -0 "$MAGCALD_PID" 2>/dev/null || fail "magcald (pid $MAGCALD_PID) is gone"; }
# rss_kb PID / cpu_ticks PID: from /proc.
rss_kb() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status"; }
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }

# Missed deadlines: the daemon counts every acquisition deadline it was late for by a period or more,
# whatever the cause. On a loaded CI machine (2 cores shared by compiles) the scheduler alone makes some
# late. proof_load_client's canary thread, on the same 20 ms grid, measures that share; what the daemon
# may miss is CYCLES x (3 x canary share + 2 %), or 0 with PROOF_STRICT_DEADLINES=1. (The daemon's
# acquisition thread also runs the emulated hardware, so it needs more CPU per cycle than the canary and
# is hit harder by a saturated machine: measured 2-3x the canary's share with 70 clients and compiles.)
missed_allowed() {   # CYCLES CANARY_CYCLES CANARY_MISSED -> allowed count
    if [ -n "${PROOF_STRICT_DEADLINES:-}" ]; then echo 0; return; fi
    echo "$1 * (${PROOF_CANARY_FACTOR:-3} * $3 / ($2 + 1) + 0.02)" | bc -l | cut -d. -f1 | sed 's/^$/0/'
}
# canary FILE.json -> "CYCLES MISSED"
canary_of() { python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); print(r["canary_cycles"], r["canary_missed"])' "$1"; }

# start_bus_limited MAX_OUTGOING_BYTES: like start_bus, with a per-connection limit on what the bus keeps
# queued for one client (the system bus has such limits too): a client that never reads loses messages
# beyond it instead of growing the bus without bound.
start_bus_limited() {
    cat >"$WORK/bus.conf" <<EOF2
<!DOCTYPE busconfig PUBLIC "-//freedesktop//DTD D-Bus Bus Configuration 1.0//EN"
 "http://www.freedesktop.org/standards/dbus/1.0/busconfig.dtd">
<busconfig>
  <type>session</type>
  <listen>$BUS_ADDR</listen>
  <auth>EXTERNAL</auth>
  <limit name="max_outgoing_bytes">$1</limit>
  <limit name="max_message_size">$1</limit>
  <policy context="default">
    <allow user="*"/>
    <allow own="*"/>
    <allow send_type="method_call"/>
    <allow send_destination="*" eavesdrop="true"/>
    <allow eavesdrop="true"/>
  </policy>
</busconfig>
EOF2
    dbus-daemon --config-file="$WORK/bus.conf" --nofork --nopidfile >"$WORK/dbus.log" 2>&1 &
    BUS_PID=$!
    for _ in $(seq 100); do [ -S "$BUS_SOCKET" ] && break; sleep 0.05; done
    [ -S "$BUS_SOCKET" ] || fail "private dbus-daemon did not start: $(cat "$WORK/dbus.log")"
    chmod 777 "$BUS_SOCKET"
}
