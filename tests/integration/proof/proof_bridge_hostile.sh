#!/bin/bash
# magcald-bridge against a hostile local user and a careless operator (RELIABILITY.md, "Hostile and
# careless use", round 2, the bridge's rows), on a private bus with the system bus's default policy plus
# the shipped dbus/org.magcald.Magcald1.conf; the bridge runs as uid 1 (unprivileged, as its unit's
# magcald-bridge user), the forger (proof_bridge_forge) as uid 65534. Still platform, yaw 100°, NMEA at 50 Hz.
#   1  unicast Samples with heading 235.5 at 100 Hz, PropertiesChanged(Declination) -30 and 1e300, and a
#      NameOwnerChanged naming the forger: every HDT/HDG sent is magcald's (within 1°), every variation
#      is magcald's Declination; each kind of forgery logged once
#   2  one unicast Samples of 250 000 sensors: VmRSS afterwards within 4 MiB of before, VmHWM below the
#      unit's MemoryMax=64M; a batch of 257 from the real owner of the name: dropped, logged
#   3  16 never-reading clients from 127.0.0.1, 4 reading 1 byte/s from 127.0.0.3: 4 served from each
#      address (max_clients_per_peer), all 8 dropped by backlog age (max_backlog_s 1, buffer 1 MiB so
#      bytes are not what drops them) within 6 s; a good client from 127.0.0.2 keeps 45..55 Hz
#   4  8 clients sending garbage as fast as they can for 5 s: the bridge reads 4 KiB of each, then no
#      more (each sender gets rid of < 16 MiB, kernel buffers); bridge CPU < 30 % of a core; good client 45..55 Hz
#   5  the bridge at `ulimit -n 16` with 12 clients: accept fails with EMFILE; the bridge logs it once,
#      uses < 20 % of a core while it lasts, and serves a new client once the 12 are gone
[ "$(id -u)" = 0 ] || { echo "SKIP: running clients as other uids (setpriv) and owning the name need root"; exit 77; }
source "$(dirname "$0")/../bridge_harness.sh"
: "${FORGE:?}"
CLIENT="$SOURCE_DIR/tests/integration/bridge_client.py"
# PROOF_KEEP_GOING=1 reports every failing check instead of stopping at the first (to run the rows against
# an older bridge: BRIDGE=/path/to/old/magcald-bridge).
FAILS=0
if [ -n "${PROOF_KEEP_GOING:-}" ]; then
    fail() { printf 'FAIL: %s\n' "$*" >&2; FAILS=$((FAILS + 1)); }
fi
j() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {"d": d}))' "$@"; }
as_nobody() { setpriv --reuid=65534 --regid=65534 --clear-groups "$@"; }
status_kb() { awk -v k="$2:" '$1 == k {print $2}' "/proc/$1/status"; }
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }
hz=$(getconf CLK_TCK)
warns() { grep -c "$1" "$BRIDGE_LOG" || true; }

launch_private_bus "$WORK/bus.conf" "$BUS_SOCKET" system "$SYSTEM_BUS_POLICY
  <include>$SOURCE_DIR/dbus/org.magcald.Magcald1.conf</include>" || fail "dbus-daemon did not start with the policy"
write_bridge_world
start_magcald   # root may own the name under the shipped policy
import_identity
TCP=$(free_port tcp)
# PROOF_OLD_BRIDGE=1: without the keys an older bridge does not know (max_backlog_s).
write_bridge_conf() {
    local backlog="max_backlog_s = 1"
    [ -z "${PROOF_OLD_BRIDGE:-}" ] || backlog=""
    cat >"$BRIDGE_CONF" <<EOT
[dbus]
bus = "$BUS_ADDR"
[nmea]
rate_hz = 50
sentences = ["HDG", "HDT"]
[nmea.tcp]
listen = "127.0.0.1:$TCP"
$backlog
client_buffer_bytes = 1048576
EOT
}
write_bridge_conf
chmod 644 "$BRIDGE_CONF"
BRIDGE_AS=(setpriv --reuid=1 --regid=1 --clear-groups)   # unprivileged, as the unit's magcald-bridge user (uid 1 exists: dbus-daemon refuses uids it cannot look up)
start_bridge
wait_heading 10
read -r mag tru dec <<<"$(magcald_headings 4)"
log "magcald: Heading $mag, TrueHeading $tru, Declination $dec"
python3 "$CLIENT" nmea-tcp "$TCP" 1.5 >"$WORK/before.json"
[ "$(j "$WORK/before.json" 'd["count"].get("HDT", 0)')" -ge 40 ] || fail "the bridge does not stream under the system policy: $(cat "$WORK/before.json")"


# ---- row 1: forged signals ----
python3 - "$CLIENT" "$TCP" >"$WORK/forged.json" <<'EOP' &
import json, sys, importlib.util
spec = importlib.util.spec_from_file_location("bc", sys.argv[1]); bc = importlib.util.module_from_spec(spec); spec.loader.exec_module(bc)
import socket, time
out = bc.new_out()
s = socket.create_connection(("127.0.0.1", int(sys.argv[2])), timeout=5); s.settimeout(0.2)
t0, buf = time.monotonic(), b""
while time.monotonic() - t0 < 6:
    try: data = s.recv(65536)
    except socket.timeout: continue
    if not data: break
    buf += data
    while b"\n" in buf:
        line, buf = buf.split(b"\n", 1); bc.check_line(line.decode("ascii", "replace") + "\n", out)
r = bc.summary(out, 6)
r["all"] = {k: v for k, v in out["values"].items()}
print(json.dumps(r))
EOP
C=$!
EXTRA_PIDS+=("$C")
sleep 0.5
as_nobody "$FORGE" "$BUS_ADDR" "$BRIDGE_PID" samples 2 235.5 || fail "row 1: the forger could not send Samples"
as_nobody "$FORGE" "$BUS_ADDR" "$BRIDGE_PID" declination -30 || fail "row 1: the forger could not send PropertiesChanged"
as_nobody "$FORGE" "$BUS_ADDR" "$BRIDGE_PID" declination 1e300 || fail "row 1: the forger could not send PropertiesChanged"
as_nobody "$FORGE" "$BUS_ADDR" "$BRIDGE_PID" owner || fail "row 1: the forger could not send NameOwnerChanged"
wait "$C" || fail "row 1: client failed"
python3 - "$WORK/forged.json" "$mag" "$tru" "$dec" <<'EOP' || fail "row 1: forged values went out"
import json, sys
r = json.load(open(sys.argv[1])); mag, tru, dec = map(float, sys.argv[2:5])
near = lambda a, b, t: abs((a - b + 180) % 360 - 180) <= t
bad = [v for v in r["all"].get("HDT", []) if not near(v, tru, 1.0)] + [v for v in r["all"].get("HDG", []) if not near(v, mag, 1.0)]
badvar = [v for v in r["all"].get("variation", []) if abs(v - dec) > 0.1]
print("row 1: %d HDT, %d HDG over 6 s while forging; %d headings and %d variations not magcald's (e.g. %s %s); malformed %d"
      % (len(r["all"].get("HDT", [])), len(r["all"].get("HDG", [])), len(bad), len(badvar), bad[:3], badvar[:3], r["bad_count"]))
ok = not bad and not badvar and r["bad_count"] == 0 and len(r["all"].get("HDT", [])) >= 200 and len(r["all"].get("variation", [])) >= 200
sys.exit(0 if ok else 1)
EOP
# The forged Samples and PropertiesChanged never reach the bridge's handlers (sd-bus compares the match
# rules' sender=':1.N' exactly); NameOwnerChanged's rule names the bus, which sd-bus cannot check, so the
# handler refuses it, once logged.
for what in "a Samples signal from" "a PropertiesChanged signal from"; do
    n=$(warns "ignored $what")
    [ "$n" -le 1 ] || fail "row 1: '$what' logged $n times (expected at most once)"
done
[ "$(warns 'ignored a NameOwnerChanged signal from')" = 1 ] || fail "row 1: the forged NameOwnerChanged was not refused (or logged more than once)"
log "row 1: $(grep -m1 'ignored a NameOwnerChanged signal from' "$BRIDGE_LOG" | sed 's/.*ignored/ignored/')"
[ "$(mprop StreamClients)" = "u 1" ] || fail "row 1: the bridge lost its claim ($(mprop StreamClients))"

# ---- row 2: a huge forged batch ----
rss0=$(status_kb "$BRIDGE_PID" VmRSS)
as_nobody "$FORGE" "$BUS_ADDR" "$BRIDGE_PID" big 250000 || fail "row 2: the forger could not send"
# The bus delivers 22 MB to the bridge, which sd-bus reads whole before refusing it (VmHWM shows it has
# arrived): RSS must come back (before: 7.3 -> 40.8 MB and kept). Up to 5 s for the transfer, 4 s to settle.
hwm0=$(status_kb "$BRIDGE_PID" VmHWM)
for _ in $(seq 50); do
    [ $(($(status_kb "$BRIDGE_PID" VmHWM) - hwm0)) -gt 10000 ] && break
    sleep 0.1
done
for _ in $(seq 16); do
    sleep 0.25
    rss1=$(status_kb "$BRIDGE_PID" VmRSS)
    [ $((rss1 - rss0)) -lt "${BRIDGE_RSS_GROWTH_KB:-4096}" ] && break
done
hwm=$(status_kb "$BRIDGE_PID" VmHWM)
log "row 2: 250 000 entries: VmRSS $rss0 -> $rss1 KiB, VmHWM $hwm KiB"
[ $((rss1 - rss0)) -lt "${BRIDGE_RSS_GROWTH_KB:-4096}" ] || fail "row 2: VmRSS grew by $((rss1 - rss0)) KiB"
[ "$hwm" -lt "${BRIDGE_HWM_LIMIT_KB:-65536}" ] || fail "row 2: VmHWM $hwm KiB is above ${BRIDGE_HWM_LIMIT_KB:-65536} KiB (the unit's MemoryMax=64M; BRIDGE_HWM_LIMIT_KB under ASan)"
[ $((hwm - hwm0)) -gt 10000 ] || fail "row 2: the 22 MB message never reached the bridge (VmHWM $hwm0 -> $hwm KiB): the test tested nothing"
# The stream resumes: a second of HDT at 50 Hz, within 8 tries (a sanitized bridge may still be
# decoding the 22 MB message it then drops).
for _ in 1 2 3 4 5 6 7 8; do
    python3 "$CLIENT" nmea-tcp "$TCP" 1 >"$WORK/after2.json"
    [ "$(j "$WORK/after2.json" 'd["count"].get("HDT", 0)')" -ge 30 ] && break
done
[ "$(j "$WORK/after2.json" 'd["count"].get("HDT", 0)')" -ge 30 ] || fail "row 2: no stream afterwards: $(cat "$WORK/after2.json")"

# ---- row 3: clients that never read or read 1 byte/s; one address holding many ----
t3=$(date +%s.%N)
python3 "$CLIENT" slow "$TCP" 7 >"$WORK/slow.json" || fail "row 3: client failed"
log "row 3: good client: $(j "$WORK/slow.json" 'd["count"], d["rate_hz"]')"
r=$(j "$WORK/slow.json" "d['rate_hz'].get('HDT', 0)")
python3 -c "import sys; sys.exit(0 if 45 <= $r <= 55 else 1)" || fail "row 3: the good client got HDT at $r Hz (expected 50)"
stale=$(warns "oldest unacknowledged byte")
[ "$stale" = 8 ] || fail "row 3: $stale clients dropped by backlog age (expected the 4 + 4 served hostile ones)"
peer=$(warns "max_clients_per_peer")
[ "$peer" -ge 1 ] || fail "row 3: no connection refused by max_clients_per_peer"
last_drop=$(grep "oldest unacknowledged byte" "$BRIDGE_LOG" | tail -1 | awk '{print $1" "$2}' || true)
[ -n "$last_drop" ] || last_drop=$(date -d @$((${t3%.*} + 3600)) '+%Y-%m-%d %H:%M:%S.000')   # none: "an hour"
took=$(python3 -c "import sys, datetime as d; t=d.datetime.strptime(sys.argv[1], '%Y-%m-%d %H:%M:%S.%f').timestamp(); print('%.1f' % (t - float(sys.argv[2])))" "$last_drop" "$t3")
log "row 3: 8 hostile clients dropped by backlog age, the last $took s after they connected; $(grep -m1 'oldest unacknowledged' "$BRIDGE_LOG" | sed 's/.*dropped/dropped/')"
python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= 6 else 1)" "$took" || fail "row 3: the last hostile client was dropped $took s after connecting (limit 6 s)"

# ---- row 4: garbage senders ----
c0=$(cpu_ticks "$BRIDGE_PID")
python3 "$CLIENT" garbage "$TCP" 5 >"$WORK/garbage.json" || fail "row 4: client failed"
c1=$(cpu_ticks "$BRIDGE_PID")
cpu=$(( (c1 - c0) * 100 / hz / 5 ))
log "row 4: garbage sent per client (bytes): $(j "$WORK/garbage.json" 'd["garbage_sent"]'); bridge CPU $cpu % of a core; good client $(j "$WORK/garbage.json" 'd["rate_hz"]')"
python3 - "$WORK/garbage.json" <<'EOP' || fail "row 4: a garbage sender got rid of too much, or the good client suffered"
import json, sys
d = json.load(open(sys.argv[1]))
ok = max(d["garbage_sent"]) < 16 << 20 and 45 <= d["rate_hz"].get("HDT", 0) <= 55 and d["bad_count"] == 0
sys.exit(0 if ok else 1)
EOP
[ "$cpu" -lt 30 ] || fail "row 4: the bridge used $cpu % of a core while 8 clients sent garbage"
[ "$(warns 'it is no longer read')" = 1 ] || fail "row 4: 'no longer read' logged $(warns 'it is no longer read') times (expected once)"
stop_bridge
grep -qE "8 no longer read \(input\)" "$BRIDGE_LOG" || fail "row 4: the summary does not count 8 clients no longer read: $(grep 'tcp port' "$BRIDGE_LOG")"
log "row 4/3 summary: $(grep 'tcp port' "$BRIDGE_LOG" | tail -1 | sed 's/.*tcp port/tcp port/')"

# ---- row 5: out of file descriptors ----
: >"$BRIDGE_LOG"
BRIDGE_AS=(prlimit --nofile=16 setpriv --reuid=1 --regid=1 --clear-groups)
start_bridge
wait_for 5 "the bridge's stream claim" bash -c "grep -q 'stream claimed' '$BRIDGE_LOG'"
lines0=$(wc -l <"$BRIDGE_LOG")
c0=$(cpu_ticks "$BRIDGE_PID")
python3 "$CLIENT" hold "$TCP" 5 >"$WORK/hold.json" || fail "row 5: client failed"
c1=$(cpu_ticks "$BRIDGE_PID")
cpu=$(( (c1 - c0) * 100 / hz / 5 ))
lines=$(( $(wc -l <"$BRIDGE_LOG") - lines0 ))
log "row 5: 12 connections at ulimit -n 16: $(cat "$WORK/hold.json"); bridge CPU $cpu %; $lines log lines"
grep -q "accept: Too many open files" "$BRIDGE_LOG" || fail "row 5: EMFILE was never hit (the test did not test it)"
[ "$(warns 'accept: Too many open files')" = 1 ] || fail "row 5: EMFILE logged $(warns 'accept: Too many open files') times (expected once)"
[ "$lines" -lt 40 ] || fail "row 5: $lines log lines in 5 s"
[ "$cpu" -lt 20 ] || fail "row 5: the bridge used $cpu % of a core while out of descriptors"
sleep 2.5   # the listener's rest (at most 2 s) runs out
python3 "$CLIENT" nmea-tcp "$TCP" 1.5 >"$WORK/after5.json"
[ "$(j "$WORK/after5.json" 'd["count"].get("HDT", 0)')" -ge 40 ] || fail "row 5: a new client is not served afterwards: $(cat "$WORK/after5.json")"
grep -q "accepting connections again" "$BRIDGE_LOG" || fail "row 5: no 'accepting connections again'"
log "row 5: a new client served afterwards ($(j "$WORK/after5.json" 'd["count"]'))"

# ---- row 2, the owner's side: a batch beyond the daemon's sensor limit from the name's real owner ----
stop_magcald
log "magcald stopped"
sleep 0.5
"$FORGE" "$BUS_ADDR" "$BRIDGE_PID" own-big 257 || fail "row 2: the forger (root) could not own the name"
grep -q "ignored a Samples batch with more than 256 sensors" "$BRIDGE_LOG" || fail "row 2: a batch of 257 sensors from the owner was not refused"
log "row 2: $(grep -m1 'more than 256 sensors' "$BRIDGE_LOG" | sed 's/.*ignored/ignored/')"
stop_bridge
grep -qE " [1-9][0-9]* closed at once \(out of descriptors\)" "$BRIDGE_LOG" ||
    fail "row 5: no connection was accepted and closed through the reserve descriptor: $(grep 'tcp port' "$BRIDGE_LOG")"
grep -qiE "AddressSanitizer|runtime error|terminate called|Segmentation" "$BRIDGE_LOG" && fail "crash signature in the bridge's log"
[ "$FAILS" = 0 ] || { echo "$FAILS check(s) failed" >&2; exit 1; }
log "PASS"
