#!/bin/bash
# Mode level through the real daemon: an emulated vehicle (tests/data/emulation/vehicle-level.toml, four
# HMC5843 with hard and soft iron) that only yaws, two turns at 30 °/s (24 s), then stands still at twelve
# headings (0, 45, ..., 315°, then 22.5, 112.5, 202.5, 292.5°, 5 s each). `magcalctl calibrate --level
# --accept` calibrates all four during the turns; the level scenarios check the first eight headings.
# Scenario (first argument):
#   level        the platform is level.
#   roll_given   a fixed 3° roll, given to the daemon with SetAttitude before the calibration.
#   roll_assumed the same roll, no SetAttitude: the result must say it assumed level (level_assumed) or
#                tilt_unknown, and its headings may be wrong by no more than the tilt predicts.
#   heading      no turn is used: mode heading (`magcalctl calibrate --heading 0 --heading 90 --heading 180
#                --heading 270 --heading 315`, Enter pressed 2.5 s into each of those five still periods, each
#                heading given as the true heading, the emulated yaw), accepted after the fifth; the headings
#                are then checked at the four still periods that follow (22.5, 112.5, 202.5, 292.5°), which
#                the fit never saw. It turns for 4 s only: the turn is none of its input.
# Known answers, per sensor, from its heading (Samples stream, as Sensor1.Heading) in the middle of every
# still period against the emulated yaw minus the model's declination: median error ≤ 0.5° after the calibration, while the raw
# field (RawField through the mounting, tilt-compensated with the true roll) is off by more than 10°.
# Also: CalibrationMode "level", Determined holds bx by bz a_xx a_xy a_yy, Deviation/DeviationBefore hold
# an entry every 15° of the heading circle (22-24: the sweep ends once no gap exceeds 30°),
# DeviationCoefficients 5 values, DeviationBefore's largest |entry| > 10°, the after-card's ≤ 0.5°.
# Mode heading: CalibrationMode "heading", Determined holds bx by; the deviation cards have one entry per
# held heading (5: against the given headings, so the after-card is a real measurement) and Smith's A-E
# (five headings are the least that fix five coefficients), before > 10°, after ≤ 0.5° (a hold averages
# 64 samples: σ/√64 ≈ 0.05 µT on a 20 µT horizontal field, 0.14°).
source "$(dirname "$0")/daemon_harness.sh"
: "${TRUTH_CHECK:?}" "${MAGCALCTL:?}"
SCENARIO=${1:-level}
case "$SCENARIO" in
    level) ROLL=0 ;;
    roll_given | roll_assumed) ROLL=3 ;;
    heading) ROLL=0 ;;
    *) fail "unknown scenario $SCENARIO" ;;
esac
HEADINGS=(0 45 90 135 180 225 270 315 22.5 112.5 202.5 292.5)
STILL_FROM=24    # s of platform time: the still periods begin (the turn's length, TURN_S in vehicle-level.toml)
[ "$SCENARIO" = heading ] && STILL_FROM=4   # mode heading uses no turn: a third of one
STILL_EACH=5     # s (vehicle-level.toml)

# The scenario's emulation: the template with its roll and turn.
sed -e "s/ROLL_DEG/$ROLL/" -e "s/TURN_S/$STILL_FROM/" "$SOURCE_DIR/tests/data/emulation/vehicle-level.toml" >"$WORK/vehicle.toml"
EMULATION="$WORK/vehicle.toml"

start_bus
write_config
rm -f "$CONF"/sensors.d/*.conf
for k in 0 1 2 3; do
    cat >"$CONF/sensors.d/v0$k.conf" <<CONF
name = "v0$k"
device = "/dev/i2c-1"
mux = { address = 0x70, channel = $k }
chip = "hmc5843"
address = 0x1e
gain = 1
rate_hz = 50
mounting_rpy_deg = [0, 0, $((k * 90))]
always_on = true
CONF
done

T0=$(date +%s.%N)   # the emulated world starts (t = 0) when magcald first opens the bus, just after this
start_magcald
platform_t() { echo "$(date +%s.%N) - $T0" | bc -l; }

GRAVITY="0 0.052335956 0.998629535"   # platform frame, down: (0, sin 3°, cos 3°)
if [ "$SCENARIO" = roll_given ]; then
    mcall SetAttitude ddd $GRAVITY || fail "SetAttitude refused"
    log "SetAttitude $GRAVITY"
fi

# wait_still I AT: sleeps until AT s into the I-th still period (fails when already past AT + 1 s).
wait_still() {
    local from=$((STILL_FROM + $1 * STILL_EACH)) now wait_s
    now=$(platform_t)
    wait_s=$(echo "$from + $2 - $now" | bc -l)
    if [ "$(echo "$wait_s > 0" | bc)" = 1 ]; then sleep "$wait_s"; fi
    now=$(platform_t)
    [ "$(echo "$now < $from + $2 + 1" | bc)" = 1 ] || fail "too late for the still period at ${HEADINGS[$1]}° (platform time $now s)"
}

rc=0
start_s=$SECONDS
MODE=level
CHECK=(0 1 2 3 4 5 6 7)   # the still periods whose headings are checked
if [ "$SCENARIO" = heading ]; then
    MODE=heading
    HOLD=(0 2 4 6 7)      # still periods held for the calibration: 0, 90, 180, 270, 315°
    CHECK=(8 9 10 11)
    # One Enter per hold, 2.5 s into its still period: the collector averages the last 64 samples (1.28 s),
    # and platform_t runs ahead of the emulated world by magcald's start (T0 is taken before it), which
    # at 1.5 s (the old offset) could pull the previous heading into a hold on a loaded machine.
    for i in "${HOLD[@]}"; do wait_still "$i" 2.5; echo; done |
        "$MAGCALCTL" --bus "$BUS_ADDR" calibrate --heading 0 --heading 90 --heading 180 --heading 270 --heading 315 --json --timeout 150 \
            >"$WORK/calibrate.json" 2>"$WORK/calibrate.err" || rc=$?
    log "magcalctl calibrate --heading: exit $rc after $((SECONDS - start_s)) s (platform time $(platform_t | cut -c1-5) s)"
    [ $rc -eq 0 ] || fail "magcalctl calibrate --heading exited $rc: $(cat "$WORK/calibrate.err") $(head -c 3000 "$WORK/calibrate.json")"
    grep -q '"outcome": "accepted"' "$WORK/calibrate.json" || fail "not accepted: $(grep outcome "$WORK/calibrate.json")"
else
    "$MAGCALCTL" --bus "$BUS_ADDR" calibrate --level --accept --json --timeout 75 >"$WORK/calibrate.json" 2>"$WORK/calibrate.err" || rc=$?
    log "magcalctl calibrate --level: exit $rc after $((SECONDS - start_s)) s (platform time $(platform_t | cut -c1-5) s)"
    [ $rc -eq 0 ] || fail "magcalctl calibrate --level --accept exited $rc: $(cat "$WORK/calibrate.err") $(head -c 3000 "$WORK/calibrate.json")"
    grep -q '"outcome": "accepted 4 of 4 sensor(s)"' "$WORK/calibrate.json" || fail "not all 4 accepted: $(grep outcome "$WORK/calibrate.json")"
fi
# Headings held still: `magcalctl watch` (the Samples stream: each sensor's Heading and raw field) at
# 20 Hz for 3 s in the middle of each still period (from 1 s to 4 s of its 5); one sample's heading
# scatters by σ/H ≈ 1.4°, the median of ~60 by ≈ 0.2°.
for i in "${CHECK[@]}"; do
    wait_still "$i" 1
    "$MAGCALCTL" --bus "$BUS_ADDR" watch --rate 20 --seconds 3 --json >"$WORK/watch-${HEADINGS[$i]}.json" ||
        fail "magcalctl watch failed at ${HEADINGS[$i]}°"
done
log "headings read up to platform time $(platform_t | cut -c1-5) s"

# The calibration's result, read after the headings: the first checked still period begins 2.5 s after
# mode heading's last hold, too soon on a loaded machine for the ~40 busctl calls below (nothing calibrates
# in between, so the properties are the same).
WANT_DET="bx by bz a_xx a_xy a_yy"
[ "$MODE" = heading ] && WANT_DET="bx by"

for s in v00 v01 v02 v03; do
    [ "$(sprop $s CalibrationMode)" = "s \"$MODE\"" ] || fail "$s: CalibrationMode $(sprop $s CalibrationMode)"
    det=$(sprop $s Determined)
    for p in $WANT_DET; do grep -q "\"$p\"" <<<"$det" || fail "$s: Determined lacks $p: $det"; done
    reasons=$(sprop $s Reasons)
    log "$s: verdict $(sprop $s Verdict), reasons $reasons"
    if [ "$SCENARIO" = roll_assumed ]; then
        grep -Eq '"(level_assumed|tilt_unknown)"' <<<"$reasons" || fail "$s: no level_assumed/tilt_unknown without SetAttitude: $reasons"
    elif [ "$SCENARIO" = roll_given ]; then
        grep -q '"level_assumed"' <<<"$reasons" && fail "$s: level_assumed although SetAttitude gave the tilt: $reasons"
    fi
    sprop_json $s Deviation >"$WORK/$s.dev.json"
    sprop_json $s DeviationBefore >"$WORK/$s.devb.json"
    sprop_json $s DeviationCoefficients >"$WORK/$s.coef.json"
done
DECL=$(mprop Declination | awk '{print $2}')

CHECKED=$(for i in "${CHECK[@]}"; do echo "${HEADINGS[$i]}"; done | paste -sd,)
python3 - "$WORK" "$DECL" "$ROLL" "$MODE" "$CHECKED" <<'PY' || fail "heading or deviation check failed (above)"
import json, math, statistics, sys
work, decl, roll = sys.argv[1], float(sys.argv[2]), math.radians(float(sys.argv[3]))
mode, checked = sys.argv[4], sys.argv[5].split(",")
mount = {"v00": 0, "v01": 90, "v02": 180, "v03": 270}
def wrap(a): return (a + 180.0) % 360.0 - 180.0
err, raw = {s: {} for s in mount}, {s: {} for s in mount}
for name in checked:
    psi = float(name)
    want = psi - decl
    for line in open(f"{work}/watch-{name}.json"):
        for e in json.loads(line)["sensors"]:
            s = e["name"]
            if e["heading_deg"] is None or None in e["raw_uT"]: continue
            err[s].setdefault(psi, []).append(wrap(e["heading_deg"] - want))
            rx, ry, rz = e["raw_uT"]
            a = math.radians(mount[s])
            px = math.cos(a) * rx - math.sin(a) * ry            # platform = Rz(a)·sensor
            py = math.sin(a) * rx + math.cos(a) * ry
            ly = math.cos(roll) * py - math.sin(roll) * rz      # level = Rx(roll)·platform
            raw[s].setdefault(psi, []).append(wrap(math.degrees(math.atan2(-ly, px)) - want))
ok = True
for s in sorted(mount):
    e = [abs(statistics.median(v)) for v in err[s].values()]
    r = [abs(statistics.median(v)) for v in raw[s].values()]
    dev = json.load(open(f"{work}/{s}.dev.json"))["data"]
    devb = json.load(open(f"{work}/{s}.devb.json"))["data"]
    coef = json.load(open(f"{work}/{s}.coef.json"))["data"]
    max_after = max(abs(d[1]) for d in dev) if dev else float("nan")
    max_before = max(abs(d[1]) for d in devb) if devb else float("nan")
    print(f"{s}: heading error at {len(e)} headings median {statistics.median(e):.3f}° (max {max(e):.3f}°), raw median "
          f"{statistics.median(r):.2f}° (max {max(r):.2f}°); deviation card before max {max_before:.2f}°, after max "
          f"{max_after:.3f}° ({len(dev)} entries), A-E {[round(c, 3) for c in coef]}")
    if len(e) != len(checked) or not statistics.median(e) <= 0.5: ok = False; print(f"  FAIL {s}: median heading error above 0.5°")
    if not statistics.median(r) > 10: ok = False; print(f"  FAIL {s}: raw median error not above 10°")
    if mode == "heading":
        # One entry per held heading (0, 90, 180, 270, 315°), against the headings given.
        if not (len(dev) == 5 and len(devb) == 5): ok = False; print(f"  FAIL {s}: mode heading's deviation cards need 5 entries")
    # The sweep ends once the circle has no gap over 30°: at most two 15° bins may still be empty.
    elif not (22 <= len(dev) <= 24 and len(devb) == len(dev)): ok = False; print(f"  FAIL {s}: the deviation cards need 22-24 entries")
    if any(d[0] % 15 != 0 for d in dev + devb): ok = False; print(f"  FAIL {s}: deviation entries off the 15° grid")
    if len(coef) != 5: ok = False; print(f"  FAIL {s}: DeviationCoefficients needs A-E")
    if not max_before > 10: ok = False; print(f"  FAIL {s}: deviation before max not above 10°")
    if not max_after <= 0.5: ok = False; print(f"  FAIL {s}: deviation after max above 0.5°")
sys.exit(0 if ok else 1)
PY
stop_magcald
log "PASS ($SCENARIO)"
