#!/bin/bash
# GNSS course through a real gpsd (Debian's) to magcald: nmea_course.py sends RMC+GGA sentences with a
# known course and speed to gpsd's udp:// source, magcald-bridge ([gnss], no output section) reads gpsd's
# TPV reports and calls Manager1.SetCourseReference. Known answers, read from magcald's CourseReference:
#   1. 2.0 m/s at 200.0° (below min_speed_mps = 3): nothing is passed ((nan, nan, nan, 0) stays);
#   2. 12.0 m/s (23.33 kn in RMC: 12.002 m/s) at 123.4°: track 123.4 ± 0.05 (RMC gives 0.1°), speed 12.002 ±
#      0.003, sigma atan(0.2 / 12.002) = 0.955° (gpsd gives no epd/eps for a fixed position: the default
#      speed error), time_us advancing with the fixes (two reads 1 s apart);
#   3. gpsd stopped and started again on the same port: the bridge reconnects by itself (backoff, no
#      restart) and 8.0 m/s at 300.0° arrives;
# and the bridge's exit summary counts the TPVs below min_speed_mps.
source "$(dirname "$0")/bridge_harness.sh"
require_program gpsd gpsd
NMEA="$SOURCE_DIR/tests/integration/nmea_course.py"

start_world
write_gnss_bridge_conf
"$BRIDGE" --config "$BRIDGE_CONF" --check-config >/dev/null || fail "a config with [gnss] and no output is refused"
start_gpsd
start_bridge
wait_for 10 "the bridge to watch gpsd" grep -q "gpsd at 127.0.0.1:$GPSD_PORT: connected" "$BRIDGE_LOG"

# course_ref: magcald's CourseReference as "track speed sigma time_us".
course_ref() { mprop CourseReference | awk '{print $2, $3, $4, $5}'; }

python3 "$NMEA" "$GPSD_UDP" 5 200.0:2.0:3
sleep 0.5
read -r track speed sigma t0 <<<"$(course_ref)"
[ "$t0" = 0 ] && [ "$track" = nan ] || fail "a course at 2.0 m/s (below min_speed_mps 3) was passed: $track $speed $sigma $t0"
log "2.0 m/s at 200.0°: nothing passed (CourseReference $track $speed $sigma $t0)"

python3 "$NMEA" "$GPSD_UDP" 5 123.4:12.0:4 &
SENDER=$!
EXTRA_PIDS+=("$SENDER")
has_course() { read -r _ _ _ t <<<"$(course_ref)"; [ "$t" != 0 ]; }
wait_for 5 "magcald's CourseReference" has_course
sleep 1
read -r track speed sigma t1 <<<"$(course_ref)"
sleep 1
read -r _ _ _ t2 <<<"$(course_ref)"
wait "$SENDER" || true
log "12.0 m/s at 123.4°: CourseReference track $track speed $speed sigma $sigma (time_us $t1, 1 s later $t2)"
in_tolerance "$track" 123.4 0.05 || fail "track $track != 123.4 (0.05°)"
python3 -c 'import sys; s, g = map(float, sys.argv[1:3]); sys.exit(0 if abs(s - 12.002) <= 0.003 and abs(g - 0.95468) <= 0.001 else 1)' \
    "$speed" "$sigma" || fail "speed $speed != 12.002 m/s (0.003) or sigma $sigma != 0.955° (0.001)"
python3 -c 'import sys; d = (int(sys.argv[2]) - int(sys.argv[1])) / 1e6; sys.exit(0 if 0.5 <= d <= 3 else 1)' "$t1" "$t2" ||
    fail "CourseReference time_us did not advance with the 5 Hz fixes ($t1 -> $t2)"

# gpsd goes away and comes back: the bridge keeps running and reconnects.
stop_gpsd
wait_for 5 "the bridge to notice gpsd left" grep -q "no course references until it is back" "$BRIDGE_LOG"
kill -0 "$BRIDGE_PID" || fail "the bridge exited when gpsd went away"
sleep 1
start_gpsd
wait_for 10 "the bridge to reconnect" grep -q "gpsd at 127.0.0.1:$GPSD_PORT: connected again" "$BRIDGE_LOG"
python3 "$NMEA" "$GPSD_UDP" 5 300.0:8.0:2
sleep 0.5
read -r track speed _ _ <<<"$(course_ref)"
in_tolerance "$track" 300.0 0.05 || fail "after gpsd's restart: track $track != 300.0"
log "gpsd restarted: reconnected, CourseReference track $track speed $speed"

stop_bridge
summary=$(grep "gnss: " "$BRIDGE_LOG" | tail -1)
log "bridge: $summary"
slow=$(sed -nE 's/.* ([0-9]+) below min_speed_mps.*/\1/p' <<<"$summary")
[ "${slow:-0}" -ge 10 ] || fail "the summary counts ${slow:-no} TPVs below min_speed_mps (15 were sent)"
refused=$(sed -nE 's/.* ([0-9]+) refused.*/\1/p' <<<"$summary")
[ "$refused" = 0 ] || fail "magcald refused course references: $summary"
log "PASS"
