#!/bin/bash
# D-Bus bad input and authorization against the real daemon, from sd-bus (proof_dbus_abuse.cpp) and busctl (not our code):
#   - wrong types/counts, unknown methods/objects/sensors, empty/duplicate/huge names and arrays
#     (100 000 names, a 1 MB name), NaN/inf/extremes in SetAttitude, Rollback(0)/(2^32-1), state errors:
#     each gets its documented error name (proof_dbus_abuse.cpp bad-input lists every case)
#   - clients vanishing mid-call (call sent, connection closed before the answer), vanished stream
#     claimers (StreamClients returns to 0), half-open connections
#   - unprivileged callers: uid 65534 (nobody) and a second existing uid (user 'daemon') get AccessDenied for every
#     state-changing method found by introspection, and can read every property
#   - calls during shutdown: 400 calls in flight while SIGTERM arrives; magcald exits 0 within 10 s
#   - the daemon is alive and answering after each group
source "$(dirname "$0")/harness.sh"
start_bus
write_config
start_magcald
abuse() { "$ABUSE_CLIENT" "$BUS_ADDR" "$@"; }

abuse bad-input >"$WORK/bad-input.txt" 2>&1 || { cat "$WORK/bad-input.txt"; fail "bad input"; }
log "bad input: $(grep -c '^ok' "$WORK/bad-input.txt") cases answered as documented"
grep '^ok\|^   ' "$WORK/bad-input.txt" | sed 's/^/    /' | head -80
alive
# busctl with a wrong signature too (a second client library).
out=$("${BUSCTL[@]}" call $NAME $MPATH $MIFACE SetAttitude s nan 2>&1) && fail "busctl SetAttitude(s) succeeded"
log "busctl SetAttitude(s): $out"
out=$("${BUSCTL[@]}" call $NAME $MPATH $MIFACE SetAttitude ddd nan 0 1 2>&1) && fail "busctl SetAttitude(nan) succeeded"
echo "$out" | grep -qi "gravity\|finite" || fail "busctl SetAttitude(nan): no useful message: $out"
log "busctl SetAttitude(nan,0,1): $out"

abuse vanish >"$WORK/vanish.txt" 2>&1 || { cat "$WORK/vanish.txt"; fail "vanishing clients"; }
log "vanishing clients: $(grep -m1 StreamClients "$WORK/vanish.txt")"
alive

other_uid=$(id -u daemon 2>/dev/null || echo 2)
for uid in 65534 "$other_uid"; do
    setpriv --reuid=$uid --regid=$uid --clear-groups "$ABUSE_CLIENT" "$BUS_ADDR" authz >"$WORK/authz-$uid.txt" 2>&1 ||
        { cat "$WORK/authz-$uid.txt"; fail "authorization as uid $uid"; }
    log "uid $uid: $(grep -c 'AccessDenied' "$WORK/authz-$uid.txt") state-changing calls denied, $(grep -m1 'methods checked' "$WORK/authz-$uid.txt" | xargs), $(grep -m1 'objects read' "$WORK/authz-$uid.txt" | xargs)"
done
[ "$(mprop CalibrationState)" != 's "collecting"' ] || fail "an unprivileged StartCalibration started a sweep"
alive

# Calls in flight during shutdown.
abuse shutdown-burst 400 >"$WORK/burst.txt" 2>&1 &
BURST=$!
sleep 0.3
pid=$MAGCALD_PID
t0=$SECONDS
stop_magcald    # SIGTERM; fails unless exit 0 within 10 s
wait "$BURST" || true
log "SIGTERM with calls in flight: magcald (pid $pid) exited 0 after $((SECONDS - t0)) s; $(cat "$WORK/burst.txt" | tail -1)"
grep -qiE "AddressSanitizer|runtime error|terminate called|Segmentation" "$LOG" && fail "crash signature in the log"
log "PASS"
