#!/bin/bash
# The Samples signal and the stream claim, seen by dbus-monitor (not our code) and by magcalctl:
#   - while `magcalctl watch` runs, StreamClients is 1 and dbus-monitor sees one Samples signal per acquisition
#     cycle (>= 90 % of them with all 12 sensors, about 50/s); when watch ends, StreamClients is 0 again
#   - watch --json reports all 12 sensors with a finite raw field
#   - `magcalctl record s00 s01 --seconds 3` writes two CSVs with ~150 rows each (50 Hz), readable by `fit`
#   - PropertiesChanged of a sensor (with Field) arrives at the low rate (2 Hz: 4..14 signals in ~5.5 s)
#   - `magcalctl status --json` lists the 12 sensors
#   - `magcalctl calibrate`: Ctrl-C cancels the sweep (exit 130), --timeout cancels it (exit 1); errors of
#     cancel/reset are one line on stderr with exit 1
source "$(dirname "$0")/daemon_harness.sh"
: "${MAGCALCTL:?}"
ctl() { "$MAGCALCTL" --bus "$BUS_ADDR" "$@"; }

start_bus
write_config
start_magcald

dbus-monitor --address "$BUS_ADDR" "type='signal',interface='$MIFACE',member='Samples'" >"$WORK/monitor.txt" 2>&1 &
MON=$!
dbus-monitor --address "$BUS_ADDR" "type='signal',interface='org.freedesktop.DBus.Properties',member='PropertiesChanged',path='$MPATH/sensors/s00'" >"$WORK/props.txt" 2>&1 &
MON2=$!
sleep 0.5
ctl watch --json --rate 2 --seconds 5 >"$WORK/watch.jsonl" 2>"$WORK/watch.err" &
WATCH=$!
claimed() { [ "$(mprop StreamClients)" = "u 1" ]; }
wait_for 5 "StreamClients 1 while watch runs" claimed
wait "$WATCH" || fail "magcalctl watch failed: $(cat "$WORK/watch.err")"
released() { [ "$(mprop StreamClients)" = "u 0" ]; }
wait_for 5 "StreamClients 0 after watch" released
kill "$MON" "$MON2"
wait "$MON" "$MON2" 2>/dev/null || true
changes=$(grep -c "member=PropertiesChanged" "$WORK/props.txt" || true)
[ "$changes" -ge 4 ] && [ "$changes" -le 14 ] || fail "s00 sent $changes PropertiesChanged in ~5.5 s (expected 2 Hz: 4..14)"
grep -q 'string "Field"' "$WORK/props.txt" || fail "PropertiesChanged of s00 never carried Field"
log "s00 PropertiesChanged: $changes in ~5.5 s (low rate, with Field)"

signals=$(grep -c "member=Samples" "$WORK/monitor.txt" || true)
[ "$signals" -gt 20 ] || fail "dbus-monitor saw only $signals Samples signals in 5 s"
# entries per signal: one per sensor read in that cycle (all twelve at 50 Hz once the chips run)
full=$(awk '/member=Samples/ { if (n != "") c[n]++; n = 0 } /string "s[0-9][0-9]"/ { n++ }
            END { if (n != "") c[n]++; for (k in c) t += c[k]; printf "%d", 100 * c[12] / t }' "$WORK/monitor.txt")
[ "$full" -ge 90 ] || fail "only $full % of the Samples signals carry all 12 sensors (one signal per cycle expected)"
log "dbus-monitor: $signals Samples signals (~$((signals / 5))/s), $full % with all 12 sensors"
# The wire layout (the XML's t a(st(ddd)(ddd)du) d d d), as dbus-monitor decodes the second signal: the
# daemon builds it with sd-bus directly, so nothing in our code checks it against the XML but this.
layout=$(awk '/member=Samples/ { k++; next } k == 2 && NF { printf "%s ", $1 } k > 2 { exit }' "$WORK/monitor.txt")
entry="struct string uint64 struct double double double } struct double double double } double uint32 } "   # first words of the lines
[[ "$layout" =~ ^"uint64 array "("$entry")+"] double double double "$ ]] || fail "Samples signal layout: $layout"
log "Samples layout: t a(st(ddd)(ddd)du) d d d"

last=$(tail -n 1 "$WORK/watch.jsonl")
n=$(grep -oE '"name":"s[0-9]+"' <<<"$last" | wc -l)
[ "$n" = 12 ] || fail "watch --json shows $n sensors: $last"
grep -q '"raw_uT":\[null' <<<"$last" && fail "watch --json has a sensor without a raw field: $last"
log "watch --json: 12 sensors, $(wc -l <"$WORK/watch.jsonl") refreshes"

ctl record s00 s01 --seconds 3 --out "$WORK/rec.csv" || fail "magcalctl record failed"
for s in s00 s01; do
    rows=$(grep -cE '^[0-9]' "$WORK/rec-$s.csv")
    [ "$rows" -ge 100 ] && [ "$rows" -le 200 ] || fail "rec-$s.csv has $rows rows, expected ~150 (50 Hz x 3 s)"
    log "record: rec-$s.csv $rows rows"
done
ctl fit --json "$WORK/rec-s00.csv" >"$WORK/fit.json" 2>&1 || [ $? -eq 3 ] || fail "magcalctl fit cannot read the recording: $(cat "$WORK/fit.json")"
grep -q '"samples"' "$WORK/fit.json" || fail "fit output: $(cat "$WORK/fit.json")"

[ "$(ctl status --json | grep -c '"state"')" = 12 ] || fail "status --json does not list 12 sensors"
ctl status >/dev/null || fail "magcalctl status failed"

# calibrate: Ctrl-C cancels the sweep (exit 130); --timeout cancels it too (exit 1, one line on stderr)
"$MAGCALCTL" --bus "$BUS_ADDR" calibrate s02 >"$WORK/cal-int.txt" 2>&1 &   # not through ctl(): $! must be magcalctl
CAL=$!
collecting() { [ "$(mprop CalibrationState)" = 's "collecting"' ]; }
wait_for 5 "sweep collecting" collecting
kill -INT "$CAL"
rc=0
wait "$CAL" || rc=$?
[ $rc -eq 130 ] || fail "calibrate after Ctrl-C exited $rc (expected 130): $(cat "$WORK/cal-int.txt")"
[ "$(mprop CalibrationState)" = 's "cancelled"' ] || fail "Ctrl-C did not cancel the sweep: $(mprop CalibrationState)"
rc=0
err=$(ctl calibrate s02 --timeout 2 2>&1 >/dev/null) || rc=$?
[ $rc -eq 1 ] && [ "$(wc -l <<<"$err")" = 1 ] || fail "calibrate --timeout 2: exit $rc, stderr: $err"
[ "$(mprop CalibrationState)" = 's "cancelled"' ] || fail "--timeout did not cancel the sweep"
rc=0
err=$(ctl cancel 2>&1) || rc=$?
[ $rc -eq 1 ] && grep -q '^magcalctl cancel: .*NotRunning' <<<"$err" || fail "cancel without a sweep: exit $rc, $err"
rc=0
err=$(ctl reset nosuch 2>&1) || rc=$?
[ $rc -eq 1 ] && grep -q "no sensor named nosuch" <<<"$err" || fail "reset nosuch: exit $rc, $err"
log "calibrate: Ctrl-C -> 130 + cancelled, --timeout -> 1 + cancelled; cancel/reset errors are one line, exit 1"
stop_magcald
log "PASS"
