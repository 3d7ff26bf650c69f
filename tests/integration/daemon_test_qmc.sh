#!/bin/bash
# A QMC5883L beside three HMC5843s (tests/data/emulation/qmc-mixed.toml), all calibrated by one sweep
# of the real magcald on emulated hardware:
#   - the sensors.d files give the QMC5883L as chip = "qmc5883l" with range_gauss and oversampling
#   - `magcalctl calibrate --accept` accepts all 4; every verdict is good and every State ok
#   - known answer: each recovered calibration matches the emulation's truth, |b − b_true| <= 0.3 µT and
#     ‖ΔC‖_F/‖C‖_F <= 0.5 % (daemon_truth_check), the QMC5883L's strong distortion included
export EMULATION="$SOURCE_DIR/tests/data/emulation/qmc-mixed.toml"
source "$(dirname "$0")/daemon_harness.sh"
: "${TRUTH_CHECK:?}"

start_bus
write_config
rm -f "$CONF"/sensors.d/*.conf
for i in 0 1 2; do
    cat >"$CONF/sensors.d/h0$i.conf" <<EOC
device = "/dev/i2c-1"
mux = { address = 0x70, channel = $i }
chip = "hmc5843"
gain = 1
rate_hz = 50
mounting_rpy_deg = [0, 0, $((i * 90))]
EOC
done
cat >"$CONF/sensors.d/q03.conf" <<EOC
device = "/dev/i2c-1"
mux = { address = 0x70, channel = 3 }
chip = "qmc5883l"
range_gauss = 2
oversampling = 512
rate_hz = 50
mounting_rpy_deg = [0, 0, 270]
EOC
"$MAGCALD" --check-config --config "$CONF" || fail "--check-config refused the QMC5883L configuration"
start_magcald
sleep 2   # probed (identified and configured) by now; idle until the sweep
[ "$(sprop q03 State)" != 's "faulted"' ] || fail "q03 faulted: $(sprop q03 FaultReason)"

rc=0
"$MAGCALCTL" --bus "$BUS_ADDR" calibrate --accept --json --timeout 110 >"$WORK/calibrate.json" 2>"$WORK/calibrate.err" || rc=$?
[ $rc -eq 0 ] || fail "magcalctl calibrate --accept exited $rc: $(cat "$WORK/calibrate.err") $(cat "$WORK/calibrate.json")"
grep -q '"outcome": "accepted 4 of 4 sensor(s)"' "$WORK/calibrate.json" || fail "calibrate did not accept all 4: $(grep outcome "$WORK/calibrate.json")"
log "magcalctl calibrate: $(grep -E '"(outcome|elapsed_s)"' "$WORK/calibrate.json" | tr -d '\n')"
for s in h00 h01 h02 q03; do
    v=$(sprop "$s" Verdict)
    [ "$v" = 's "good"' ] || fail "$s: verdict $v (reasons: $(sprop "$s" Reasons))"
    st=$(sprop "$s" State)
    [ "$st" = 's "ok"' ] || fail "$s: State $st after accept"
done
dump_calibrations "$WORK/cal.txt"
"$TRUTH_CHECK" --compare "$EMULATION" "$WORK/cal.txt" 0.3 0.005 || fail "recovered calibrations do not match the truth"
stop_magcald
log "PASS"
