#!/bin/bash
# Fault isolation with the real daemon: in a copy of the paper platform, s03 stops acknowledging at
# t = 8 s of emulated time and comes back at t = 16 s (emulation faults disconnect/reconnect_after_s).
# Known answers: s03 goes "faulted" (FaultReason set) and returns by itself to a reading state; its
# ErrorCounts show >= 1 fault and >= 1 recovery; s00 (same bus, other mux channel) keeps delivering
# samples during the outage and is never faulted; the daemon keeps running.
source "$(dirname "$0")/daemon_harness.sh"

start_bus
write_config
sed -i 's/^always_on = .*/always_on = true/' "$CONF"/sensors.d/*.conf   # read without a stream claim
awk '
    /^name = "s03"/ { in_s03 = 1 }
    /^\[\[bus.sensor\]\]/ { in_s03 = 0 }
    { print }
    in_s03 && /^noise_uT/ { print "faults = { disconnect_after_s = 8, reconnect_after_s = 16 }" }
' "$EMULATION" >"$WORK/fault.toml"
grep -q disconnect_after_s "$WORK/fault.toml" || fail "could not add the fault to the emulation file"
EMULATION="$WORK/fault.toml"
start_magcald

state_is() { [ "$(sprop "$1" State)" = "s \"$2\"" ]; }
reading() { ! state_is s03 faulted && [ "$(sprop s03 SampleCount | awk '{print $2}')" -gt 0 ]; }
wait_for 10 "s03 reading before the fault" reading
c0=$(sprop s00 SampleCount | awk '{print $2}')
wait_for 25 "s03 faulted after its disconnect" state_is s03 faulted
log "s03 faulted: $(sprop s03 FaultReason)"
[ -n "$(sprop s03 FaultReason | sed 's/^s ""$//')" ] || fail "s03 faulted without a FaultReason"
state_is s00 faulted && fail "s00 faulted together with s03"
c1=$(sprop s00 SampleCount | awk '{print $2}')
back() { ! state_is s03 faulted; }
wait_for 30 "s03 back after its reconnect" back
c2=$(sprop s00 SampleCount | awk '{print $2}')
log "s03 back: $(sprop s03 State); s00 samples $c0 -> $c1 (at the fault) -> $c2 (at the recovery)"
[ "$c2" -gt "$c1" ] && [ "$c1" -gt "$c0" ] || fail "s00 did not keep reading during s03's outage ($c0, $c1, $c2)"
counts=$("${BUSCTL[@]}" --json=short get-property $NAME $MPATH/sensors/s03 $SIFACE ErrorCounts)
faults=$(grep -oE '"faults":[0-9]+' <<<"$counts" | cut -d: -f2)
recov=$(grep -oE '"recoveries":[0-9]+' <<<"$counts" | cut -d: -f2)
[ "${faults:-0}" -ge 1 ] && [ "${recov:-0}" -ge 1 ] || fail "s03 ErrorCounts do not show the fault and recovery: $counts"
log "s03 ErrorCounts: faults $faults, recoveries $recov"
for s in $(sensor_names); do
    [ "$s" = s03 ] && continue
    f=$("${BUSCTL[@]}" --json=short get-property $NAME $MPATH/sensors/$s $SIFACE ErrorCounts | grep -oE '"faults":[0-9]+' | cut -d: -f2)
    [ "${f:-0}" -eq 0 ] || fail "$s faulted $f times though only s03 was disconnected"
done
log "the other 11 sensors never faulted"
stop_magcald
log "PASS"
