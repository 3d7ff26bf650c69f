#!/bin/bash
# A driving platform with no sweep learns its heading calibration from the GNSS course, through the real
# parts: the emulation (trajectory "drive", 12 m/s, legs of 15 s mean, 12 °/s turns; two of the paper
# platform's HMC5843, s00 with its 44 µT hard iron, s01 mild; noise 0.15 µT), magcald-emu-gnss sending
# its NMEA (5 Hz, course noise 0.3°) to a real gpsd on loopback, magcald-bridge ([gnss] and one NMEA
# output, so it holds a stream claim) calling SetCourseReference, and magcald with [calibration] learn =
# "apply" and [location] (the WMM's declination: true course against magnetic heading). Nobody calibrates.
# Known answers:
#   - within 7 minutes of driving every sensor has a calibration in force with provenance origin "gnss",
#     mode heading (History shows it), learned by magcald itself;
#   - after 7 minutes, magcald's TrueHeading read every 0.5 s for 60 s on the straight legs (the truth
#     log's course unchanged 3 s before and after) is within 1° of the truth (median of |error|);
#   - ResetCalibration then Rollback of s01 brings its GNSS-learned calibration back (History keeps it).
# Long by contract (7 minutes of driving): COST makes ctest start it first. Every process it starts (dbus,
# magcald, gpsd, the GNSS sidecar, the bridge, the reader) is stopped on any exit (bridge_harness.sh).
source "$(dirname "$0")/bridge_harness.sh"
require_program gpsd gpsd
: "${EMU_GNSS:?}"
LEARN_S=${LEARN_S:-420}
MEASURE_S=${MEASURE_S:-60}

start_bus
NMEA_OUT=$(free_port udp)
TRUTH="$WORK/truth.csv"
gpsd_ports

# The world: the paper platform's s00 and s01 (their chips, muxes, mountings and distortions), driving.
use_world --platform 'trajectory = "drive"' --platform 'attitude_deg = [0, 0, 30]' --platform 'seed = 3' \
    --platform 'speed_mps = 12' --platform 'leg_s = 15' --platform 'turn_dps = 12' --section "truth_log = \"$TRUTH\"" \
    --section "$(printf '[platform.gnss]\nnmea_udp = "127.0.0.1:%s"\nrate_hz = 5\ncourse_noise_deg = 0.3' "$GPSD_UDP")" \
    --sensors 2 --noise 0.15
printf 'learn = "apply"\n' >>"$CONF/magcald.conf"   # write_config's last section is [calibration]

# gpsd and the GNSS sidecar run under timeout: even a SIGKILLed test (no trap) leaves nothing behind for long.
LIFE_S=$((LEARN_S + MEASURE_S + 240))
GPSD_AS=(timeout "$LIFE_S")
start_gpsd
start_magcald
timeout "$LIFE_S" "$EMU_GNSS" --emulation "$EMULATION" >"$WORK/emu-gnss.log" 2>&1 &
EXTRA_PIDS+=($!)
write_gnss_bridge_conf "$(printf '[nmea.udp]\nsend_to = "127.0.0.1:%s"' "$NMEA_OUT")"
start_bridge
T0=$SECONDS
wait_for 15 "the bridge to watch gpsd" grep -q "gpsd at 127.0.0.1:$GPSD_PORT: connected" "$BRIDGE_LOG"
has_course() { read -r _ _ _ t <<<"$(mprop CourseReference | awk '{print $2, $3, $4, $5}')"; [ "$t" != 0 ]; }
wait_for 20 "magcald's first CourseReference" has_course

# history NAME: Sensor1.History's JSON (the calibration file: current and history, newest first).
history() { "${BUSCTL[@]}" --json=short call "$NAME" "$MPATH/sensors/$1" "$SIFACE" History | python3 -c 'import json, sys; print(json.load(sys.stdin)["data"][0])'; }
# origin_of NAME: "origin mode" of the calibration in force ("" when none).
origin_of() {
    history "$1" 2>/dev/null | python3 -c 'import json, sys
c = json.load(sys.stdin).get("current") or {}
p = c.get("provenance", {})
print(p.get("origin", ""), p.get("mode", ""))' 2>/dev/null || true
}
learned_all() { for s in s00 s01; do [ "$(origin_of $s)" = "gnss heading" ] || return 1; done; }
while [ $((SECONDS - T0)) -lt "$LEARN_S" ]; do
    kill -0 "$MAGCALD_PID" || fail "magcald died"
    learned_all && [ -z "${LEARNED_AT:-}" ] && { LEARNED_AT=$((SECONDS - T0)); log "both sensors learned from GNSS after ${LEARNED_AT} s"; }
    sleep 5
done
[ -n "${LEARNED_AT:-}" ] || learned_all || fail "after ${LEARN_S} s not every sensor has a calibration of origin gnss: s00 '$(origin_of s00)', s01 '$(origin_of s01)'"
grep -E "learned from the GNSS course|GNSS course|off the GNSS" "$LOG" | sed 's/^/    /' || true

# TrueHeading against the truth on straight legs: (truth t_s, truth course, magcald's TrueHeading) rows,
# then the straight ones judged against the whole truth log.
python3 - "$TRUTH" "$MEASURE_S" "$BUS_ADDR" >"$WORK/measure.txt" <<'PY' || fail "measurement: $(cat "$WORK/measure.txt")"
import bisect, os, statistics, subprocess, sys, time
truth, secs, bus = sys.argv[1], float(sys.argv[2]), sys.argv[3]
def last_row():
    with open(truth, "rb") as f:
        f.seek(max(0, os.path.getsize(truth) - 4096))
        lines = f.read().decode().splitlines()
    for l in reversed(lines[1:]):
        c = l.split(",")
        if len(c) > 10:
            return float(c[0])
    return None
reads = []
end = time.monotonic() + secs
while time.monotonic() < end:
    out = subprocess.run(["busctl", "--address=" + bus, "get-property", "org.magcald.Magcald1", "/org/magcald/Magcald1",
                          "org.magcald.Manager1", "TrueHeading"], capture_output=True, text=True).stdout.split()
    t = last_row()
    if len(out) == 2 and t is not None:
        reads.append((t, float(out[1])))
    time.sleep(0.5)
head = open(truth).readline().strip().split(",")
ci = head.index("course_deg")
ts, cs = [], []
for l in open(truth).read().splitlines()[1:]:
    c = l.split(",")
    if len(c) == len(head):
        ts.append(float(c[0])); cs.append(float(c[ci]))
def course(t):
    i = min(max(bisect.bisect_left(ts, t), 0), len(ts) - 1)
    return cs[i]
err = []
for t, h in reads:
    c = course(t)
    if t - 3 < ts[0] or t + 3 > ts[-1]:
        continue
    if abs(course(t - 3) - c) > 0.01 or abs(course(t + 3) - c) > 0.01 or h != h:
        continue
    err.append(abs((h - c + 180) % 360 - 180))
if len(err) < 20:
    sys.exit(f"only {len(err)} reads on straight legs out of {len(reads)}")
med = statistics.median(err)
print(f"{len(err)} reads on straight legs of {len(reads)}: median |error| {med:.3f} deg, 90th percentile "
      f"{sorted(err)[int(0.9 * len(err))]:.3f} deg, worst {max(err):.3f} deg")
sys.exit(0 if med <= 1.0 else 1)
PY
log "TrueHeading after ${LEARN_S} s of driving: $(cat "$WORK/measure.txt")"

# History and Rollback: ResetCalibration of s01 keeps the GNSS-learned calibration in the history, and
# Rollback 1 brings exactly it back in force (origin gnss, same bias and time).
history s01 >"$WORK/s01-before.json"
"${BUSCTL[@]}" call "$NAME" "$MPATH/sensors/s01" "$SIFACE" ResetCalibration || fail "ResetCalibration of s01 failed"
"${BUSCTL[@]}" call "$NAME" "$MPATH/sensors/s01" "$SIFACE" Rollback u 1 || fail "Rollback of s01 failed"
history s01 >"$WORK/s01-after.json"
python3 - "$WORK/s01-before.json" "$WORK/s01-after.json" <<'PY' || fail "Rollback of s01 did not restore the GNSS-learned calibration"
import json, sys
before, after = (json.load(open(f)) for f in sys.argv[1:3])
key = lambda r: None if r is None else (r["bias_uT"], r["provenance"]["time_unix_s"], r["provenance"]["origin"], r["provenance"]["mode"])
if key(before["current"]) != key(after["current"]) or after["current"]["provenance"]["origin"] != "gnss":
    sys.exit(f"in force after Reset and Rollback: {key(after['current'])}, before: {key(before['current'])}")
PY
log "ok: learned from GNSS after ${LEARNED_AT:-$LEARN_S} s; $(cat "$WORK/measure.txt"); Reset + Rollback of s01 restored its GNSS-learned calibration"
