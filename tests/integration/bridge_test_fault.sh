#!/bin/bash
# magcald-bridge under faults and bad input, against the real magcald:
#   1. started before magcald exists: it starts anyway, logs the missing magcald once, sends nothing;
#      once magcald is up, sentences flow within 5 s
#   2. at once: 100 connections (all from 127.0.0.1: at most max_clients_per_peer = 4 of everything from
#      there are served, the rest closed at once), 8 clients that never read and one
#      that sends garbage; a good client meanwhile gets HDT at 50 Hz (45..55; the fastest rate, so the
#      never-reading clients fill their buffers within seconds) with no malformed line; the
#      never-reading clients are dropped (log "dropped a client that stopped reading"); the bridge's
#      memory (VmRSS) grows by less than 4 MiB (BRIDGE_RSS_GROWTH_KB); afterwards a new client is served again
#   3. magcald killed (SIGKILL) and restarted under the bridge: sentences again within 5 s of its
#      restart, one "stream claimed ... again" in the log; the outage is logged once, not per retry
source "$(dirname "$0")/bridge_harness.sh"
CLIENT="$SOURCE_DIR/tests/integration/bridge_client.py"
j() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {"d": d}))' "$@"; }
rss_kib() { awk '/^VmRSS/ {print $2}' "/proc/$BRIDGE_PID/status"; }

start_bus
write_bridge_world
TCP=$(free_port tcp)
cat >"$BRIDGE_CONF" <<EOT
[dbus]
bus = "$BUS_ADDR"
[nmea]
rate_hz = 50
sentences = ["HDG", "HDT", "HDM"]
[nmea.tcp]
listen = "127.0.0.1:$TCP"
client_buffer_bytes = 4096
EOT

# ---- 1. magcald missing at start ----
start_bridge
python3 "$CLIENT" nmea-tcp "$TCP" 1.5 >"$WORK/none.json"
[ "$(j "$WORK/none.json" 'sum(d["count"].values())')" = 0 ] || fail "sentences without magcald: $(cat "$WORK/none.json")"
kill -0 "$BRIDGE_PID" || fail "the bridge exited without magcald"
t_start=$(date +%s.%N)
start_magcald
import_identity
python3 "$CLIENT" nmea-tcp "$TCP" 3 >"$WORK/first.json"
python3 - "$WORK/first.json" "$t_start" <<'EOP' || fail "no sentence within 5 s of magcald's start: $(cat "$WORK/first.json")"
import json, sys
r = json.load(open(sys.argv[1]))
if r["first_at"] is None:
    sys.exit(1)
d = r["first_at"] - float(sys.argv[2])
print("magcald missing at start: nothing sent; first sentence %.2f s after magcald was started (calibrations imported)" % d)
sys.exit(0 if d <= 5.0 else 1)
EOP
warns=$(grep -c "no headings are sent until it is back" "$BRIDGE_LOG" || true)
[ "$warns" -eq 1 ] || fail "the missing magcald was logged $warns times (expected once)"

# ---- 2. 100 connections, never-reading clients, garbage ----
rss0=$(rss_kib)
python3 "$CLIENT" fault "$TCP" 6 >"$WORK/fault.json" || fail "fault client failed"
rss1=$(rss_kib)
log "fault: $(cat "$WORK/fault.json")"
log "bridge VmRSS ${rss0} KiB -> ${rss1} KiB"
[ "$(j "$WORK/fault.json" 'd["bad_count"]')" = 0 ] || fail "the good client got malformed lines: $(j "$WORK/fault.json" 'd["bad"]')"
r=$(j "$WORK/fault.json" "d['rate_hz'].get('HDT', 0)")
python3 -c "import sys; sys.exit(0 if 45 <= $r <= 55 else 1)" || fail "the good client got HDT at $r Hz during the flood (expected 50)"
[ "$(j "$WORK/fault.json" 'd["flood_connected"]')" = 100 ] || fail "only $(j "$WORK/fault.json" 'd["flood_connected"]') of 100 connections were accepted by the kernel"
open=$(j "$WORK/fault.json" 'd["flood_still_open"]')
[ "$open" -le 4 ] || fail "$open flood connections stayed open (at most 4 clients from one address)"
grep -q "dropped a client that stopped reading" "$BRIDGE_LOG" || fail "the never-reading clients were not dropped"
grep -q "refused a connection" "$BRIDGE_LOG" || fail "no connection over max_clients was refused"
# BRIDGE_RSS_GROWTH_KB: the sanitizer pass raises it (ASan keeps freed memory in its quarantine, so a
# sanitized bridge's RSS grows during the flood without a leak: +4.5 MiB measured; LeakSanitizer checks leaks).
rss_limit=${BRIDGE_RSS_GROWTH_KB:-4096}
[ $((rss1 - rss0)) -lt "$rss_limit" ] || fail "VmRSS grew by $((rss1 - rss0)) KiB during the flood (limit $rss_limit KiB)"
python3 "$CLIENT" nmea-tcp "$TCP" 1.5 >"$WORK/after.json"
[ "$(j "$WORK/after.json" 'd["count"].get("HDT", 0)')" -ge 10 ] || fail "a new client is not served after the flood: $(cat "$WORK/after.json")"
log "flood: good client at $r Hz, $open flood connections kept, slow clients dropped, RSS +$((rss1 - rss0)) KiB"

# ---- 3. magcald killed and restarted ----
kill -KILL "$MAGCALD_PID"
wait "$MAGCALD_PID" 2>/dev/null || true
MAGCALD_PID=""
sleep 1
python3 "$CLIENT" nmea-tcp "$TCP" 1.5 >"$WORK/dead.json"
[ "$(j "$WORK/dead.json" 'sum(d["count"].values())')" = 0 ] || fail "sentences while magcald is dead: $(cat "$WORK/dead.json")"
sleep 2   # a few retries while it is gone: logged once
python3 "$CLIENT" nmea-tcp "$TCP" 7 >"$WORK/resume.json" &
C=$!
EXTRA_PIDS+=("$C")
sleep 1   # the client is connected (python starts slowly on a loaded machine)
t_restart=$(date +%s.%N)
start_magcald   # the state directory still holds both calibrations
t_up=$(date +%s.%N)
wait "$C" || fail "client failed"
python3 - "$WORK/resume.json" "$t_restart" "$t_up" <<'EOP' || fail "output did not resume within 5 s of magcald's restart: $(cat "$WORK/resume.json")"
import json, sys
r = json.load(open(sys.argv[1]))
t_restart, t_up = float(sys.argv[2]), float(sys.argv[3])
if r["first_at"] is None:
    sys.exit("no sentence at all")
delay = r["first_at"] - t_restart
print("magcald restarted: on the bus after %.2f s, first sentence %.2f s after the restart began" % (t_up - t_restart, delay))
sys.exit(0 if 0 < delay <= 5.0 else 1)
EOP
outages=$(grep -c "no headings are sent until it is back" "$BRIDGE_LOG" || true)
[ "$outages" -eq 2 ] || fail "expected one outage message per outage (2 in all), got $outages: $(grep -i warn "$BRIDGE_LOG")"
grep -q "sending headings again" "$BRIDGE_LOG" || fail "no recovery message"
stop_bridge
log "PASS"
