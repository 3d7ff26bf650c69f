#!/bin/bash
# Signal K server (npm signalk-server, unmodified, Node.js) reads magcald's heading from the bridge
# through two providers configured in its settings.json, the way its admin UI writes them
# ("providers/simple"):
#   - "magcald-nmea": NMEA 0183 over TCP from the bridge's [nmea.tcp] (HDG + HDT; checksums validated)
#   - "magcald-sk":   Signal K deltas over UDP from the bridge's [signalk.udp], with per-sensor updates
# Known answer: the REST API /signalk/v1/api/vessels/self/navigation shows headingMagnetic, headingTrue
# and magneticVariation equal to magcald's Heading, TrueHeading and Declination within 0.006 rad (two noisy readings), for
# each of the two providers' sources (the per-source "values" of each path: "magcald-nmea.HC" and the
# bridge's "$source" "magcald"); the per-sensor sources magcald.s00 and magcald.s01 are there too.
source "$(dirname "$0")/bridge_harness.sh"
: "${SIGNALK_PREFIX:=/opt/magcald-test/signalk}"
SK_BIN="$SIGNALK_PREFIX/node_modules/signalk-server/bin/signalk-server"
require_program node node
require_program signalk-server "$SK_BIN"

start_world
TCP=$(free_port tcp)
SKU=$(free_port udp)
HTTP=$(free_port tcp)
cat >"$BRIDGE_CONF" <<EOT
[dbus]
bus = "$BUS_ADDR"
[nmea]
sentences = ["HDG", "HDT"]
[nmea.tcp]
listen = "127.0.0.1:$TCP"
[signalk]
source = "magcald"
per_sensor = true
[signalk.udp]
send_to = "127.0.0.1:$SKU"
EOT
start_bridge
wait_heading 10

SKDIR="$WORK/signalk"
mkdir -p "$SKDIR"
cat >"$SKDIR/settings.json" <<EOT
{
  "mdns": false,
  "ssl": false,
  "port": $HTTP,
  "interfaces": { "tcp": false, "nmea-tcp": false, "appstore": false, "plugins": false, "webapps": false,
                  "mfd_webapp": false, "playground": false, "logfiles": false, "wasm": false },
  "pipedProviders": [
    { "id": "magcald-nmea", "enabled": true,
      "pipeElements": [ { "type": "providers/simple",
        "options": { "logging": false, "type": "NMEA0183",
                     "subOptions": { "type": "tcp", "host": "127.0.0.1", "port": $TCP, "validateChecksum": true } } } ] },
    { "id": "magcald-sk", "enabled": true,
      "pipeElements": [ { "type": "providers/simple",
        "options": { "logging": false, "type": "SignalK",
                     "subOptions": { "type": "udp", "port": $SKU } } } ] }
  ]
}
EOT
echo '{}' >"$SKDIR/package.json"   # signalk-server keeps its plugins' npm tree here; none are installed
t0=$SECONDS
PORT=$HTTP node "$SK_BIN" -c "$SKDIR" >"$WORK/signalk.log" 2>&1 &
SKPID=$!
EXTRA_PIDS+=("$SKPID")
nav() { python3 -c 'import sys, urllib.request
print(urllib.request.urlopen(sys.argv[1], timeout=2).read().decode())' "http://127.0.0.1:$HTTP/signalk/v1/api/vessels/self/navigation"; }
# both providers' values present
both() {
    nav >"$WORK/nav.json" 2>/dev/null || return 1
    python3 -c 'import json, sys
n = json.load(open(sys.argv[1]))
srcs = set(n["headingTrue"].get("values", {n["headingTrue"]["$source"]: 1}).keys())
sys.exit(0 if any(s.startswith("magcald-nmea") for s in srcs) and "magcald" in srcs else 1)' "$WORK/nav.json"
}
deadline=$((SECONDS + 40))
while [ $SECONDS -lt $deadline ]; do
    both && break
    kill -0 "$SKPID" 2>/dev/null || fail "signalk-server exited: $(tail -20 "$WORK/signalk.log")"
    sleep 0.2
done
both || fail "signalk-server has no heading from both providers after 40 s: $(head -c 1500 "$WORK/nav.json"); $(tail -20 "$WORK/signalk.log")"
log "signalk-server up with both providers' values after $((SECONDS - t0)) s"

read -r mag tru dec <<<"$(magcald_headings 8)"
sleep 0.3
nav >"$WORK/nav.json" || fail "REST API failed"
log "magcald: Heading $mag, TrueHeading $tru, Declination $dec"
python3 - "$WORK/nav.json" "$mag" "$tru" "$dec" <<'EOP' || fail "Signal K values differ from magcald's (REST: $(head -c 2000 "$WORK/nav.json"))"
import json, math, sys
nav = json.load(open(sys.argv[1]))
want = {"headingMagnetic": math.radians(float(sys.argv[2])), "headingTrue": math.radians(float(sys.argv[3])),
        "magneticVariation": math.radians(float(sys.argv[4]))}
ok = True
# Signal K's value and magcald's property are two readings at different moments of a noisy heading (each
# ~0.1° 1-σ here, NMEA's 0.1° rounding on top): 0.006 rad (0.34°) is about 3 σ of their difference
# (0.002 rad failed once under ASan at 0.00267, a reading-to-reading difference, not a transport error).
TOL = 0.006
def diff(a, b):
    d = (a - b) % (2 * math.pi)
    return min(d, 2 * math.pi - d)
for path, w in want.items():
    node = nav[path]
    per_source = node.get("values") or {node["$source"]: {"value": node["value"]}}
    got = {s: v["value"] for s, v in per_source.items()}
    for provider in ("magcald-nmea", "magcald-sk"):
        hits = {s: v for s, v in got.items() if (s.startswith(provider + ".") if provider == "magcald-nmea" else s == "magcald")}
        if not hits:
            print("FAIL %s: no value from %s (sources %s)" % (path, provider, sorted(got))); ok = False; continue
        for s, v in hits.items():
            good = diff(v, w) <= TOL
            ok &= good
            print("%s %s: %s = %.5f rad, magcald %.5f rad, |diff| %.5f" % ("ok  " if good else "FAIL", path, s, v, w, diff(v, w)))
    if path == "headingMagnetic":
        for s in ("magcald.s00", "magcald.s01"):
            v = got.get(s)
            good = v is not None and diff(v, w) <= 0.01
            ok &= good
            print("%s headingMagnetic per sensor: %s = %s rad" % ("ok  " if good else "FAIL", s, v))
    top = diff(node["value"], w)
    print("%s %s (top-level, $source %s): %.5f rad" % ("ok  " if top <= TOL else "FAIL", path, node.get("$source"), node["value"]))
    ok &= top <= TOL
sys.exit(0 if ok else 1)
EOP
kill "$SKPID"
wait "$SKPID" 2>/dev/null || true
stop_bridge
log "PASS"
