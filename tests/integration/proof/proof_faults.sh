#!/bin/bash
# Every kind of fault at once on the real daemon (emulated paper platform, faults in emulated seconds):
#   s01 random NACKs (p = 0.1) all the time; s03 disconnected 6-14 s; s05 stuck from 6 s; s07 overflowing
#   from 6 s; s10+s11 on their own bus /dev/i2c-2 whose chips all stop answering 6-14 s; s12 on
#   /dev/i2c-3, which does not exist. (make_fault_emulation.py writes the variant.)
# Known answers, read at t ~ 24 s:
#   - the six healthy sensors (s00 s02 s04 s06 s08 s09) were never faulted, delivered >= 80 % of 50 Hz
#     over the fault window (the daemon's SampleCount) and missed no deadline attributable to the daemon
#     while the others failed (deadline_verdict, harness.sh: none at all with real-time bus workers)
#   - s03, s10, s11: faulted during the outage, back by themselves (not faulted), faults >= 1 and
#     recoveries >= 1, no_ack > 0
#   - s01: no_ack > 0 and still >= 50 % of its samples
#   - s05: stuck > 0; s07: overflows > 0; s12: faulted with a FaultReason naming /dev/i2c-3
#   - the daemon never exits and stops cleanly (exit 0 on SIGTERM)
source "$(dirname "$0")/harness.sh"

start_bus
write_config
sed -i 's/^always_on = .*/always_on = true/' "$CONF"/sensors.d/*.conf   # acquire without a stream claim
python3 "$PROOF_DIR/make_fault_emulation.py" "$EMULATION" "$WORK/faults.toml" "$CONF/sensors.d"
EMULATION="$WORK/faults.toml"
"$MAGCALD" --config "$CONF" --check-config >/dev/null || fail "fault config invalid: $("$MAGCALD" --config "$CONF" --check-config 2>&1)"
start_magcald
note_realtime
healthy="s00 s02 s04 s06 s08 s09"

# (a function, so the count is read again on every try; "$(samples s00)" as an argument would be read once)
s00_reading() { [ "$(samples s00)" -gt 50 ]; }
wait_for 10 "s00 reading" s00_reading
declare -A c0 m0 l0 c1 m1 l1
for s in $healthy s01; do c0[$s]=$(samples "$s"); m0[$s]=$(missed "$s"); l0[$s]=$(late "$s"); done
t0=$(date +%s.%N)
"$LOAD_CLIENT" --address "$BUS_ADDR" --streamers 0 --seconds 18 >"$WORK/canary.json" 2>&1 &   # scheduling canary
CANARY=$!
saw_faulted=""
obs_end=$((SECONDS + 18))
while [ $SECONDS -lt $obs_end ]; do   # 18 s of observation: the outages are at 6-14 s emulated time
    alive
    for s in s03 s10 s11 s12; do [ "$(state "$s")" = faulted ] && saw_faulted="$saw_faulted $s"; done
    for s in $healthy; do [ "$(state "$s")" = faulted ] && fail "healthy $s faulted: $(sprop "$s" FaultReason)"; done
    sleep 1
done
for s in $healthy s01; do c1[$s]=$(samples "$s"); m1[$s]=$(missed "$s"); l1[$s]=$(late "$s"); done
t1=$(date +%s.%N)   # the counters above were read over ~1 s: the window ends after them
wait "$CANARY" || fail "canary: $(cat "$WORK/canary.json")"
read -r cc cm _ < <(canary_of "$WORK/canary.json")
# Wait for the recoveries (reconnect at 14 s emulated, plus backoff of at most a few seconds).
for s in s03 s10 s11; do
    echo "$saw_faulted" | grep -qw "$s" || fail "$s was never seen faulted during its outage"
    not_faulted() { [ "$(state "$1")" != faulted ]; }
    wait_for 20 "$s back after its reconnect" not_faulted "$s"
done
window=$(echo "$t1 - $t0" | bc -l)
report=""
for s in $healthy; do
    n=$(( c1[$s] - c0[$s] ))
    md=$(( m1[$s] - m0[$s] ))
    rate=$(echo "$n / $window" | bc -l)
    report="$report $s:$(printf '%.1f' "$rate")Hz"
    lw=$(( l1[$s] - l0[$s] ))
    report="$report/${md}missed/${lw}late"
    deadline_verdict "healthy $s during the faults of the others" "$md" "$lw" "$cm"
    [ "$(echo "$rate >= 40" | bc)" = 1 ] || fail "healthy $s delivered only $rate Hz (expected 50)"
    [ "$(counter "$s" faults)" -eq 0 ] || fail "healthy $s counts $(counter "$s" faults) faults"
done
log "healthy sensors over ${window}s (rate/missed deadlines):$report, 0 faults; scheduling canary missed $cm of $cc"
for s in s03 s10 s11; do
    f=$(counter "$s" faults); r=$(counter "$s" recoveries); na=$(counter "$s" no_ack)
    [ "$f" -ge 1 ] && [ "$r" -ge 1 ] && [ "$na" -gt 0 ] || fail "$s counters do not show the outage: faults $f recoveries $r no_ack $na"
    log "$s: faulted and recovered by itself (faults $f, recoveries $r, no_ack $na), now $(state "$s")"
done
na=$(counter s01 no_ack)
n01=$(( c1[s01] - c0[s01] ))
[ "$na" -gt 0 ] || fail "s01 with random NACKs counts no no_ack"
[ "$(echo "$n01 / $window >= 25" | bc -l)" = 1 ] || fail "s01 delivered only $n01 samples in ${window}s"
log "s01: $na NACKs counted, $(printf '%.1f' "$(echo "$n01 / $window" | bc -l)") Hz delivered, state $(state s01)"
st=$(counter s05 stuck)
[ "$st" -gt 0 ] || fail "s05 frozen since 6 s counts stuck = $st (state $(state s05))"
log "s05 stuck: counter $st, state $(state s05), $(sprop s05 FaultReason)"
ov=$(counter s07 overflows)
[ "$ov" -gt 0 ] || fail "s07 overflowing since 6 s counts overflows = $ov"
log "s07 overflow: counter $ov, state $(state s07)"
[ "$(state s12)" = faulted ] || fail "s12 on a missing bus is $(state s12)"
sprop s12 FaultReason | grep -q "i2c-3" || fail "s12 FaultReason does not name its bus: $(sprop s12 FaultReason)"
log "s12 (no /dev/i2c-3): faulted, $(sprop s12 FaultReason), faults $(counter s12 faults)"
alive
stop_magcald
log "PASS"
