#!/bin/bash
# Run-time consistency through the real daemon: six undistorted HMC5843s of the paper platform (still,
# level, yaw 100°, noise 0.05 µT), identity calibrations imported (no sweep), a stream claim held by
# `magcalctl watch`, and a local disturbance of s03 of 25 µT on its y axis from platform time 10 s to 22 s
# ([[platform.event]] with until_s). Known answers:
#   - s03's Health is "ok" before the disturbance, "inconsistent" from within 3 s of its start until its end,
#     and "ok" again within 8 s of its end (the check clears after 3 s of agreement); the five others stay "ok"
#   - its Disagreement during it is the angle and length difference of f + R_s03·(0, 25, 0) against f, the
#     field in the platform frame (within 0.3° and 0.3 µT)
#   - the array Heading moves at most 0.5° from its median before the disturbance, throughout
#   - `magcalctl status --json` says "health": "inconsistent" for s03 then, and the human table too
# Platform time is measured from just before magcald starts (it creates the world), so the test's clock is
# ahead of it by the daemon's start-up (< 1 s); each read is bracketed by the times before and after it.
source "$(dirname "$0")/daemon_harness.sh"
: "${MAGCALCTL:?}"
ctl() { "$MAGCALCTL" --bus "$BUS_ADDR" "$@"; }
AT=10
UNTIL=22

start_bus
use_world --platform 'trajectory = "still"' --platform 'attitude_deg = [0, 0, 100]' --platform 'seed = 7' \
    --section "$(printf '\n[[platform.event]]\nat_s = %s\nuntil_s = %s\nsensor = "s03"\nb_uT = [0, 25, 0]' "$AT" "$UNTIL")" \
    --sensors 6 --A identity --b zero --noise 0.05
no_stuck_detector

T0=$EPOCHREALTIME
start_magcald
import_identity
watch_stream 60
now() { awk -v a="$EPOCHREALTIME" -v b="$T0" 'BEGIN { printf "%.2f", a - b }'; }   # no fork of python: the polls stay fast
all_ok() { for s in $(sensor_names); do [ "$(sprop "$s" Health)" = 's "ok"' ] || return 1; done; }
wait_for 8 "every sensor's Health to be ok" all_ok
log "all six ok at platform t ≈ $(now) s"

# Poll s03's Health, Disagreement and the array Heading until 8 s after the disturbance ends.
: >"$WORK/trace.txt"
status_seen=""
while :; do
    # Each read is stamped with the times just before and just after it: platform time lies between the
    # two (late by the daemon's start-up at most).
    t_before=$(now)
    h=$(sprop s03 Health | awk '{print $2}' | tr -d '"')
    t_after=$(now)
    printf '%s %s %s %s %s\n' "$t_before" "$t_after" "$h" "$(mprop Heading | awk '{print $2}')" \
        "$(sprop s03 Disagreement | awk '{print $3, $4}')" >>"$WORK/trace.txt"
    awk -v t="$t_after" -v u="$UNTIL" 'BEGIN { exit !(t < u + 8.5) }' || break
    if [ -z "$status_seen" ] && awk -v t="$t_after" -v a="$AT" 'BEGIN { exit !(t > a + 5) }'; then
        ctl status --json >"$WORK/status.json" || fail "magcalctl status --json failed"
        ctl status >"$WORK/status.txt" || fail "magcalctl status failed"
        for s in s00 s01 s02 s04 s05; do
            [ "$(sprop "$s" Health)" = 's "ok"' ] || fail "$s is $(sprop "$s" Health) while only s03 is disturbed"
        done
        status_seen=1
    fi
    sleep 0.2
done
all_ok || fail "not every sensor is ok 8.5 s after the disturbance ended"

python3 "$SOURCE_DIR/tests/integration/consistency_verdict.py" "$WORK/trace.txt" "$AT" "$UNTIL" "$EMULATION" ||
    fail "the consistency check's answers differ (trace in $WORK/trace.txt)"
grep -A3 '"name": "s03"' "$WORK/status.json" | grep -q '"health": "inconsistent"' ||
    fail "status --json during the disturbance: $(cat "$WORK/status.json")"
grep -E '^s03 ' "$WORK/status.txt" | grep -q inconsistent || fail "status table during the disturbance: $(cat "$WORK/status.txt")"
log "status: $(grep -E '^s03 ' "$WORK/status.txt")"
kill "$WATCH" 2>/dev/null || true
wait "$WATCH" 2>/dev/null || true
log "PASS"
