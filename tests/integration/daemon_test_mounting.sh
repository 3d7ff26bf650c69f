#!/bin/bash
# A wrong mounting named, not only warned, through the real magcald on emulated hardware: the four sensors
# of daemon.qmc's platform (tests/data/emulation/qmc-mixed.toml: h00 at yaw 0°, h01 at 90°, h02 at 180°,
# the QMC5883L q03 at 270°, sweeping at 120 °/s), with h01's config saying yaw 0° (it is physically 90°
# about z from what its file says). Known answers, after `magcalctl calibrate --accept --json`:
#   - h01's Sensor1.MountingSuspect is Rz(90°), row-major [0, -1, 0, 1, 0, 0, 0, 0, 1] (1e-9); h00, h02
#     and q03 have an empty one (and every sensor has an empty one before the sweep)
#   - calibrate's JSON gives h01 "mounting_line": "mounting = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]" and its
#     explanations end with that line; the others' mounting_line is null
#   - `magcalctl status` prints the same line under the table, `status --json` the same mounting_line
#   - the printed line is right: pasted into h01's file in place of mounting_rpy_deg, a SIGHUP reload
#     makes h01's MountingSuspect empty (the daemon reads it as the mounting it had named)
#   - dbus-monitor (not our code) sees h01's PropertiesChanged carry MountingSuspect exactly twice (named,
#     gone), and none of h00's
export EMULATION="$SOURCE_DIR/tests/data/emulation/qmc-mixed.toml"
source "$(dirname "$0")/daemon_harness.sh"
: "${MAGCALCTL:?}"
ctl() { "$MAGCALCTL" --bus "$BUS_ADDR" "$@"; }
LINE='mounting = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]'

start_bus
write_config
rm -f "$CONF"/sensors.d/*.conf
sensor_conf() {   # NAME CHANNEL CHIP-LINES YAW
    cat >"$CONF/sensors.d/$1.conf" <<EOC
device = "/dev/i2c-1"
mux = { address = 0x70, channel = $2 }
$3
rate_hz = 50
mounting_rpy_deg = [0, 0, $4]
EOC
}
sensor_conf h00 0 $'chip = "hmc5843"\ngain = 1' 0
sensor_conf h01 1 $'chip = "hmc5843"\ngain = 1' 0     # truly 90: the wrong line under test
sensor_conf h02 2 $'chip = "hmc5843"\ngain = 1' 180
sensor_conf q03 3 $'chip = "qmc5883l"\nrange_gauss = 2\noversampling = 512' 270
start_magcald
MONITORS=()
suspect() { "${BUSCTL[@]}" --json=short get-property "$NAME" "$MPATH/sensors/$1" "$SIFACE" MountingSuspect; }
for s in h00 h01 h02 q03; do
    [ "$(suspect $s)" = '{"type":"ad","data":[]}' ] || fail "$s: MountingSuspect $(suspect $s) before any sweep"
done

for s in h00 h01; do
    dbus-monitor --address "$BUS_ADDR" "type='signal',interface='org.freedesktop.DBus.Properties',member='PropertiesChanged',path='$MPATH/sensors/$s'" \
        >"$WORK/props-$s.txt" 2>&1 &
    MONITORS+=($!)
done
sleep 0.5
rc=0
ctl calibrate --accept --json --timeout 110 >"$WORK/calibrate.json" 2>"$WORK/calibrate.err" || rc=$?
[ $rc -eq 0 ] || fail "magcalctl calibrate --accept exited $rc: $(cat "$WORK/calibrate.err") $(cat "$WORK/calibrate.json")"
log "magcalctl calibrate: $(grep -E '"(outcome|elapsed_s)"' "$WORK/calibrate.json" | tr -d '\n')"
for s in h00 h01 h02 q03; do suspect $s; done >"$WORK/suspects.json"
ctl status >"$WORK/status.txt" || fail "magcalctl status failed"
ctl status --json >"$WORK/status.json" || fail "magcalctl status --json failed"
python3 - "$WORK" "$LINE" <<'EOP' || fail "the named mounting differs (files in $WORK)"
import json, sys
work, line = sys.argv[1], sys.argv[2]
bad = []
def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok: bad.append(what)
names = ["h00", "h01", "h02", "q03"]
got = dict(zip(names, (json.loads(l)["data"] for l in open(work + "/suspects.json"))))
want = [0, -1, 0, 1, 0, 0, 0, 0, 1]
check(len(got["h01"]) == 9 and max(abs(a - b) for a, b in zip(got["h01"], want)) <= 1e-9,
      "h01 MountingSuspect %s == Rz(90°) %s (1e-9)" % (got["h01"], want))
for n in ["h00", "h02", "q03"]:
    check(got[n] == [], "%s MountingSuspect %s is empty" % (n, got[n]))
cal = {s["name"]: s for s in json.load(open(work + "/calibrate.json"))["sensors"]}
check(cal["h01"]["mounting_line"] == line, "calibrate --json h01 mounting_line %r" % cal["h01"]["mounting_line"])
check(any(e.endswith(": " + line) and "h01: the configured mounting is wrong by 90 deg" in e for e in cal["h01"]["explanations"]),
      "calibrate's h01 explanations name the line: %s" % cal["h01"]["explanations"][-1:])
for n in ["h00", "h02", "q03"]:
    check(cal[n]["mounting_line"] is None and cal[n]["mounting_suspect"] == [], "calibrate --json %s names no mounting" % n)
st = {s["name"]: s for s in json.load(open(work + "/status.json"))["sensors"]}
check(st["h01"]["mounting_line"] == line and all(st[n]["mounting_line"] is None for n in ["h00", "h02", "q03"]),
      "status --json mounting_line: h01 %r, the others null" % st["h01"]["mounting_line"])
text = open(work + "/status.txt").read()
check(("\n    " + line + "\n") in text and "h01: its configured mounting is wrong" in text and text.count("mounting = ") == 1,
      "magcalctl status prints the line once, for h01")
sys.exit(1 if bad else 0)
EOP
grep -A1 'h01: its configured' "$WORK/status.txt" | while read -r l; do log "status: $l"; done

# The line as printed, pasted into h01's file: the daemon reads it as the mounting it named.
printed=$(grep -o 'mounting = .*' "$WORK/status.txt")
python3 -c 'import sys; p, l = sys.argv[1:]; t = open(p).read().splitlines(); open(p, "w").write("\n".join(l if x.startswith("mounting_rpy_deg") else x for x in t) + "\n")' \
    "$CONF/sensors.d/h01.conf" "$printed"
grep -qxF "$LINE" "$CONF/sensors.d/h01.conf" || fail "h01.conf not edited: $(cat "$CONF/sensors.d/h01.conf")"
"$MAGCALD" --check-config --config "$CONF" >/dev/null || fail "--check-config refused the printed line"
kill -HUP "$MAGCALD_PID"
fixed() { [ "$(suspect h01)" = '{"type":"ad","data":[]}' ]; }
wait_for 10 "h01's MountingSuspect empty once its file says the named mounting" fixed
[ "$(sprop h01 State)" = 's "ok"' ] || fail "h01: State $(sprop h01 State) after the reload"
log "h01.conf with the printed line: MountingSuspect empty, h01 ok"
sleep 1   # the next PropertiesChanged (the emitter runs a few times a second) is out
kill "${MONITORS[@]}"
wait "${MONITORS[@]}" 2>/dev/null || true
# h01: announced when named and when gone (2); h00: many PropertiesChanged in the sweep, none of MountingSuspect.
n01=$(grep -c 'string "MountingSuspect"' "$WORK/props-h01.txt" || true)
n00=$(grep -c 'string "MountingSuspect"' "$WORK/props-h00.txt" || true)
all00=$(grep -c 'member=PropertiesChanged' "$WORK/props-h00.txt" || true)
[ "$n01" = 2 ] || fail "h01 announced MountingSuspect $n01 times in PropertiesChanged (expected 2: named, gone)"
[ "$n00" = 0 ] && [ "$all00" -gt 5 ] || fail "h00: $n00 of its $all00 PropertiesChanged carried MountingSuspect (expected 0 of many)"
log "PropertiesChanged: h01 announced MountingSuspect twice (named, gone); h00 none in $all00 signals"
stop_magcald
log "PASS"
