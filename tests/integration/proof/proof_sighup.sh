#!/bin/bash
# SIGHUP reloads, while a client streams every sample (proof_load_client, 1 streamer):
#   - invalid configs (a gain out of range, binary garbage as magcald.conf, sensors.d removed, a duplicate
#     sensor) are each refused with a log line naming the problem; the running config stays (s02's
#     Device unchanged, 12 sensors)
#   - 20 SIGHUPs within a second with the unchanged valid config: nothing changes, daemon alive
#   - a valid change (s11 enabled = false) is applied: s11 "disabled", the other eleven untouched
#   - across all of it the stream was never dropped: the client's largest gap between consecutive
#     batches stays <= 250 ms (a 20 ms grid; late cycles on a loaded machine are allowed), and the
#     unchanged sensors missed no deadline attributable to the daemon (deadline_verdict, harness.sh)
source "$(dirname "$0")/harness.sh"
start_bus
write_config
start_magcald
note_realtime
dev02=$(sprop s02 Device)
good="$WORK/good"
cp -r "$CONF" "$good"
declare -A m0 l0
for s in $(sensor_names); do m0[$s]=$(missed "$s"); l0[$s]=$(late "$s"); done
"$LOAD_CLIENT" --address "$BUS_ADDR" --streamers 1 --seconds 14 >"$WORK/stream.json" 2>"$WORK/stream.err" &
STREAM=$!
sleep 2
hup_expect_refused() {   # WHAT PATTERN
    local before after
    before=$(grep -c "reload refused" "$LOG" || true)
    kill -HUP "$MAGCALD_PID"
    wait_for 5 "refusal logged for: $1" bash -c "[ \$(grep -c 'reload refused' '$LOG') -gt $before ]"
    tail -n 20 "$LOG" | grep "reload refused" | grep -qE "$2" || fail "$1: refusal does not name the problem /$2/: $(tail -n 5 "$LOG")"
    [ "$(sprop s02 Device)" = "$dev02" ] || fail "$1: running config changed (s02 Device $(sprop s02 Device))"
    [ "$(mprop Sensors | awk '{print $2}')" = 12 ] || fail "$1: sensors changed: $(mprop Sensors)"
    log "refused as expected: $1: $(grep 'reload refused' "$LOG" | tail -n 2 | head -n 1 | sed 's/.*reload refused: //')"
    rm -rf "$CONF"; cp -r "$good" "$CONF"
}
sed -i 's/^gain = .*/gain = 9/' "$CONF/sensors.d/s02.conf"
hup_expect_refused "gain 9" "s02.conf:[0-9]+: gain"
head -c 3000 /dev/urandom >"$CONF/magcald.conf"; printf 'x\0y' >>"$CONF/magcald.conf"
hup_expect_refused "binary magcald.conf" "magcald.conf"
rm -rf "$CONF/sensors.d"
hup_expect_refused "sensors.d removed" "sensors.d"
sed 's/"s00"/"s05"/' "$CONF/sensors.d/s00.conf" >"$CONF/sensors.d/s00.conf.new" && mv "$CONF/sensors.d/s00.conf.new" "$CONF/sensors.d/s00.conf"
hup_expect_refused "two sensors named s05" "s05"

for _ in $(seq 20); do kill -HUP "$MAGCALD_PID"; sleep 0.05; done
sleep 1
alive
[ "$(mprop Sensors | awk '{print $2}')" = 12 ] || fail "HUP storm changed the sensors"
log "20 SIGHUPs in ~1 s with an unchanged config: alive, 12 sensors"

sed -i 's/^enabled = .*/enabled = false/' "$CONF/sensors.d/s11.conf"
kill -HUP "$MAGCALD_PID"
disabled() { [ "$(state s11)" = disabled ]; }
wait_for 5 "s11 disabled after a valid reload" disabled
grep -q "reload: configuration applied" "$LOG" || fail "no 'configuration applied' log line"
log "valid reload applied: s11 $(state s11), s00 $(state s00)"
wait "$STREAM" || fail "stream client failed: $(cat "$WORK/stream.err")"
log "stream across the reloads: $(cat "$WORK/stream.json")"
python3 - "$WORK/stream.json" <<'PY' || fail "the stream dropped batches across the reloads"
import json, sys
r = json.load(open(sys.argv[1]))
sys.exit(0 if r["signals_min"] > 400 and r["max_gap_ms"] <= 250 else 1)
PY
md_all=""
read -r cc cm _ < <(canary_of "$WORK/stream.json")
for s in $(sensor_names); do
    [ "$s" = s11 ] && continue
    md=$(( $(missed "$s") - m0[$s] )); lw=$(( $(late "$s") - l0[$s] ))
    md_all="$md_all $md/$lw"
    deadline_verdict "$s across the reloads" "$md" "$lw" "$cm"
done
log "stream never dropped; missed deadlines/late wake-ups of the eleven unchanged sensors:$md_all (canary: $cm of $cc)"
stop_magcald
log "PASS"
