#!/bin/bash
# backend = "iio" through the real magcald: beside the twelve emulated HMC5843s, sensor iio0 is a fake
# sysfs IIO device directory given as iio_device (a writer keeps its raw values changing, as a
# measuring chip does). Known answers:
#   - iio0 reads: not faulted, SampleCount grows, RawField = raw × in_magn_scale (G) × 100 = (20, −10, 40) µT
#     within the writer's ±2 counts
#   - rate_hz = 10 is written to the writable in_magn_sampling_frequency
#   - iio1 is Debian 12's hmc5843 driver as it is: name hmc5843, in_magn_scale 0.000007692 (10^7/1300 nano
#     units): raw (300, 100, 650) must read raw/1300 G = (23.08, 7.69, 50.0) µT (the quirk table's ×100),
#     not (0.23, 0.077, 0.50), and the log says where the scale came from
#   - iio2: the same files under a name the table does not know, with iio_scale = 0.07692 µT per count:
#     the same µT
#   - iio3: the same files under an unknown name without iio_scale read 100× small (0.55 µT against the
#     55 µT reference field): its FaultReason warns of a units error within one 5-s window, the others
#     carry none
#   - the device directory disappears: iio0 goes faulted (FaultReason set), s00 keeps reading and never
#     faults; the directory comes back: iio0 recovers by itself, ErrorCounts show the fault and recovery
source "$(dirname "$0")/daemon_harness.sh"

DEV="$WORK/sys/bus/iio/devices/iio:device0"
mkdir -p "$DEV"
echo hmc5843 >"$DEV/name"
echo 0.001 >"$DEV/in_magn_scale"                 # gauss per count
echo "0.75 1.5 3 7.5 15 30 75" >"$DEV/sampling_frequency_available"
echo 15 >"$DEV/in_magn_sampling_frequency"
DEVS="$WORK/sys/bus/iio/devices"
for n in 1 2 3; do
    mkdir -p "$DEVS/iio:device$n"
    echo 0.000007692 >"$DEVS/iio:device$n/in_magn_scale"   # the kernel's hmc5843 scale at 1300 counts/G
done
echo hmc5843 >"$DEVS/iio:device1/name"
echo some_magn >"$DEVS/iio:device2/name"
echo other_magn >"$DEVS/iio:device3/name"
WRITER=""
# put [DIR] FILE VALUE: atomic, as sysfs reads are
put() {
    local d=$DEV
    if [ $# -eq 3 ]; then d=$1; shift; fi
    echo "$2" 2>/dev/null >"$d/.$1" && mv -f "$d/.$1" "$d/$1" 2>/dev/null
}
write_raw() {   # k: 0, 1, 2, ... -> raw values that change by whole counts
    local k=0 n
    while :; do
        if [ -d "$DEV" ]; then
            put in_magn_x_raw $((200 + k % 3)) || true
            put in_magn_y_raw $((-100 - k % 2)) || true
            put in_magn_z_raw $((400 + k % 3)) || true
        fi
        for n in 1 2 3; do
            put "$DEVS/iio:device$n" in_magn_x_raw $((300 + k % 3)) || true
            put "$DEVS/iio:device$n" in_magn_y_raw $((100 - k % 2)) || true
            put "$DEVS/iio:device$n" in_magn_z_raw $((650 + k % 3)) || true
        done
        k=$((k + 1))
        sleep 0.05
    done
}
put in_magn_x_raw 200; put in_magn_y_raw -100; put in_magn_z_raw 400
for n in 1 2 3; do put "$DEVS/iio:device$n" in_magn_x_raw 300; put "$DEVS/iio:device$n" in_magn_y_raw 100; put "$DEVS/iio:device$n" in_magn_z_raw 650; done
write_raw &
WRITER=$!
EXTRA_PIDS+=("$WRITER")

start_bus
write_config
sed -i 's/^always_on = .*/always_on = true/' "$CONF"/sensors.d/*.conf   # read without a stream claim
cat >"$CONF/sensors.d/iio0.conf" <<EOC
backend = "iio"
iio_device = "$DEV"
rate_hz = 10
always_on = true
EOC
for n in 1 2 3; do
    printf 'backend = "iio"\niio_device = "%s"\nrate_hz = 10\nalways_on = true\n' "$DEVS/iio:device$n" >"$CONF/sensors.d/iio$n.conf"
done
echo 'iio_scale = 0.07692' >>"$CONF/sensors.d/iio2.conf"   # µT per count: 100/1300
start_magcald

state_is() { [ "$(sprop "$1" State)" = "s \"$2\"" ]; }
samples() { sprop "$1" SampleCount | awk '{print $2}'; }
reading() { ! state_is iio0 faulted && [ "$(samples iio0)" -gt 5 ]; }
wait_for 20 "iio0 reading" reading
raw=$(sprop iio0 RawField)
log "iio0 RawField: $raw"
awk '{ x = $2; y = $3; z = $4; ok = x >= 19.95 && x <= 20.25 && y >= -10.15 && y <= -9.95 && z >= 39.95 && z <= 40.25; exit !ok }' \
    <<<"$raw" || fail "iio0 RawField $raw, expected (20, -10, 40) µT within 2 counts"
for n in 1 2; do
    wait_for 20 "iio$n reading" eval '! state_is iio'$n' faulted && [ "$(samples iio'$n')" -gt 5 ]'
    raw=$(sprop iio$n RawField)
    log "iio$n RawField: $raw"
    # raw/1300 G × 100 µT/G within the writer's ±2 counts: (23.08..23.23, 7.62..7.70, 50.0..50.16) µT
    awk '{ x = $2; y = $3; z = $4; ok = x >= 23.0 && x <= 23.3 && y >= 7.55 && y <= 7.75 && z >= 49.9 && z <= 50.25; exit !ok }' \
        <<<"$raw" || fail "iio$n RawField $raw, expected (23.08, 7.69, 50.0) µT: raw/1300 G (the hmc5843 scale ×100)"
done
grep -q "sensor iio1: hmc5843 (IIO) at .*scale from in_magn_scale × 100" "$LOG" || fail "the log does not say iio1's scale is corrected"
grep -q "sensor iio2: .*scale from iio_scale 0.07692 µT per count (configured)" "$LOG" || fail "the log does not say iio2's scale is configured"
# iio3: 100× small, nobody corrects it: the units warning within one 5-s window (+ start-up).
warned() { sprop iio3 FaultReason | grep -q "below the reference field"; }
wait_for 15 "iio3's units warning in FaultReason" warned
log "iio3 FaultReason: $(sprop iio3 FaultReason)"
state_is iio3 faulted && fail "iio3 faulted: a units warning is not a fault"
grep -q "sensor iio3 .*below the reference field" "$LOG" || fail "the units warning of iio3 is not in the log"
for s in iio0 iio1 iio2 s00; do
    [ "$(sprop $s FaultReason)" = 's ""' ] || fail "$s carries a FaultReason though it is scaled right: $(sprop $s FaultReason)"
done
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
