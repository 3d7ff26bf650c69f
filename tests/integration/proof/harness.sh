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

# Missed deadlines: the daemon counts every acquisition deadline it was a period or more late for, and of
# those the late_wakeups: deadlines that had already passed when the kernel woke the bus worker. The rest
# passed while the worker was awake (its own work, locks, bus transfers): the daemon's. The bus workers
# run SCHED_FIFO when allowed (acquisition.realtime_priority; root may), so no ordinary load in the
# machine delays their wake-ups; what still does is the machine itself stalling (on the 2-core VM here a
# SCHED_FIFO thread and an ordinary one both saw wake-ups up to 19 ms late while it compiled). The
# canary of proof_load_client, a thread on the same 20 ms grid at the same priority, measures that.
late() { counter "$1" late_wakeups; }
# realtime_all: every sensor's bus worker runs with a real-time priority (Sensor1.RealTime).
realtime_all() {
    local s
    for s in $(sensor_names); do [ "$(sprop "$s" RealTime | awk '{print $2}')" = true ] || return 1; done
}
# deadline_verdict WHAT MISSED LATE [STALLED]: fails unless the daemon's own share (MISSED - LATE) is 0;
# with PROOF_STRICT_DEADLINES=1 (a quiet machine) MISSED itself must be 0. STALLED: sensor-deadlines the
# machine itself stalled through while the worker was awake (a canary's missed cycles times the sensors
# on that grid: a vCPU descheduled mid-cycle misses every sensor of the cycle, measured at load 15 on the
# 2-core VM: 104 missed, 103 of them late wake-ups, the canary 7 cycles); 0 on a quiet machine.
deadline_verdict() {
    local own=$(($2 - $3)) stalled=${4:-0}
    [ "$own" -le "$stalled" ] || fail "$1: $own missed deadlines attributable to the daemon (missed $2, of which late wake-ups $3; the machine stalled through $stalled)"
    if [ -n "${PROOF_STRICT_DEADLINES:-}" ]; then
        [ "$2" -eq 0 ] || fail "$1: $2 missed deadlines (PROOF_STRICT_DEADLINES; real-time bus workers: ${REALTIME:-no})"
    fi
}
# REALTIME=yes|no after the daemon started, logged.
note_realtime() {
    if realtime_all; then REALTIME=yes; else REALTIME=no; fi
    log "bus workers real-time (SCHED_FIFO): $REALTIME"
}
# canary FILE.json -> "CYCLES MISSED REALTIME"
canary_of() { python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); print(r["canary_cycles"], r["canary_missed"], str(r["canary_realtime"]).lower())' "$1"; }

# start_bus_limited MAX_OUTGOING_BYTES: like start_bus, with a per-connection limit on what the bus keeps
# queued for one client (the system bus has such limits too): a client that never reads loses messages
# beyond it instead of growing the bus without bound.
start_bus_limited() {
    launch_private_bus "$WORK/bus.conf" "$BUS_SOCKET" session "  <limit name=\"max_outgoing_bytes\">$1</limit>
  <limit name=\"max_message_size\">$1</limit>
$OPEN_BUS_POLICY" || fail "cannot start the limited test bus"
}
