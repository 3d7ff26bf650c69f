#!/bin/bash
# magcald-bridge against the real magcald (still platform, yaw 100°, declination ~13.3° E), read by plain
# socket clients (bridge_client.py) on every transport at once:
#   - NMEA over TCP: HDG, HDT and HDM at 10 Hz each (9..11 Hz), every line well framed with a correct
#     checksum and CR LF, talker "HC"; HDG heading == magcald's Heading, HDG variation == Declination,
#     HDT == TrueHeading, HDM == Heading, each within 0.1°
#   - NMEA over UDP (one sentence per datagram), rate_hz = 20: 18..22 Hz, same checks
#   - Signal K deltas over UDP: ~10 Hz; navigation.headingMagnetic/headingTrue/magneticVariation of source
#     "magcald" == magcald's, within 0.002 rad; per-sensor updates with $source magcald.s00 and magcald.s01
#   - while the stream claim holds, StreamClients is 1; after SIGTERM it is 0 again (claim released)
#   - headings unknown (both calibrations reset: Heading NaN): no sentence at all for 2 s; they come
#     back after a new import
source "$(dirname "$0")/bridge_harness.sh"
CLIENT="$SOURCE_DIR/tests/integration/bridge_client.py"

start_world
TCP=$(free_port tcp)
UDP=$(free_port udp)
SKU=$(free_port udp)
cat >"$BRIDGE_CONF" <<EOT
[dbus]
bus = "$BUS_ADDR"
[nmea]
sentences = ["HDG", "HDT", "HDM"]
[nmea.tcp]
listen = "127.0.0.1:$TCP"
[signalk]
per_sensor = true
[signalk.udp]
send_to = "127.0.0.1:$SKU"
EOT
start_bridge
wait_heading 10
python3 "$CLIENT" nmea-tcp "$TCP" 4 >"$WORK/tcp.json" &
C1=$!
python3 "$CLIENT" signalk-udp "$SKU" 4 >"$WORK/sk.json" &
C2=$!
EXTRA_PIDS+=("$C1" "$C2")
read -r mag tru dec <<<"$(magcald_headings 8)"
wait "$C1" "$C2" || fail "a client failed"
log "magcald: Heading $mag, TrueHeading $tru, Declination $dec"
log "tcp: $(cat "$WORK/tcp.json")"
log "signalk udp: $(cat "$WORK/sk.json")"
[ "$(mprop StreamClients)" = "u 1" ] || fail "StreamClients is $(mprop StreamClients) while the bridge runs (expected 1)"

j() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {"d": d}))' "$@"; }
[ "$(j "$WORK/tcp.json" 'd["bad_count"]')" = 0 ] || fail "malformed NMEA lines: $(j "$WORK/tcp.json" 'd["bad"]')"
[ "$(j "$WORK/tcp.json" 'd["talkers"]')" = "['HC']" ] || fail "talkers: $(j "$WORK/tcp.json" 'd["talkers"]')"
for k in HDG HDT HDM; do
    r=$(j "$WORK/tcp.json" "d['rate_hz'].get('$k', 0)")
    python3 -c "import sys; sys.exit(0 if 9 <= $r <= 11 else 1)" || fail "$k at $r Hz over TCP (expected 10)"
done
in_tolerance "$(j "$WORK/tcp.json" 'd["median"]["HDG"]')" "$mag" 0.1 || fail "HDG heading != Heading $mag"
in_tolerance "$(j "$WORK/tcp.json" 'd["median"]["HDM"]')" "$mag" 0.1 || fail "HDM heading != Heading $mag"
in_tolerance "$(j "$WORK/tcp.json" 'd["median"]["HDT"]')" "$tru" 0.1 || fail "HDT heading != TrueHeading $tru"
in_tolerance "$(j "$WORK/tcp.json" 'd["median"]["variation"]')" "$dec" 0.1 || fail "HDG variation != Declination $dec"
log "NMEA TCP: HDG/HDT/HDM at 10 Hz, checksums valid, values equal magcald's"

[ "$(j "$WORK/sk.json" 'd["bad_count"]')" = 0 ] || fail "bad Signal K deltas: $(j "$WORK/sk.json" 'd["bad"]')"
r=$(j "$WORK/sk.json" 'd["rate_hz"]')
python3 -c "import sys; sys.exit(0 if 9 <= $r <= 11 else 1)" || fail "Signal K deltas at $r Hz (expected 10)"
rad() { python3 -c "import math,sys; print(math.radians(float(sys.argv[1])))" "$1"; }
sk() { j "$WORK/sk.json" "d['median']['$1']"; }
in_tolerance "$(sk 'magcald navigation.headingMagnetic')" "$(rad "$mag")" 0.002 6.283185307179586 || fail "headingMagnetic"
in_tolerance "$(sk 'magcald navigation.headingTrue')" "$(rad "$tru")" 0.002 6.283185307179586 || fail "headingTrue"
in_tolerance "$(sk 'magcald navigation.magneticVariation')" "$(rad "$dec")" 0.002 6.283185307179586 || fail "magneticVariation"
for s in s00 s01; do
    v=$(sk "magcald.$s navigation.headingMagnetic") || fail "no per-sensor update of $s"
    log "Signal K magcald.$s headingMagnetic $v rad"
done
log "Signal K UDP: 10 Hz, values equal magcald's within 0.002 rad, per-sensor sources present"

# headings unknown: nothing is sent
for s in s00 s01; do "${BUSCTL[@]}" call $NAME $MPATH/sensors/$s $SIFACE ResetCalibration || fail "ResetCalibration $s"; done
sleep 1.5   # the bridge's stale_after_s (1 s) runs out for a heading it had
python3 "$CLIENT" nmea-tcp "$TCP" 2 >"$WORK/none.json"
n=$(j "$WORK/none.json" 'sum(d["count"].values())')
[ "$n" = 0 ] || fail "$n sentences sent while magcald's heading is unknown ($(mprop Heading))"
log "headings unknown (Heading $(mprop Heading)): no sentence in 2 s"
import_identity
python3 "$CLIENT" nmea-tcp "$TCP" 2 >"$WORK/back.json"
[ "$(j "$WORK/back.json" 'd["count"].get("HDT", 0)')" -ge 5 ] || fail "no HDT after re-import: $(cat "$WORK/back.json")"
log "headings back after the import: $(j "$WORK/back.json" 'd["count"]')"
stop_bridge

# NMEA over UDP at 20 Hz (a second bridge run: rate is per protocol)
cat >"$BRIDGE_CONF" <<EOT
[dbus]
bus = "$BUS_ADDR"
[nmea]
rate_hz = 20
[nmea.udp]
send_to = "127.0.0.1:$UDP"
EOT
python3 "$CLIENT" nmea-udp "$UDP" 3.5 >"$WORK/udp.json" &
C3=$!
EXTRA_PIDS+=("$C3")
start_bridge
wait "$C3" || fail "udp client failed"
log "udp: $(cat "$WORK/udp.json")"
[ "$(j "$WORK/udp.json" 'd["bad_count"]')" = 0 ] || fail "malformed UDP datagrams: $(j "$WORK/udp.json" 'd["bad"]')"
r=$(j "$WORK/udp.json" "d['rate_hz'].get('HDT', 0)")
python3 -c "import sys; sys.exit(0 if 18 <= $r <= 22 else 1)" || fail "HDT at $r Hz over UDP (expected 20)"
[ "$(j "$WORK/udp.json" "d['count'].get('HDM', 0)")" = 0 ] || fail "HDM sent though not configured (default HDG, HDT)"
in_tolerance "$(j "$WORK/udp.json" 'd["median"]["HDT"]')" "$tru" 0.1 || fail "UDP HDT != TrueHeading $tru"
stop_bridge
released() { [ "$(mprop StreamClients)" = "u 0" ]; }
wait_for 3 "StreamClients 0 after the bridge stopped" released
log "NMEA UDP at 20 Hz; the claim is released on exit"
log "PASS"
