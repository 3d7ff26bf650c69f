#!/bin/bash
# The real magcald on an SMBus-only adapter (tests/data/emulation/smbus-noisy.toml: bus.adapter = "smbus", as
# the kernel's i2c-stub or a PC SMBus controller: no I2C_RDWR). It once refused the bus ("an SMBus-only
# adapter: combined I2C transfers (I2C_RDWR) are not supported"). Known answers: an HMC5843 behind a
# TCA9548A (0x70 channel 3) and a QMC5883L on the bus both read, and on the still, level, noise-free
# platform (noise σ 0.05 µT) each RawField is h + b of the emulation within 0.3 µT: hmc (16.70, 4.20, 49.80), qmc (15.20,
# 6.50, 53.60).
export EMULATION="$SOURCE_DIR/tests/data/emulation/smbus-noisy.toml"
source "$(dirname "$0")/daemon_harness.sh"

start_bus
write_config
rm -f "$CONF"/sensors.d/*.conf
cat >"$CONF/sensors.d/hmc.conf" <<EOC
device = "/dev/i2c-2"
mux = { address = 0x70, channel = 3 }
chip = "hmc5843"
gain = 1
rate_hz = 50
always_on = true
EOC
cat >"$CONF/sensors.d/qmc.conf" <<EOC
device = "/dev/i2c-2"
chip = "qmc5883l"
range_gauss = 2
rate_hz = 50
always_on = true
EOC
"$MAGCALD" --check-config --config "$CONF" || fail "--check-config refused the configuration"
start_magcald
check() {   # SENSOR X Y Z
    local v
    v=$(sprop "$1" RawField)
    [[ "$v" =~ ^\(ddd\)\ -?[0-9.]+\ -?[0-9.]+\ -?[0-9.]+$ ]] || return 1   # NaN until a sample is read
    awk -v v="$v" -v x="$2" -v y="$3" -v z="$4" 'BEGIN { split(v, a, " ");
        exit ((a[2] - x)^2 <= 0.09 && (a[3] - y)^2 <= 0.09 && (a[4] - z)^2 <= 0.09) ? 0 : 1 }'
}
wait_for 10 "hmc reads h + b" check hmc 16.70 4.20 49.80
wait_for 10 "qmc reads h + b" check qmc 15.20 6.50 53.60
for s in hmc qmc; do
    st=$(sprop "$s" State)
    [ "$st" != 's "faulted"' ] || fail "$s faulted: $(sprop "$s" FaultReason)"
    log "$s: State $st, RawField $(sprop "$s" RawField), samples $(sprop "$s" SampleCount)"
done
! grep -q "SMBus-only\|I2C_RDWR" "$LOG" || fail "the log complains about the adapter: $(grep -m1 'SMBus-only\|I2C_RDWR' "$LOG")"
stop_magcald
log "PASS"
