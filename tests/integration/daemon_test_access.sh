#!/bin/bash
# Authorization from the caller's credentials (the private bus itself allows everything):
#   - uid 65534 (nobody) without groups gets org.freedesktop.DBus.Error.AccessDenied for every state-changing
#     method (StartCalibration, CancelCalibration, AcceptCalibration, ForceAcceptCalibration, AcceptLearned, SetAttitude,
#     SetCourseReference, SetLoad, Sensor1.ResetCalibration, Sensor1.Rollback), and can still read properties and History
#     (CourseReference among them, unchanged by the denied call)
#   - the same uid with the control group ("users", gid 100, as configured) as a supplementary group passes
#     the check (it gets the state's answer, e.g. NotRunning, or success)
#   - root may do everything
[ "$(id -u)" = 0 ] || { echo "SKIP: running a client as another uid (setpriv) needs root"; exit 77; }
source "$(dirname "$0")/daemon_harness.sh"

CONTROL_GROUP=users
gid=$(getent group "$CONTROL_GROUP" | cut -d: -f3)
[ -n "$gid" ] || fail "group $CONTROL_GROUP does not exist on this machine"
start_bus
write_config
start_magcald

as_nobody() { setpriv --reuid=65534 --regid=65534 --clear-groups "$@"; }
as_member() { setpriv --reuid=65534 --regid=65534 --groups="$gid" "$@"; }
send() { dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME "$@" 2>&1; }

denied=0
for call in "$MPATH $MIFACE.StartCalibration array:string:" \
            "$MPATH $MIFACE.CancelCalibration" \
            "$MPATH $MIFACE.AcceptCalibration array:string:" \
            "$MPATH $MIFACE.ForceAcceptCalibration array:string:" \
            "$MPATH $MIFACE.AcceptLearned array:string:" \
            "$MPATH $MIFACE.SetAttitude double:0 double:0 double:9.81" \
            "$MPATH $MIFACE.SetCourseReference double:90 double:10 double:1" \
            "$MPATH $MIFACE.SetLoad double:20" \
            "$MPATH/sensors/s00 $SIFACE.ResetCalibration" \
            "$MPATH/sensors/s00 $SIFACE.Rollback uint32:1"; do
    # shellcheck disable=SC2086
    out=$(as_nobody dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $call 2>&1) &&
        fail "nobody was allowed: $call"
    grep -q "org.freedesktop.DBus.Error.AccessDenied" <<<"$out" || fail "nobody: $call gave: $out"
    denied=$((denied + 1))
done
log "uid 65534 without the control group: $denied/10 state-changing methods denied"
[ "$(mprop Load)" = "d 0" ] || fail "a denied SetLoad was recorded: $(mprop Load)"
[ "$(mprop CalibrationState)" = 's "idle"' ] || fail "a denied StartCalibration changed the state"

# Reading stays open.
as_nobody busctl --address="$BUS_ADDR" get-property $NAME $MPATH $MIFACE FieldNorm >/dev/null || fail "nobody cannot read FieldNorm"
as_nobody busctl --address="$BUS_ADDR" get-property $NAME $MPATH/sensors/s05 $SIFACE State >/dev/null || fail "nobody cannot read State"
as_nobody busctl --address="$BUS_ADDR" call $NAME $MPATH/sensors/s05 $SIFACE History >/dev/null || fail "nobody cannot call History"
as_nobody busctl --address="$BUS_ADDR" call $NAME $MPATH $MIFACE ClaimStream >/dev/null || fail "nobody cannot claim the stream"
ref=$(as_nobody busctl --address="$BUS_ADDR" get-property $NAME $MPATH $MIFACE CourseReference) ||
    fail "nobody cannot read CourseReference"
[ "$ref" = "(dddt) nan nan nan 0" ] || fail "a denied SetCourseReference was recorded: $ref"
log "uid 65534 can read properties, History and claim the stream"

# A member of the control group passes the check.
out=$(as_member dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $MPATH $MIFACE.CancelCalibration 2>&1) || true
grep -q org.magcald.Error.NotRunning <<<"$out" || fail "group member CancelCalibration: expected NotRunning, got: $out"
as_member dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $MPATH $MIFACE.StartCalibration array:string:s00 >/dev/null ||
    fail "group member could not start a calibration"
[ "$(mprop CalibrationState)" = 's "collecting"' ] || fail "after the member's StartCalibration the state is $(mprop CalibrationState)"
out=$(as_nobody dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $MPATH $MIFACE.CancelCalibration 2>&1) || true
grep -q AccessDenied <<<"$out" || fail "nobody could cancel a running sweep: $out"
as_member dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $MPATH $MIFACE.CancelCalibration >/dev/null ||
    fail "group member could not cancel"
out=$(as_member dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $MPATH $MIFACE.AcceptLearned array:string: 2>&1) || true
grep -q org.magcald.Error.NotRunning <<<"$out" || fail "group member AcceptLearned with nothing learned: expected NotRunning, got: $out"
log "uid 65534 in group $CONTROL_GROUP (gid $gid): CancelCalibration, AcceptLearned -> NotRunning, Start + Cancel allowed"
# The bridge's case: a member (the bridge's user is in the control group) may set the course reference;
# an out-of-range one is InvalidArgument naming the argument.
as_member dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $MPATH $MIFACE.SetCourseReference double:-90 double:10 \
    double:1.5 >/dev/null || fail "group member could not SetCourseReference"
read -r _ track speed sigma t <<<"$(mprop CourseReference)"
[ "$track $speed $sigma" = "270 10 1.5" ] && [ "$t" != 0 ] || fail "CourseReference after the member's call: $track $speed $sigma $t"
out=$(as_member dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $MPATH $MIFACE.SetCourseReference double:90 double:10 \
    double:0 2>&1) && fail "sigma 0 was accepted"
grep -q "org.magcald.Error.InvalidArgument: SetCourseReference: sigma_deg must be above 0 and at most 180 degrees (got 0)" <<<"$out" ||
    fail "sigma 0: $out"
log "group member: SetCourseReference(-90, 10, 1.5) -> CourseReference ($track, $speed, $sigma, $t); sigma 0 InvalidArgument"

as_member dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME $MPATH $MIFACE.SetLoad double:12.5 >/dev/null ||
    fail "group member could not SetLoad"
[ "$(mprop Load)" = "d 12.5" ] || fail "Load after the member's SetLoad(12.5): $(mprop Load)"
log "group member: SetLoad(12.5) -> Load 12.5"

# Root may.
mcall SetAttitude ddd 0 0 9.81 || fail "root SetAttitude failed"
mcall SetAttitude ddd 0 0 0 || fail "root could not clear the attitude"
grep -q "denied to" "$LOG" || fail "denials are not logged"
stop_magcald
log "PASS"
