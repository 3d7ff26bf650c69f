#!/bin/bash
# The stock i2c-tools against the emulated hardware (LD_PRELOAD library). Each case is one ctest;
# every command is a separate process, so the mux selection and the chip registers must persist in
# the shared state between them. Usage: i2c_tools_test.sh CASE PRELOAD EMULATION WORKDIR
set -euo pipefail
case_name=$1 preload=$2 emulation=$3 work=$4
mkdir -p "$work"
export MAGCALD_EMULATION="$emulation"
export MAGCALD_EMULATION_STATE="$work/state-$case_name"
rm -f "$MAGCALD_EMULATION_STATE"   # a fresh emulated world: muxes deselected, t = 0
run() { LD_PRELOAD="$preload" "$@"; }
fail() { echo "FAIL: $*" >&2; exit 1; }
expect_eq() { [ "$1" = "$2" ] || fail "$3: expected '$2', got '$1'"; }

case $case_name in
detect)
    # Known answer: the two muxes of bus 1 at 0x70/0x71 and nothing else while no channel is selected;
    # with 0x71 channel 2 selected, also the HMC5843 at 0x1e.
    out=$(run i2cdetect -y 1)
    echo "$out"
    grep -q '^70: 70 71 -- ' <<<"$out" || fail "muxes not shown"
    [ "$(grep -o ' 1e' <<<"$out" | wc -l)" = 0 ] || fail "0x1e visible with no channel selected"
    run i2cset -y 1 0x71 0x04
    out=$(run i2cdetect -y 1)
    grep -q '^10: -- -- -- -- -- -- -- -- -- -- -- -- -- -- 1e --' <<<"$out" || fail "0x1e not shown behind 0x71 ch 2: $out"
    ;;
get_after_set)
    # i2cset in one process selects 0x70 channel 5; i2cget in the next reads "H43" (0x48 0x34 0x33).
    if run i2cget -y 1 0x1e 0x0a 2>/dev/null; then fail "0x1e answered before any channel was selected"; fi
    run i2cset -y 1 0x70 0x20
    expect_eq "$(run i2cget -y 1 0x70)" 0x20 "mux control read back"
    expect_eq "$(run i2cget -y 1 0x1e 0x0a)" 0x48 "ident A"
    expect_eq "$(run i2cget -y 1 0x1e 0x0b)" 0x34 "ident B"
    expect_eq "$(run i2cget -y 1 0x1e 0x0a i 3)" "0x48 0x34 0x33" "ident block"
    run i2cset -y 1 0x70 0x00
    if run i2cget -y 1 0x1e 0x0a 2>/dev/null; then fail "0x1e answered after deselect"; fi
    ;;
transfer_burst)
    # single.toml: one ideal sensor on bus 1, still, level: X = 213, Y = 53, Z = 688 counts at gain 1
    # (= 0x00d5, 0x0035, 0x02b0). The mode write in one process starts continuous measurements that
    # the next processes read, in platform time.
    run i2cset -y 1 0x1e 0x00 0x18        # CRA: 50 Hz
    run i2cset -y 1 0x1e 0x02 0x00        # MR: continuous
    expect_eq "$(run i2cget -y 1 0x1e 0x02)" 0x00 "mode register persisted"
    sleep 0.1
    expect_eq "$(run i2ctransfer -y 1 w1@0x1e 0x03 r6)" "0x00 0xd5 0x00 0x35 0x02 0xb0" "data burst"
    # Self test (positive bias, gain 1): +715 = 0x02cb on every axis.
    run i2cset -y 1 0x1e 0x00 0x19
    sleep 0.1
    expect_eq "$(run i2ctransfer -y 1 w1@0x1e 0x03 r6)" "0x02 0xcb 0x02 0xcb 0x02 0xcb" "positive bias"
    ;;
qmc5883l)
    # qmc-single.toml: one ideal QMC5883L at 0x0d on bus 1, still and level. Chip ID 0xff; control 1
    # = 0x05 (OSR 512, 2 G, 50 Hz, continuous) written in one process starts the conversions the next
    # processes read: X, Y, Z = 1968, 492, 6348 counts, little-endian.
    out=$(run i2cdetect -y 1)
    grep -q '^00: .* 0d ' <<<"$out" || fail "0x0d not shown: $out"
    expect_eq "$(run i2cget -y 1 0x0d 0x0d)" 0xff "chip ID"
    expect_eq "$(run i2cget -y 1 0x0d 0x09)" 0x00 "control 1 at power-on (standby)"
    run i2cset -y 1 0x0d 0x0b 0x01        # SET/RESET period, as the datasheet recommends
    run i2cset -y 1 0x0d 0x09 0x05        # continuous, 50 Hz, 2 G, OSR 512
    expect_eq "$(run i2cget -y 1 0x0d 0x09)" 0x05 "control 1 persisted"
    sleep 0.1
    expect_eq "$(run i2ctransfer -y 1 w1@0x0d 0x00 r6)" "0xb0 0x07 0xec 0x01 0xcc 0x18" "data burst"
    sleep 0.1                             # several conversions, none read: DRDY and DOR
    expect_eq "$(run i2cget -y 1 0x0d 0x06)" 0x05 "status DRDY | DOR"
    out=$(run i2cdump -y 1 0x0d b)
    echo "$out" | head -3
    grep -q '^00: b0 07 ec 01 cc 18 .. c4 09 05 00 01 00 ff 00 00' <<<"$out" || fail "i2cdump row 00: $out"
    run i2cset -y 1 0x0d 0x0a 0x80        # SOFT_RST: every register back to its default
    expect_eq "$(run i2cget -y 1 0x0d 0x09)" 0x00 "control 1 after soft reset"
    expect_eq "$(run i2cget -y 1 0x0d 0x0b)" 0x00 "SET/RESET after soft reset"
    ;;
nack_eremoteio)
    # A NACK reported the Raspberry Pi way (EREMOTEIO) still fails the tool; errno text differs.
    out=$(MAGCALD_EMULATION_NACK=EREMOTEIO run i2ctransfer -y 1 w1@0x1e 0x03 r6 2>&1) && fail "no NACK with nothing selected"
    grep -q 'Remote I/O error' <<<"$out" || fail "expected EREMOTEIO: $out"
    out=$(run i2ctransfer -y 1 w1@0x1e 0x03 r6 2>&1) && fail "no NACK"
    grep -q 'No such device or address' <<<"$out" || fail "expected ENXIO: $out"
    ;;
fortify_open)
    prog=$5
    nm -D "$prog" | grep -q '__open_2' || fail "$prog does not call __open_2 (fortify not in effect)"
    nm -D "$prog" | grep -q '__openat_2' || fail "$prog does not call __openat_2"
    run "$prog"
    ;;
truth_log)
    # platform.truth_log: each process appends a row after its transactions (≥ 20 ms apart); the
    # header once. Known answer: header + one row per i2cget, time increasing (the first may be 0.0000), yaw = 90°/s · t.
    sed -e "s|^field_ned_uT|truth_log = \"$work/truth.csv\"\nfield_ned_uT|" -e 's|^trajectory = "still"|trajectory = "yaw"\nrate_dps = 90|' \
        "$emulation" >"$work/truth.toml"
    rm -f "$work/truth.csv"
    export MAGCALD_EMULATION="$work/truth.toml"
    run i2cget -y 1 0x1e 0x0a >/dev/null
    sleep 0.1
    run i2cget -y 1 0x1e 0x0a >/dev/null
    [ "$(wc -l <"$work/truth.csv")" = 3 ] || fail "expected header + 2 rows: $(cat "$work/truth.csv")"
    head -1 "$work/truth.csv" | grep -q '^t_s,roll_deg,pitch_deg,yaw_deg,' || fail "header"
    awk -F, 'BEGIN { prev = -1 } NR > 1 { if ($1 <= prev) bad = 1; prev = $1; d = $4 - 90 * $1; if (d < -0.01 || d > 0.01) bad = 1 }
             END { exit bad }' "$work/truth.csv" || fail "rows: $(cat "$work/truth.csv")"
    ;;
no_emulation)
    # Without the preload variable the tools see no /dev/i2c-1 here (the machine has no I2C).
    out=$(MAGCALD_EMULATION= run i2cget -y 1 0x1e 0x0a 2>&1) && fail "a bus answered without emulation"
    grep -q "Could not open file" <<<"$out" || fail "unexpected: $out"
    ;;
*) fail "unknown case $case_name" ;;
esac
echo "ok: $case_name"
