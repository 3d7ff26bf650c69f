#!/bin/bash
# magcald-bridge against the real magcald (still platform, yaw 100°, declination ~13.3° E), read by plain
# socket clients (bridge_client.py) on every transport at once:
#   - NMEA over TCP: HDG, HDT and HDM at 10 Hz each (9..11 Hz), every line well framed with a correct
#     checksum and CR LF, talker "HC"; HDG heading == magcald's Heading, HDG variation == Declination,
#     HDT == TrueHeading, HDM == Heading, each within 0.1°
#   - NMEA over UDP (one sentence per datagram), rate_hz = 20: 18..22 Hz, same checks
#   - Signal K deltas over UDP and TCP (one per CR LF line): ~10 Hz; navigation.headingMagnetic/headingTrue/magneticVariation of source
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
SKT=$(free_port tcp)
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
[signalk.tcp]
listen = "127.0.0.1:$SKT"
EOT
start_bridge
wait_heading 10
python3 "$CLIENT" nmea-tcp "$TCP" 4 >"$WORK/tcp.json" &
C1=$!
python3 "$CLIENT" signalk-udp "$SKU" 4 >"$WORK/sk.json" &
C2=$!
python3 "$CLIENT" signalk-tcp "$SKT" 4 >"$WORK/skt.json" &
C4=$!
EXTRA_PIDS+=("$C1" "$C2" "$C4")
read -r mag tru dec <<<"$(magcald_headings 8)"
wait "$C1" "$C2" "$C4" || fail "a client failed"
log "magcald: Heading $mag, TrueHeading $tru, Declination $dec"
log "tcp: $(cat "$WORK/tcp.json")"
log "signalk udp: $(cat "$WORK/sk.json")"
[ "$(mprop StreamClients)" = "u 1" ] || fail "StreamClients is $(mprop StreamClients) while the bridge runs (expected 1)"

j() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {"d": d}))' "$@"; }
python3 - "$WORK/tcp.json" "$WORK/sk.json" "$mag" "$tru" "$dec" "$WORK/skt.json" <<'EOP' || fail "the bridge's output differs from magcald's"
import json, math, sys
tcp, sk, skt = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), json.load(open(sys.argv[6]))
mag, tru, dec = map(float, sys.argv[3:6])
bad = []
def near(a, b, tol, m):
    d = abs((a - b + m / 2) % m - m / 2)
    return d <= tol
def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok: bad.append(what)
check(tcp["bad_count"] == 0, "NMEA lines well framed, checksums right: %s" % tcp["bad"])
check(tcp["talkers"] == ["HC"], "talker HC: %s" % tcp["talkers"])
for k in ("HDG", "HDT", "HDM"):
    r = tcp["rate_hz"].get(k, 0)
    check(9 <= r <= 11, "%s at %.2f Hz over TCP (10)" % (k, r))
med = tcp["median"]
check(near(med["HDG"], mag, 0.1, 360), "HDG %s == Heading %.3f" % (med["HDG"], mag))
check(near(med["HDM"], mag, 0.1, 360), "HDM %s == Heading %.3f" % (med["HDM"], mag))
check(near(med["HDT"], tru, 0.1, 360), "HDT %s == TrueHeading %.3f" % (med["HDT"], tru))
check(near(med["variation"], dec, 0.1, 360), "HDG variation %s == Declination %.3f" % (med["variation"], dec))
check(sk["bad_count"] == 0, "Signal K deltas parse, ISO-8601 timestamps: %s" % sk["bad"])
check(9 <= sk["rate_hz"] <= 11, "Signal K deltas at %.2f Hz (10)" % sk["rate_hz"])
m = sk["median"]
for path, want in (("headingMagnetic", mag), ("headingTrue", tru), ("magneticVariation", dec)):
    v = m.get("magcald navigation." + path, float("nan"))
    check(near(v, math.radians(want), 0.002, 2 * math.pi), "Signal K %s %.5f rad == %.5f rad" % (path, v, math.radians(want)))
for s in ("s00", "s01"):
    v = m.get("magcald.%s navigation.headingMagnetic" % s)
    check(v is not None and near(v, math.radians(mag), 0.01, 2 * math.pi), "per-sensor $source magcald.%s headingMagnetic %s rad" % (s, v))
check(skt["bad_count"] == 0 and 9 <= skt["rate_hz"] <= 11, "Signal K over TCP: %d deltas at %.2f Hz, %d bad" % (skt["deltas"], skt["rate_hz"], skt["bad_count"]))
v = skt["median"].get("magcald navigation.headingTrue", float("nan"))
check(near(v, math.radians(tru), 0.002, 2 * math.pi), "Signal K over TCP headingTrue %.5f rad" % v)
sys.exit(1 if bad else 0)
EOP
log "NMEA TCP at 10 Hz and Signal K UDP and TCP: values equal magcald's (0.1°, 0.002 rad), per-sensor sources present"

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
python3 - "$WORK/udp.json" "$tru" <<'EOP' || fail "NMEA over UDP: $(cat "$WORK/udp.json")"
import json, sys
u, tru = json.load(open(sys.argv[1])), float(sys.argv[2])
r = u["rate_hz"].get("HDT", 0)
ok = u["bad_count"] == 0 and 18 <= r <= 22 and u["count"].get("HDM", 0) == 0 and abs((u["median"]["HDT"] - tru + 180) % 360 - 180) <= 0.1
print("UDP: %d malformed, HDT at %.2f Hz (20), HDM %d (not configured), HDT %s vs TrueHeading %.3f" % (u["bad_count"], r, u["count"].get("HDM", 0), u["median"].get("HDT"), tru))
sys.exit(0 if ok else 1)
EOP
stop_bridge
released() { [ "$(mprop StreamClients)" = "u 0" ]; }
wait_for 3 "StreamClients 0 after the bridge stopped" released
log "NMEA UDP at 20 Hz; the claim is released on exit"
log "PASS"
