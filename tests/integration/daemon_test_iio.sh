#!/bin/bash
# backend = "iio" through the real magcald: beside the twelve emulated HMC5843s, sensor iio0 is a fake
# sysfs IIO device directory given as iio_device (a writer keeps its raw values changing, as a
# measuring chip does). Known answers:
#   - iio0 reads: not faulted, SampleCount grows, RawField = raw × in_magn_scale (G) × 100 = (20, −10, 40) µT
#     within the writer's ±2 counts
#   - rate_hz = 10 is written to the writable in_magn_sampling_frequency
#   - the device directory disappears: iio0 goes faulted (FaultReason set), s00 keeps reading and never
#     faults; the directory comes back: iio0 recovers by itself, ErrorCounts show the fault and recovery
source "$(dirname "$0")/daemon_harness.sh"

DEV="$WORK/sys/bus/iio/devices/iio:device0"
mkdir -p "$DEV"
echo hmc5843 >"$DEV/name"
echo 0.001 >"$DEV/in_magn_scale"                 # gauss per count
echo "0.75 1.5 3 7.5 15 30 75" >"$DEV/sampling_frequency_available"
echo 15 >"$DEV/in_magn_sampling_frequency"
WRITER=""
put() { echo "$2" 2>/dev/null >"$DEV/.$1" && mv -f "$DEV/.$1" "$DEV/$1" 2>/dev/null; }   # atomic, as sysfs reads are
write_raw() {   # k: 0, 1, 2, ... -> raw values that change by whole counts
    local k=0
    while :; do
        if [ -d "$DEV" ]; then
            put in_magn_x_raw $((200 + k % 3)) || true
            put in_magn_y_raw $((-100 - k % 2)) || true
            put in_magn_z_raw $((400 + k % 3)) || true
        fi
        k=$((k + 1))
        sleep 0.05
    done
}
put in_magn_x_raw 200; put in_magn_y_raw -100; put in_magn_z_raw 400
write_raw &
WRITER=$!
trap 'rc=$?; kill "$WRITER" 2>/dev/null || true; (exit $rc); harness_cleanup' EXIT

start_bus
write_config
sed -i 's/^always_on = .*/always_on = true/' "$CONF"/sensors.d/*.conf   # read without a stream claim
cat >"$CONF/sensors.d/iio0.conf" <<EOC
backend = "iio"
iio_device = "$DEV"
rate_hz = 10
always_on = true
EOC
start_magcald

state_is() { [ "$(sprop "$1" State)" = "s \"$2\"" ]; }
samples() { sprop "$1" SampleCount | awk '{print $2}'; }
reading() { ! state_is iio0 faulted && [ "$(samples iio0)" -gt 5 ]; }
wait_for 20 "iio0 reading" reading
raw=$(sprop iio0 RawField)
log "iio0 RawField: $raw"
awk '{ x = $2; y = $3; z = $4; ok = x >= 19.95 && x <= 20.25 && y >= -10.15 && y <= -9.95 && z >= 39.95 && z <= 40.25; exit !ok }' \
    <<<"$raw" || fail "iio0 RawField $raw, expected (20, -10, 40) µT within 2 counts"
[ "$(cat "$DEV/in_magn_sampling_frequency")" = 10 ] || fail "in_magn_sampling_frequency is $(cat "$DEV/in_magn_sampling_frequency"), expected 10"
grep -q 'iio' <<<"$(sprop iio0 Device)" || fail "iio0 Device: $(sprop iio0 Device)"

mv "$DEV" "$WORK/sys/bus/iio/devices/gone"
c0=$(samples s00)
wait_for 20 "iio0 faulted after its device disappeared" state_is iio0 faulted
log "iio0 faulted: $(sprop iio0 FaultReason)"
[ -n "$(sprop iio0 FaultReason | sed 's/^s ""$//')" ] || fail "iio0 faulted without a FaultReason"
state_is s00 faulted && fail "s00 faulted together with iio0"
sleep 1
c1=$(samples s00)
[ "$c1" -gt "$c0" ] || fail "s00 stopped reading while iio0 was gone ($c0 -> $c1)"

mv "$WORK/sys/bus/iio/devices/gone" "$DEV"
back() { ! state_is iio0 faulted; }
wait_for 30 "iio0 back after its device returned" back
n0=$(samples iio0)
sleep 1
n1=$(samples iio0)
[ "$n1" -gt "$n0" ] || fail "iio0 recovered but does not read ($n0 -> $n1)"
counts=$("${BUSCTL[@]}" --json=short get-property $NAME $MPATH/sensors/iio0 $SIFACE ErrorCounts)
faults=$(grep -oE '"faults":[0-9]+' <<<"$counts" | cut -d: -f2)
recov=$(grep -oE '"recoveries":[0-9]+' <<<"$counts" | cut -d: -f2)
[ "${faults:-0}" -ge 1 ] && [ "${recov:-0}" -ge 1 ] || fail "iio0 ErrorCounts do not show the fault and recovery: $counts"
f=$("${BUSCTL[@]}" --json=short get-property $NAME $MPATH/sensors/s00 $SIFACE ErrorCounts | grep -oE '"faults":[0-9]+' | cut -d: -f2)
[ "${f:-0}" -eq 0 ] || fail "s00 faulted $f times though only iio0 was gone"
log "iio0: faults $faults, recoveries $recov; s00 never faulted"
stop_magcald
log "PASS"
