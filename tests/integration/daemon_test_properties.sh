#!/bin/bash
# The daemon on the emulated paper platform publishes what the XML promises, checked with busctl and
# dbus-send (not our own client):
#   - Manager1.Sensors lists the twelve configured sensors; ObjectManager.GetManagedObjects has 12 Sensor1 objects
#   - introspection shows every method, property and signal of dbus/org.magcald.*.xml
#   - fresh state: every sensor uncalibrated, Bias (0,0,0), Correction identity, Verdict ""
#   - FieldNorm is the configured reference; RawField becomes finite (always-on acquisition)
#   - bad arguments give the promised org.magcald.Error.* names
#   - a stream claim of a client that leaves the bus is released (StreamClients back to 0)
source "$(dirname "$0")/daemon_harness.sh"

start_bus
write_config
sed -i 's/^always_on = .*/always_on = true/' "$CONF"/sensors.d/*.conf   # read without a stream claim
start_magcald

# --- objects
paths=$(mprop Sensors)
n=$(awk '{print $2}' <<<"$paths")
[ "$n" = 12 ] || fail "Sensors has $n entries, expected 12: $paths"
for s in $(sensor_names); do
    grep -q "\"$MPATH/sensors/$s\"" <<<"$paths" || fail "Sensors lacks $MPATH/sensors/$s"
done
managed=$(dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $MPATH org.freedesktop.DBus.ObjectManager.GetManagedObjects)
count=$(grep -c "string \"$SIFACE\"" <<<"$managed" || true)
[ "$count" = 12 ] || fail "GetManagedObjects lists $count $SIFACE objects, expected 12"
log "12 sensor objects (Sensors property and ObjectManager)"

# --- every XML member is really there
for x in Manager1:$MPATH Sensor1:$MPATH/sensors/s00; do
    iface=${x%%:*}
    path=${x#*:}
    intro=$("${BUSCTL[@]}" introspect $NAME "$path" "org.magcald.$iface")
    for m in $(grep -oE '<(method|property|signal) name="[A-Za-z]+"' "$SOURCE_DIR/dbus/org.magcald.$iface.xml" | sed 's/.*name="//; s/"//'); do
        grep -qE "^\.$m " <<<"$intro" || fail "org.magcald.$iface.$m missing in introspection of $path"
    done
done
log "introspection matches the XML"

# --- per-sensor properties on a fresh state directory
for s in $(sensor_names); do
    [ "$(sprop "$s" Name)" = "s \"$s\"" ] || fail "$s: Name is $(sprop "$s" Name)"
    state=$(sprop "$s" State)
    [ "$state" = 's "uncalibrated"' ] || fail "$s: State is $state, expected uncalibrated (fresh state dir)"
    [ "$(sprop "$s" Bias)" = "ad 3 0 0 0" ] || fail "$s: Bias is $(sprop "$s" Bias)"
    [ "$(sprop "$s" Correction)" = "ad 9 1 0 0 0 1 0 0 0 1" ] || fail "$s: Correction is $(sprop "$s" Correction)"
    [ "$(sprop "$s" Verdict)" = 's ""' ] || fail "$s: Verdict is $(sprop "$s" Verdict)"
done
log "12 sensors uncalibrated with identity calibrations"

want=$(awk '/norm_uT/ {print $3}' "$CONF/magcald.conf")
if [ -n "$want" ]; then
    got=$(mprop FieldNorm | awk '{print $2}')
    awk -v a="$got" -v b="$want" 'BEGIN { exit !(a - b < 1e-6 && b - a < 1e-6) }' || fail "FieldNorm $got, configured $want"
    log "FieldNorm $got uT as configured"
fi
[ "$(mprop CalibrationState)" = 's "idle"' ] || fail "CalibrationState is $(mprop CalibrationState)"

raw_finite() { local v; v=$(sprop s00 RawField) && ! grep -q nan <<<"$v"; }
wait_for 15 "s00 RawField finite" raw_finite
raw=$(sprop s00 RawField)
norm=$(awk '{print sqrt($2*$2 + $3*$3 + $4*$4)}' <<<"$raw")
awk -v n="$norm" 'BEGIN { exit !(n > 10 && n < 200) }' || fail "s00 RawField $raw has an implausible norm $norm uT"
log "s00 RawField $raw (|raw| = $norm uT)"

# --- errors (busctl prints the D-Bus error's message; the name is checked through dbus-send)
expect_error() {   # expect_error ERRNAME DBUS-SEND-ARGS...
    local want=$1
    shift
    local out
    out=$(dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME "$@" 2>&1) && fail "expected $want from $*, got success"
    grep -q "$want" <<<"$out" || fail "expected $want from $*, got: $out"
}
expect_error org.magcald.Error.UnknownSensor $MPATH $MIFACE.StartCalibration array:string:nosuch
expect_error org.magcald.Error.InvalidArgument $MPATH $MIFACE.StartCalibration array:string:s00,s00
expect_error org.magcald.Error.InvalidArgument $MPATH $MIFACE.SetAttitude double:nan double:0 double:1
expect_error org.magcald.Error.InvalidArgument $MPATH $MIFACE.SetAttitude double:inf double:0 double:1
expect_error org.magcald.Error.NotRunning $MPATH $MIFACE.CancelCalibration
expect_error org.magcald.Error.NotRunning $MPATH $MIFACE.ReleaseStream
expect_error org.magcald.Error.InvalidArgument $MPATH/sensors/s00 $SIFACE.Rollback uint32:0
expect_error org.freedesktop.DBus.Error.InvalidArgs $MPATH $MIFACE.SetAttitude double:1 double:0
expect_error "InvalidArgument: SetCourseReference: track_deg, speed_mps and sigma_deg must be finite (got nan, 10, 1)" \
    $MPATH $MIFACE.SetCourseReference double:nan double:10 double:1
expect_error "InvalidArgument: SetCourseReference: speed_mps must be 0 or more (got -1)" \
    $MPATH $MIFACE.SetCourseReference double:90 double:-1 double:1
expect_error "InvalidArgument: SetCourseReference: sigma_deg must be above 0 and at most 180 degrees (got 180.5)" \
    $MPATH $MIFACE.SetCourseReference double:90 double:10 double:180.5
[ "$(mprop CourseReference)" = "(dddt) nan nan nan 0" ] || fail "a refused SetCourseReference was recorded: $(mprop CourseReference)"
mcall SetCourseReference ddd 720.25 0 180 || fail "SetCourseReference(720.25, 0, 180) refused"
read -r _ track speed sigma t <<<"$(mprop CourseReference)"
[ "$track $speed $sigma" = "0.25 0 180" ] && [ "$t" -gt 0 ] || fail "CourseReference after (720.25, 0, 180): $(mprop CourseReference)"
log "error names: UnknownSensor, InvalidArgument (dup, NaN, inf, n=0; SetCourseReference NaN, speed -1, sigma 180.5), NotRunning, InvalidArgs (wrong arity); SetCourseReference(720.25, 0, 180) -> (0.25, 0, 180)"

# --- a stream claim dies with its client: busctl claims and exits at once
mcall ClaimStream
released() { [ "$(mprop StreamClients)" = "u 0" ]; }
wait_for 5 "StreamClients back to 0 after the claiming client left" released
log "stream claim released when its client left the bus"
stop_magcald
log "PASS"
