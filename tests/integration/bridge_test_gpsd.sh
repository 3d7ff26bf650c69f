#!/bin/bash
# gpsd (Debian's, unmodified) reads magcald's heading from the bridge. gpsd 3.22 turns an HDT sentence
# into an ATT report whose "heading" is the true heading; known answer: the median ATT heading that
# `gpspipe -w` prints equals magcald's TrueHeading within 0.1°, with the bridge
#   1. as a TCP source:  gpsd -N -n -S PORT tcp://127.0.0.1:BRIDGE_PORT
#   2. as a UDP source:  gpsd -N -n -S PORT udp://127.0.0.1:UDP_PORT (the bridge's [nmea.udp] sends there)
# Each gpsd runs on its own loopback port with its own control socket in the test's directory.
source "$(dirname "$0")/bridge_harness.sh"
require_program gpsd gpsd
require_program gpspipe gpspipe

start_world
TCP=$(free_port tcp)
UDP=$(free_port udp)
cat >"$BRIDGE_CONF" <<EOT
[dbus]
bus = "$BUS_ADDR"
[nmea]
sentences = ["HDG", "HDT"]
[nmea.tcp]
listen = "127.0.0.1:$TCP"
[nmea.udp]
send_to = "127.0.0.1:$UDP"
EOT
start_bridge
wait_heading 10

# run_gpsd SOURCE NAME: gpsd on a free port reading SOURCE; prints the median ATT heading of 3 s of gpspipe -w.
run_gpsd() {
    local source=$1 name=$2 port pid out
    port=$(free_port tcp)
    gpsd -N -n -S "$port" -F "$WORK/gpsd-$name.sock" -P "$WORK/gpsd-$name.pid" "$source" >"$WORK/gpsd-$name.log" 2>&1 &
    pid=$!
    EXTRA_PIDS+=("$pid")
    for _ in $(seq 50); do
        (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null && break
        kill -0 "$pid" 2>/dev/null || fail "gpsd ($name) exited: $(cat "$WORK/gpsd-$name.log")"
        sleep 0.1
    done
    timeout 5 gpspipe -w -x 4 "127.0.0.1:$port" >"$WORK/gpspipe-$name.jsonl" 2>"$WORK/gpspipe-$name.err" || true
    kill "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
    python3 -c 'import json, statistics, sys
h = [json.loads(l)["heading"] for l in open(sys.argv[1]) if l.startswith("{") and json.loads(l).get("class") == "ATT" and "heading" in json.loads(l)]
if len(h) < 10: sys.exit("only %d ATT reports with a heading" % len(h))
print("%.3f %d" % (statistics.median(h), len(h)))' "$WORK/gpspipe-$name.jsonl" ||
        fail "gpspipe -w ($name) printed no ATT heading: $(head -c 600 "$WORK/gpspipe-$name.jsonl") $(cat "$WORK/gpspipe-$name.err")"
}

read -r att_tcp n_tcp <<<"$(run_gpsd "tcp://127.0.0.1:$TCP" tcp)"
read -r att_udp n_udp <<<"$(run_gpsd "udp://127.0.0.1:$UDP" udp)"
read -r mag tru dec <<<"$(magcald_headings 8)"
log "magcald TrueHeading $tru (Heading $mag, Declination $dec)"
log "gpsd tcp:// ATT heading $att_tcp ($n_tcp reports); udp:// $att_udp ($n_udp reports)"
in_tolerance "$att_tcp" "$tru" 0.1 || fail "gpsd (tcp) ATT heading $att_tcp != TrueHeading $tru (0.1°)"
in_tolerance "$att_udp" "$tru" 0.1 || fail "gpsd (udp) ATT heading $att_udp != TrueHeading $tru (0.1°)"
stop_bridge
log "PASS"
