#!/bin/bash
# magcald-bridge sends no heading that is not valid, through the real bridge and the real magcald on the
# still emulated platform (bridge_harness.sh), read by plain socket clients (bridge_client.py):
#   - before any calibration (magcald's Heading NaN): no NMEA sentence in 2 s, and Signal K deltas carry
#     only notifications.navigation.headingMagnetic with state "alarm", method ["visual", "sound"], no
#     headingMagnetic; the log says "no heading sent: heading unknown" once per protocol
#   - identity imported without σ̂ (0 = unknown): Heading known, HeadingAccuracy NaN, still no NMEA sentence
#   - once calibrated (identity imported, σ̂ = 0.05 µT): HeadingAccuracy is the sample noise's
#     σ̂/(H·√K) rad (K = 2 sensors, H = the world's horizontal field) within 5 %; HDG/HDT at 10 Hz again,
#     Signal K headingMagnetic again, the alarm cleared by one "normal" notification; "heading valid
#     again" logged
#   - calibrations reset again: withheld again, logged a second time (once per withheld run)
#   - max_accuracy_deg 0.01, below magcald's HeadingAccuracy (a second run, calibrations with σ̂ = 2 µT):
#     a calibrated, steady heading is withheld all the same, the log and the alarm name HeadingAccuracy
#     and the limit
source "$(dirname "$0")/bridge_harness.sh"
CLIENT="$SOURCE_DIR/tests/integration/bridge_client.py"
j() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {"d": d}))' "$@"; }

start_bus
write_bridge_world
start_magcald   # no calibration imported: every sensor uncalibrated, Heading NaN
TCP=$(free_port tcp)
SKT=$(free_port tcp)
write_bridge_conf() {
    cat >"$BRIDGE_CONF" <<EOT
[dbus]
bus = "$BUS_ADDR"
[nmea]
$1
[nmea.tcp]
listen = "127.0.0.1:$TCP"
[signalk]
$1
[signalk.tcp]
listen = "127.0.0.1:$SKT"
EOT
}
write_bridge_conf ""
start_bridge

# Uncalibrated: nothing but the alarm.
python3 "$CLIENT" nmea-tcp "$TCP" 2 >"$WORK/n0.json" &
C1=$!
python3 "$CLIENT" signalk-tcp "$SKT" 2 >"$WORK/k0.json" &
C2=$!
EXTRA_PIDS+=("$C1" "$C2")
wait "$C1" "$C2" || fail "a client failed"
log "uncalibrated (Heading $(mprop Heading)): nmea $(cat "$WORK/n0.json")"
log "uncalibrated: signalk $(cat "$WORK/k0.json")"
[ "$(j "$WORK/n0.json" 'sum(d["count"].values())')" = 0 ] || fail "NMEA sentences sent before any calibration"
python3 - "$WORK/k0.json" <<'EOP' || fail "Signal K before any calibration: $(cat "$WORK/k0.json")"
import json, sys
k = json.load(open(sys.argv[1]))
notes = k["notifications"]
ok = (k["bad_count"] == 0 and not k["counts"] and len(k["notification_states"]) >= 10 and
      set(k["notification_states"]) == {"alarm"} and
      all(n["path"] == "notifications.navigation.headingMagnetic" and n["method"] == ["visual", "sound"] and
          "heading unknown" in n["message"] for n in notes))
print("%d alarms (%s), headings %s: %s" % (len(k["notification_states"]), notes[:1], k["counts"], "ok" if ok else "FAIL"))
sys.exit(0 if ok else 1)
EOP
[ "$(grep -c 'nmea: no heading sent: heading unknown' "$BRIDGE_LOG")" = 1 ] || fail "nmea's withheld heading not logged exactly once: $(grep 'no heading' "$BRIDGE_LOG")"
[ "$(grep -c 'signalk: no heading sent: heading unknown' "$BRIDGE_LOG")" = 1 ] || fail "signalk's withheld heading not logged exactly once"
log "before a calibration: no NMEA sentence, Signal K alarms only, logged once per protocol"

# Calibrated without σ̂: the heading is known, its accuracy is not; nothing vouches for it, nothing is sent.
import_identity 0
wait_heading 10
acc=$(mprop HeadingAccuracy | awk '{print $2}')
[ "$acc" = nan ] || [ "$acc" = -nan ] || fail "HeadingAccuracy $acc with σ̂ unknown (0): expected NaN"
python3 "$CLIENT" nmea-tcp "$TCP" 1.5 >"$WORK/nu.json"
[ "$(j "$WORK/nu.json" 'sum(d["count"].values())')" = 0 ] || fail "NMEA sentences sent with HeadingAccuracy unknown: $(cat "$WORK/nu.json")"
log "imported without σ̂: Heading $(mprop Heading), HeadingAccuracy $acc: no NMEA sentence"

# Calibrated: headings flow, the alarm is cleared once.
python3 "$CLIENT" signalk-tcp "$SKT" 5 >"$WORK/k1.json" &
C3=$!
EXTRA_PIDS+=("$C3")
sleep 2   # the client connected and reading alarms (Python's start takes a while on a busy machine)
import_identity
wait_heading 10
python3 "$CLIENT" nmea-tcp "$TCP" 2 >"$WORK/n1.json"
wait "$C3" || fail "signalk client failed"
acc=$(mprop HeadingAccuracy | awk '{print $2}')
log "calibrated (Heading $(mprop Heading), HeadingAccuracy $acc): nmea $(j "$WORK/n1.json" 'd["count"]')"
# Known answer: identity calibrations, no covariance (an import), level: the noise term alone,
# σ̂/(H√K) rad, equal weights.
python3 - "$EMULATION" "$acc" "$(sensor_names | wc -w)" <<'EOP' || fail "HeadingAccuracy $acc is not the sample noise's σ̂/(H√K)"
import math, sys, tomllib
n, e, _ = tomllib.load(open(sys.argv[1], "rb"))["platform"]["field_ned_uT"]
acc, k = float(sys.argv[2]), int(sys.argv[3])
want = math.degrees(0.05 / math.hypot(n, e) / math.sqrt(k))
print("HeadingAccuracy %.4f deg, expected 0.05/(%.2f*sqrt(%d)) rad = %.4f deg" % (acc, math.hypot(n, e), k, want))
sys.exit(0 if abs(acc / want - 1) < 0.05 else 1)
EOP
log "calibrated: signalk $(cat "$WORK/k1.json")"
[ "$(j "$WORK/n1.json" 'd["count"].get("HDT", 0)')" -ge 15 ] || fail "no HDT at 10 Hz once calibrated: $(cat "$WORK/n1.json")"
python3 - "$WORK/k1.json" <<'EOP' || fail "Signal K once calibrated: $(cat "$WORK/k1.json")"
import json, sys
k = json.load(open(sys.argv[1]))
st = k["notification_states"]
n = k["counts"].get("magcald navigation.headingMagnetic", 0)
# alarms while uncalibrated, then exactly one "normal", then headings only
ok = k["bad_count"] == 0 and n >= 10 and st.count("normal") == 1 and st[-1] == "normal"
print("headingMagnetic %d deltas, notification states %s...%s: %s" % (n, st[:2], st[-2:], "ok" if ok else "FAIL"))
sys.exit(0 if ok else 1)
EOP
grep -q 'nmea: heading valid again' "$BRIDGE_LOG" || fail "the end of the withheld run is not logged"
log "once calibrated: NMEA and Signal K headings, the alarm cleared by one normal notification"

# Invalid again: logged once more.
for s in $(sensor_names); do "${BUSCTL[@]}" call $NAME $MPATH/sensors/$s $SIFACE ResetCalibration || fail "ResetCalibration $s"; done
sleep 1.5   # as bridge.stream: whatever was sent before the reset is out before the client reads
python3 "$CLIENT" nmea-tcp "$TCP" 1.5 >"$WORK/n2.json"
[ "$(j "$WORK/n2.json" 'sum(d["count"].values())')" = 0 ] || fail "NMEA sentences after the calibrations were reset: $(cat "$WORK/n2.json")"
[ "$(grep -c 'nmea: no heading sent: heading unknown' "$BRIDGE_LOG")" = 2 ] || fail "the second withheld run is not logged once: $(grep 'no heading' "$BRIDGE_LOG")"
stop_bridge
log "reset: withheld again, logged a second time"

# Calibrated but less accurate than max_accuracy_deg: withheld all the same. The identity again, with
# σ̂ = 2 µT (not poor: under 5 % of Hm), so HeadingAccuracy is surely above the limit of 0.01°.
for s in $(sensor_names); do
    mcall ImportCalibration sadadddsb "$s" 3 0 0 0 9 1 0 0 0 1 0 0 0 1 0 2 noisy true >/dev/null || fail "ImportCalibration $s failed"
done
write_bridge_conf "max_accuracy_deg = 0.01"
start_bridge
wait_heading 10
acc=$(mprop HeadingAccuracy | awk '{print $2}')
python3 -c 'import sys; sys.exit(0 if float(sys.argv[1]) > 0.01 else 1)' "$acc" || fail "HeadingAccuracy $acc is not above 0.01: the test needs another limit"
python3 "$CLIENT" nmea-tcp "$TCP" 2 >"$WORK/n3.json" &
C4=$!
python3 "$CLIENT" signalk-tcp "$SKT" 2 >"$WORK/k3.json" &
C5=$!
EXTRA_PIDS+=("$C4" "$C5")
wait "$C4" "$C5" || fail "a client failed"
log "max_accuracy_deg 0.01, HeadingAccuracy $acc: nmea $(j "$WORK/n3.json" 'd["count"]'), signalk $(j "$WORK/k3.json" 'd["counts"]') $(j "$WORK/k3.json" 'd["notifications"][-1:]')"
[ "$(j "$WORK/n3.json" 'sum(d["count"].values())')" = 0 ] || fail "NMEA sentences sent with HeadingAccuracy $acc above max_accuracy_deg 0.01"
[ "$(j "$WORK/k3.json" 'len(d["counts"]) == 0 and d["notification_states"].count("alarm") >= 10 and "above max_accuracy_deg 0.01" in d["notifications"][-1]["message"]')" = True ] ||
    fail "Signal K with HeadingAccuracy above the limit: $(cat "$WORK/k3.json")"
# One line for this run's withholding (its first reason: the heading may still be unknown at the claim).
[ "$(grep -c 'nmea: no heading sent' "$BRIDGE_LOG")" = 3 ] || fail "the third withheld run is not logged once: $(grep 'no heading' "$BRIDGE_LOG")"
stop_bridge
log "HeadingAccuracy $acc above max_accuracy_deg 0.01: no NMEA sentence, Signal K alarm naming the limit"
log "PASS"
