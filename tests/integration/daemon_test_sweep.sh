#!/bin/bash
# A calibration sweep of all twelve emulated sensors (paper platform, screw configuration), run with
# `magcalctl calibrate --accept --json` and checked with busctl:
#   - the sweep ends by itself before its timeout and magcalctl accepts all 12 (exit 0)
#   - every sensor's verdict is good and its State ok
#   - known answer: each recovered calibration matches the emulation's truth: |b − b_true| <= 0.3 µT and
#     ‖C − sqrtm((A·Aᵀ)⁻¹)‖_F / ‖C_true‖_F <= 0.5 % (daemon_truth_check, values read with busctl)
#   - the accepted calibrations survive a restart: after SIGTERM (exit 0) and a new start, Bias and
#     Correction are bit-identical and every sensor is ok; History lists the stored calibration
source "$(dirname "$0")/daemon_harness.sh"
# The paper platform's sweep at twice its rate (120 °/s): the sphere is covered in ~27 s instead of ~49 s,
# and the fits are as good (worst |db| 0.132 vs 0.137 µT, dC/C 0.20 vs 0.28 % against tol 0.3 µT / 0.5 %).
sed 's/^rate_dps = 60$/rate_dps = 120/' "$EMULATION" >"$WORK/platform.toml"
grep -q '^rate_dps = 120$' "$WORK/platform.toml" || fail "no sweep rate of 60 to double in $EMULATION"
EMULATION="$WORK/platform.toml"
: "${TRUTH_CHECK:?}"

start_bus
write_config
start_magcald
rc=0
"$MAGCALCTL" --bus "$BUS_ADDR" calibrate --accept --json --timeout 110 >"$WORK/calibrate.json" 2>"$WORK/calibrate.err" || rc=$?
[ $rc -eq 0 ] || fail "magcalctl calibrate --accept exited $rc: $(cat "$WORK/calibrate.err") $(cat "$WORK/calibrate.json")"
grep -q '"outcome": "accepted 12 of 12 sensor(s)"' "$WORK/calibrate.json" || fail "calibrate did not accept all 12: $(grep outcome "$WORK/calibrate.json")"
log "magcalctl calibrate: $(grep -E '"(outcome|elapsed_s)"' "$WORK/calibrate.json" | tr -d '\n')"

for s in $(sensor_names); do
    v=$(sprop "$s" Verdict)
    [ "$v" = 's "good"' ] || fail "$s: verdict $v (reasons: $(sprop "$s" Reasons))"
    st=$(sprop "$s" State)
    [ "$st" = 's "ok"' ] || fail "$s: State $st after accept"
done
log "12 verdicts good, 12 sensors ok"

dump_calibrations "$WORK/cal1.txt"
"$TRUTH_CHECK" --compare "$EMULATION" "$WORK/cal1.txt" 0.3 0.005 || fail "recovered calibrations do not match the truth"

for s in $(sensor_names); do
    [ -s "$STATE/$s.json" ] || fail "no stored calibration file $STATE/$s.json"
done

stop_magcald
log "restarting magcald"
start_magcald
dump_calibrations "$WORK/cal2.txt"
cmp -s "$WORK/cal1.txt" "$WORK/cal2.txt" || fail "calibrations changed across the restart: $(diff "$WORK/cal1.txt" "$WORK/cal2.txt")"
for s in $(sensor_names); do
    st=$(sprop "$s" State)
    [ "$st" = 's "ok"' ] || fail "$s: State $st after restart"
done
hist=$("${BUSCTL[@]}" call $NAME $MPATH/sensors/s00 $SIFACE History)
grep -q bias <<<"$hist" || fail "History of s00 shows no calibration: $hist"
hist=$("$MAGCALCTL" --bus "$BUS_ADDR" history s00)
grep -q '^current .*good' <<<"$hist" || fail "magcalctl history s00: $hist"
"$MAGCALCTL" --bus "$BUS_ADDR" export --format json >"$WORK/export.json" || fail "magcalctl export failed"
[ "$(grep -c '"sensor"' "$WORK/export.json")" = 12 ] || fail "export has not 12 calibrations: $(head -c 400 "$WORK/export.json")"
log "12 calibrations identical after the restart"
stop_magcald
log "PASS"
