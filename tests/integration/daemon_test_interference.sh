#!/bin/bash
# Interference from current through the real daemon: two undistorted HMC5843s of the paper platform (still,
# level, yaw 100°, noise 0.05 µT), identity calibrations imported, the emulation's [platform.load] file
# with interference_uT_per_A = [0.6, 0, 0] on s00 and [0, 0, -0.6] on s01 (0.6 µT/A, so 12 µT at 20 A).
# The test writes each current to the load file and calls Manager1.SetLoad with the same value. Known answers:
#   - before: Interference is (NaN, NaN, NaN); at 20 A the calibrated Field is 12 µT (± 0.5) from the truth
#     (the field of the world in the platform frame);
#   - mode interference through `magcalctl calibrate --interference --accept --json` (steps 20, 5, 15, 0,
#     10 A every 1.5 s) ends by itself within 20 s, each result good (interference_fitted), accepted; each
#     Interference is its k within 0.02 µT/A per axis;
#   - after: at 20 A the Field is within 0.5 µT of the truth, for both sensors, and after a restart too (stored);
#   - magcalctl export --format ardupilot writes COMPASS_MOTCT 2 and COMPASS_MOT_X = -10·0.6 = -6 (± 0.2)
#     mGauss per A for s00 (identity correction);
#   - SetLoad refuses NaN, -1 and 20000 A with InvalidArgument naming what is wrong.
source "$(dirname "$0")/daemon_harness.sh"
: "${MAGCALCTL:?}"
ctl() { "$MAGCALCTL" --bus "$BUS_ADDR" "$@"; }
LOAD="$WORK/load"
echo 0 >"$LOAD"

start_bus
use_world --platform 'trajectory = "still"' --platform 'attitude_deg = [0, 0, 100]' --platform 'seed = 7' \
    --section "$(printf '\n[platform.load]\nfile = "%s"' "$LOAD")" --sensors 2 --A identity --b zero --noise 0.05 \
    --sensor-line 's00=interference_uT_per_A = [0.6, 0, 0]' --sensor-line 's01=interference_uT_per_A = [0, 0, -0.6]'
no_stuck_detector

start_magcald
import_identity
watch_stream 120

expect_error() {   # expect_error TEXT DBUS-SEND-ARGS...: the call fails with TEXT in its reply
    local want=$1 out
    shift
    out=$(dbus-send --bus="$BUS_ADDR" --print-reply --dest=$NAME "$@" 2>&1) && fail "$* was accepted"
    grep -qF "$want" <<<"$out" || fail "$*: expected '$want', got: $out"
}
expect_error "org.magcald.Error.InvalidArgument: SetLoad: the load must be a finite number of amperes" $MPATH $MIFACE.SetLoad double:nan
expect_error "org.magcald.Error.InvalidArgument: SetLoad: the load must be 0 A or more (got -1)" $MPATH $MIFACE.SetLoad double:-1
expect_error "org.magcald.Error.InvalidArgument: SetLoad: the load is 20000 A; at most 5000 A are accepted" $MPATH $MIFACE.SetLoad double:20000
[ "$(mprop Load)" = "d 0" ] || fail "a refused SetLoad was kept: $(mprop Load)"
[ "$(sprop s00 Interference)" = "ad 3 nan nan nan" ] || fail "Interference before any interference calibration: $(sprop s00 Interference)"
log "SetLoad refuses NaN, -1, 20000 A; Interference (NaN, NaN, NaN) before"

set_load() { echo "$1" >"$LOAD"; mcall SetLoad d "$1" || fail "SetLoad $1 refused"; }
# The field error of both sensors against the truth (level, yaw 100°), as "s00 ERR s01 ERR".
field_errors() {
    local out=""
    for s in s00 s01; do
        out+="$s $(sprop "$s" Field | awk '{print $2, $3, $4}') "   # (ddd) X Y Z
    done
    python3 - "$EMULATION" $out <<'EOP'
import math, sys, tomllib
n, e, d = tomllib.load(open(sys.argv[1], "rb"))["platform"]["field_ned_uT"]
y = math.radians(100)
f = (math.cos(y) * n + math.sin(y) * e, -math.sin(y) * n + math.cos(y) * e, d)
a = sys.argv[2:]
for i in range(0, len(a), 4):
    v = [float(x) for x in a[i + 1:i + 4]]
    print(a[i], "%.3f" % math.sqrt(sum((p - q) ** 2 for p, q in zip(v, f))), end=" ")
print()
EOP
}
fresh_field() { ! sprop s00 Field | grep -q nan; }
within() { awk -v v="$1" -v lo="$2" -v hi="$3" 'BEGIN { exit !(v >= lo && v <= hi) }'; }

wait_for 8 "a fresh Field of s00" fresh_field
set_load 20
sleep 0.8
read -r _ e0 _ e1 <<<"$(field_errors)"
log "at 20 A without an interference calibration: s00 $e0 µT, s01 $e1 µT from the truth"
within "$e0" 11.5 12.5 && within "$e1" 11.5 12.5 || fail "the field at 20 A before the calibration is off by $e0 / $e1 µT, not 12"
set_load 0

# The mode through magcalctl (StartCalibrationWithOptions {"mode": "interference"}, then --accept), the
# load stepped beside it; magcalctl prints the pending verdicts and the accepted terms as JSON.
ctl calibrate --interference --accept --json </dev/null >"$WORK/calibrate.json" 2>"$WORK/calibrate.err" &
CTL=$!
wait_for 5 "the interference calibration to collect" bash -c "busctl --address='$BUS_ADDR' get-property $NAME $MPATH $MIFACE CalibrationState | grep -q collecting"
T0=$SECONDS
state=collecting
for load in 20 5 15 0 10 20 5 15 0 10 20 5 15; do
    set_load "$load"
    sleep 1.5
    state=$(mprop CalibrationState | awk '{print $2}' | tr -d '"')
    [ "$state" = collecting ] || break
done
wait "$CTL" || fail "magcalctl calibrate --interference failed: $(cat "$WORK/calibrate.err") $(cat "$WORK/calibrate.json")"
log "mode interference ended after $((SECONDS - T0)) s, CalibrationState $(mprop CalibrationState)"
python3 - "$WORK/calibrate.json" <<'EOP' || fail "magcalctl calibrate --interference --json: $(cat "$WORK/calibrate.json")"
import json, sys
r = json.load(open(sys.argv[1]))
print("magcalctl:", r["state"], r["outcome"], [(s["name"], s["verdict"], s["reasons"], s["interference_uT_per_A"]) for s in r["sensors"]])
assert r["state"] == "accepted" and r["mode"] == "interference", r
assert all(s["verdict"] == "good" and "interference_fitted" in s["reasons"] for s in r["sensors"]), r
EOP
check_k() {   # check_k SENSOR KX KY KZ
    local got
    got=$(sprop "$1" Interference | awk '{print $3, $4, $5}')
    python3 -c "import sys; g = [float(x) for x in '$got'.split()]; w = [$2, $3, $4]; sys.exit(0 if max(abs(a - b) for a, b in zip(g, w)) <= 0.02 else 1)" ||
        fail "$1 Interference is ($got), not ($2, $3, $4) within 0.02"
    log "$1 Interference ($got) µT/A"
}
check_k s00 0.6 0 0
check_k s01 0 0 -0.6

set_load 20
sleep 0.8
read -r _ e0 _ e1 <<<"$(field_errors)"
log "at 20 A with the interference calibration: s00 $e0 µT, s01 $e1 µT from the truth"
within "$e0" 0 0.5 && within "$e1" 0 0.5 || fail "the field at 20 A after the calibration is off by $e0 / $e1 µT (at most 0.5)"

ctl export --format ardupilot >"$WORK/ardupilot.param" || fail "export --format ardupilot failed"
grep -q '^COMPASS_MOTCT 2$' "$WORK/ardupilot.param" || fail "no COMPASS_MOTCT 2 in: $(cat "$WORK/ardupilot.param")"
mot=$(awk '$1 == "COMPASS_MOT_X" {print $2}' "$WORK/ardupilot.param")
within "${mot:-nan}" -6.2 -5.8 || fail "COMPASS_MOT_X is '$mot', not -6 (± 0.2): $(cat "$WORK/ardupilot.param")"
log "export ardupilot: COMPASS_MOTCT 2, COMPASS_MOT_X $mot"

# Stored with the calibration: after a restart the term is in force again (the load is 0 until told).
kill "$WATCH" 2>/dev/null || true
wait "$WATCH" 2>/dev/null || true
stop_magcald
start_magcald
watch_stream 60
check_k s00 0.6 0 0
set_load 20
wait_for 8 "a fresh Field of s00" fresh_field
sleep 0.8
read -r _ e0 _ e1 <<<"$(field_errors)"
log "after a restart, at 20 A: s00 $e0 µT, s01 $e1 µT from the truth"
within "$e0" 0 0.5 && within "$e1" 0 0.5 || fail "after a restart the field at 20 A is off by $e0 / $e1 µT (at most 0.5)"
kill "$WATCH" 2>/dev/null || true
wait "$WATCH" 2>/dev/null || true
log "PASS"
