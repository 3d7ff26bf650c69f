#!/bin/bash
# The bridge harness (bridge_harness.sh on daemon_harness.sh) stops every process it started on every way
# out of a test. harness_cleanup_child.sh brings up the private bus, magcald, magcald-bridge and gpsd (and
# signalk-server and a process that ignores SIGTERM in mode fail), then leaves by a failed check, set -e,
# SIGTERM, SIGHUP or its normal end. Known answers: its exit status (1, 1, 143, 129, 0) and, once it has
# exited, no process whose command line holds its work directory (pgrep -f), where at least 4 (bus,
# magcald, bridge, gpsd; 6 in mode fail) ran before. (Before: a failed check's `(exit $rc)` under set -e
# ended the EXIT trap before it stopped magcald and the bus: both kept running.)
set -euo pipefail
CHILD="$(dirname "$0")/harness_cleanup_child.sh"
PROBE_DIR=$(mktemp -d /tmp/magcald-cleanup.XXXXXX)
trap 'rm -rf "$PROBE_DIR"' EXIT
log() { printf '[%s] %s\n' "$(date +%H:%M:%S)" "$*"; }
failed=0

run_mode() {
    local mode=$1 signal=$2 want_rc=$3 want_procs=$4
    local probe="$PROBE_DIR/$mode" out="$PROBE_DIR/$mode.log" pid rc=0 work n left
    CLEANUP_PROBE=$probe bash "$CHILD" "$mode" >"$out" 2>&1 &
    pid=$!
    for _ in $(seq 600); do
        [ -s "$probe" ] && break
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
    done
    if [ ! -s "$probe" ]; then
        wait "$pid" || rc=$?
        [ $rc -eq 77 ] && { cat "$out"; exit 77; }
        echo "FAIL $mode: the child did not bring everything up (exit $rc):"; tail -40 "$out"
        failed=1; return
    fi
    work=$(cat "$probe")
    n=$(pgrep -f "$work" | wc -l)
    if [ -n "$signal" ]; then kill -s "$signal" "$pid"; else touch "$probe.go"; fi
    wait "$pid" || rc=$?
    left=$(pgrep -af "$work" || true)
    if [ "$n" -lt "$want_procs" ]; then
        echo "FAIL $mode: only $n processes of $work ran before (expected $want_procs at least)"; failed=1
    fi
    if [ $rc -ne "$want_rc" ]; then
        echo "FAIL $mode: exit status $rc (expected $want_rc)"; tail -20 "$out"; failed=1
    fi
    if [ -n "$left" ]; then
        echo "FAIL $mode: still running after the test exited:"; echo "$left"
        failed=1
        pkill -KILL -f "$work" || true   # ours: every one holds this test's own work directory
    else
        log "ok   $mode: exit $rc, $n processes ran, none left"
    fi
    [ $rc -eq 0 ] || rm -rf "$work"   # kept for a failed test; nothing to look at here
}

run_mode fail "" 1 6
run_mode errexit "" 1 4
run_mode term TERM 143 4
run_mode hup HUP 129 4
run_mode pass "" 0 4
[ $failed -eq 0 ] || exit 1
log "PASS"
