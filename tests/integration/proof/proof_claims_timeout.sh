#!/bin/bash
# Second hostile round, rows 14 and 15, through the real magcald on a private bus with the system bus's
# default-deny rules and the shipped policy (dbus/org.magcald.Magcald1.conf), as daemon_test_policy.sh:
#  14  two loops of ClaimStream (and ReleaseStream) as uid 65534 for 5 s: hundreds of claims, and at most
#      2 info lines about streams in magcald's log (claims are logged at debug, with one summary a minute)
#  15  StartCalibrationWithOptions with timeout_s 4294967295 and 86401: org.magcald.Error.InvalidArgument
#      naming the range; 86400 (the configuration's maximum) starts a sweep
[ "$(id -u)" = 0 ] || { echo "SKIP: running a client as another uid (setpriv) needs root"; exit 77; }
source "$(dirname "$0")/harness.sh"
launch_private_bus "$WORK/bus.conf" "$BUS_SOCKET" system "$SYSTEM_BUS_POLICY
  <include>$SOURCE_DIR/dbus/org.magcald.Magcald1.conf</include>" || fail "dbus-daemon did not start with the policy"
write_config
start_magcald

# ---- 14: claim loops as nobody ----
before=$(grep -c "stream" "$LOG" || true)
claim_loop() {
    local end=$((SECONDS + 5)) n=0
    while [ $SECONDS -lt $end ]; do
        setpriv --reuid=65534 --regid=65534 --clear-groups busctl --address="$BUS_ADDR" call $NAME $MPATH $MIFACE ClaimStream >/dev/null 2>&1 && n=$((n + 1))
        setpriv --reuid=65534 --regid=65534 --clear-groups busctl --address="$BUS_ADDR" call $NAME $MPATH $MIFACE ReleaseStream >/dev/null 2>&1 || true
    done
    echo "$n" >"$WORK/claims.$1"
}
claim_loop 1 & L1=$!
claim_loop 2 & L2=$!
wait $L1 $L2
claims=$(($(cat "$WORK/claims.1") + $(cat "$WORK/claims.2")))
sleep 0.5
lines=$(($(grep -c "stream" "$LOG" || true) - before))
log "two ClaimStream loops as uid 65534 for 5 s: $claims claims; $lines log lines about streams"
[ "$claims" -ge 20 ] || fail "only $claims claims went through: the loop proves nothing"
[ "$lines" -le 2 ] || fail "$lines log lines for $claims claims (expected at most one summary line): $(grep stream "$LOG" | tail -3)"
[ "$(mprop StreamClients)" = "u 0" ] ||
    fail "claims left behind: $(mprop StreamClients)"

# ---- 15: StartCalibrationWithOptions' timeout_s in the configuration's range ----
for t in 4294967295 86401 0; do
    out=$(mcall StartCalibrationWithOptions 'asa{sv}' 0 1 timeout_s u $t 2>&1) && fail "timeout_s $t accepted"
    grep -q "InvalidArgument\|1 to 86400\|at least 1" <<<"$out" || fail "timeout_s $t: $out"
    log "timeout_s $t: $out"
done
# The error name itself (busctl prints only the message; dbus-send cannot send a{sv}): gdbus shows it.
command -v gdbus >/dev/null || fail "gdbus (libglib2.0-bin) is needed to see the D-Bus error name"
out=$(gdbus call --address "$BUS_ADDR" --dest $NAME --object-path $MPATH --method $MIFACE.StartCalibrationWithOptions \
    "@as []" "{'timeout_s': <@u 4294967295>}" 2>&1) && fail "gdbus: timeout_s 4294967295 accepted"
grep -q "org.magcald.Error.InvalidArgument" <<<"$out" || fail "timeout_s 4294967295: expected org.magcald.Error.InvalidArgument, got $out"
grep -q "86400" <<<"$out" || fail "the error does not give the range: $out"
log "gdbus timeout_s 4294967295: $out"
[ "$(mprop CalibrationState)" = 's "idle"' ] || fail "a refused call changed CalibrationState: $(mprop CalibrationState)"
mcall StartCalibrationWithOptions 'asa{sv}' 0 1 timeout_s u 86400 || fail "timeout_s 86400 (the maximum) refused"
[ "$(mprop CalibrationState)" = 's "collecting"' ] || fail "timeout_s 86400 did not start a sweep: $(mprop CalibrationState)"
mcall CancelCalibration
stop_magcald
log "PASS"
