#!/bin/bash
# Runs INSIDE the VM of scripts/test-vm.sh (magcald-vm-test.service, root, after multi-user.target), never
# on a build machine: it drives systemd, udev and kernel modules. The share (/mnt/share) holds the
# packages (debs/), this script, an optional --exec file (exec) and results/, where every check is one
# line of results/checks ("PASS name: detail" / "FAIL name: detail") and timings go to results/timings.
# The same disk boots twice; /var/lib/magcald-vm-test/boots counts the boots.
#
# Boot 1: dpkg -i of magcald and magcald-emulation; i2c-stub with chips at 0x0d, 0x1e, 0x1f, 0x70 (loaded
# at every boot from then on); magcald-stub-feeder (a transient unit) plays the emulated chips of
# /usr/share/magcald-emulation/i2c-stub.toml into them; the kernel's hmc5843 IIO driver binds at 0x1f.
# magcald reads a HMC5883L behind the TCA9548A at 0x70 and the QMC5883L at 0x0d through its own I2C
# backend, and the HMC5843 through IIO. Checks:
#   - with only sensors.d written (the package's magcald.conf, or the defaults without one) `systemctl
#     start magcald` starts (no restart loop);
#   - every sensor reads a field of the model's size (the IIO one too: its kernel scale is 100x small);
#   - [--exec FILE here: run as root, output and status to results/exec.out, exec.rc]
#   - magcalctl status; magcalctl calibrate --accept as root on the system bus (every sensor then "ok"),
#     with no restart of magcald meanwhile (a fit holding the loop past WatchdogSec had it killed);
#   - as nobody: reads allowed, every state-changing method denied; as a member of group magcal: start
#     and cancel a sweep allowed;
#   - Manager1.AcceptLearned, SetCourseReference and SetLoad: root and a member of magcal allowed (AcceptLearned with
#     nothing learned: org.magcald.Error.NotRunning; the course recorded in CourseReference), nobody gets
#     org.freedesktop.DBus.Error.AccessDenied (and nothing recorded);
#   - systemctl reload applies a changed rate_hz (Sensor1.RateHz, same MainPID);
#   - systemctl kill -s SIGKILL: restarted by Restart=, every calibration in force again;
#   - a SIGSTOPped daemon: killed by the watchdog (WatchdogSec) and restarted;
#   - systemd-analyze security magcald: exposure at most 2.5 ("OK");
#   - journalctl -u magcald: no permission errors.
# Boot 2 (the same disk): the calibrations are in force after the reboot (the same biases); magcald-bridge
# under its own unit serves HDT that the VM's gpsd reports as ATT; apt-get remove keeps /var/lib/magcald,
# purge removes it.
set -uo pipefail
SHARE=/mnt/share
R=$SHARE/results
ST=/var/lib/magcald-vm-test
mkdir -p "$ST" "$R"
BOOT=$(($(cat "$ST/boots" 2>/dev/null || echo 0) + 1))
echo "$BOOT" >"$ST/boots"
sync
touch "$R/boot-$BOOT.started"
echo "boot $BOOT: kernel start to test unit $(cut -d' ' -f1 /proc/uptime) s" >>"$R/timings"
T0=$SECONDS
log() { printf '[boot %d %4ds] %s\n' "$BOOT" "$((SECONDS - T0))" "$*"; }
pass() { log "PASS $*"; echo "PASS $*" >>"$R/checks"; }
fail() { log "FAIL $*"; echo "FAIL $*" >>"$R/checks"; }
finish() {
    log "done"
    { systemd-analyze time; systemd-analyze blame --no-pager | head -12; } >"$R/boot-$BOOT.analyze" 2>&1
    journalctl -b --no-pager -o short-monotonic >"$R/journal-$BOOT.txt" 2>&1
    touch "$R/boot-$BOOT.done"
    sync
    exit 0
}
# until SECONDS CMD...: retry CMD every 0.5 s until it succeeds or SECONDS pass
until_ok() { local end=$((SECONDS + $1)); shift; until "$@" >/dev/null 2>&1; do [ $SECONDS -lt $end ] || return 1; sleep 0.5; done; }

FEEDER=/usr/libexec/magcald-emulation/magcald-stub-feeder
STUB_ADDRS=0x0d,0x1e,0x1f,0x70
OBJ=/org/magcald/Magcald1
status_json() { magcalctl status --json 2>/dev/null; }

all_states_are() {   # all_states_are STATE...: every sensor in one of these states
    local s states
    states=$(status_json | jq -r '.sensors[].state' | sort -u) || return 1
    [ -n "$states" ] || return 1
    for s in $states; do [[ " $* " == *" $s "* ]] || return 1; done
}
all_calibrated() { [ "$(status_json | jq '[.sensors[] | select(.state == "ok" and .calibration_age_s != null)] | length')" = 3 ]; }
main_pid() { systemctl show -p MainPID --value magcald; }
biases() { status_json | jq -c '[.sensors[] | {name, bias_uT}] | sort_by(.name)'; }

# ---- the stub, the feeder and the IIO driver (both boots) ----------------------------------------------
setup_stub() {   # setup_stub START_AT: modules, feeder (trajectory START_AT s in), hmc5843 IIO at 0x1f
    modprobe i2c-dev
    lsmod | grep -q '^i2c_stub' || modprobe i2c-stub chip_addr=$STUB_ADDRS
    BUS=""
    for a in /sys/class/i2c-adapter/i2c-*; do
        [ "$(cat "$a/name")" = "SMBus stub driver" ] && BUS=${a##*/i2c-}
    done
    [ -n "$BUS" ] || { fail "i2c-stub: no adapter named 'SMBus stub driver'"; return 1; }
    DEV=/dev/i2c-$BUS
    systemctl reset-failed magcald-stub-feeder 2>/dev/null
    systemd-run --quiet --unit=magcald-stub-feeder --property=Restart=on-failure \
        "$FEEDER" --device "$DEV" --start-at "$1" --tick-hz 100 || { fail "magcald-stub-feeder: systemd-run failed"; return 1; }
    if ! until_ok 20 sh -c "[ \"\$(i2cget -f -y $BUS 0x1f 0x0a)\" = 0x48 ] && [ \"\$(i2cget -f -y $BUS 0x0d 0x0d)\" = 0xff ]"; then
        fail "magcald-stub-feeder: the stub chips never showed their IDs: $(journalctl -u magcald-stub-feeder -b -o cat | tail -3)"
        return 1
    fi
    if [ ! -e "/sys/bus/i2c/devices/$BUS-001f" ]; then
        echo hmc5843 0x1f >"/sys/bus/i2c/devices/i2c-$BUS/new_device"
    fi
    IIO=""
    local end=$((SECONDS + 20))
    while [ -z "$IIO" ] && [ $SECONDS -lt $end ]; do
        for d in /sys/bus/iio/devices/iio:device*; do
            [ "$(cat "$d/name" 2>/dev/null)" = hmc5843 ] && IIO=$d
        done
        [ -n "$IIO" ] || sleep 0.5
    done
    [ -n "$IIO" ] || { fail "hmc5843 IIO: no iio:device named hmc5843 after new_device at 0x1f: $(dmesg | tail -3)"; return 1; }
    log "stub on $DEV, feeder running ($(journalctl -u magcald-stub-feeder -b -o cat | grep -m1 "^magcald-stub-feeder:")), IIO $IIO (scale $(cat "$IIO/in_magn_scale"))"
}

write_sensors() {
    mkdir -p /etc/magcald/sensors.d
    cat >/etc/magcald/sensors.d/hmc.conf <<EOF
# HMC5883L behind the TCA9548A at 0x70, channel 0 (i2c-stub: magcald-stub-feeder plays it)
device = "$DEV"
mux = { address = 0x70, channel = 0 }
chip = "hmc5883l"
address = 0x1e
rate_hz = 30
EOF
    cat >/etc/magcald/sensors.d/qmc.conf <<EOF
# QMC5883L directly on the bus at 0x0d
device = "$DEV"
chip = "qmc5883l"
address = 0x0d
rate_hz = 50
EOF
    cat >/etc/magcald/sensors.d/iio.conf <<EOF
# HMC5843 at 0x1f, owned by the kernel's hmc5843 IIO driver
backend = "iio"
iio_device = "$IIO"
rate_hz = 20
EOF
}

write_magcald_conf() {   # where the emulated platform is (the feeder's file says Calgary)
    cat >/etc/magcald/magcald.conf <<'EOF'
# magcald in the test VM (tests/vm/guest.sh)
[location]
lat = 51.08
lon = -114.13
alt_m = 1100

[dbus]
bus = "system"

[daemon]
log_level = "info"

[calibration]
timeout_s = 150
EOF
}

# Every state-changing call of Manager1 and Sensor1, as busctl arguments after the object and interface.
STATE_CHANGING=(
    "$OBJ org.magcald.Manager1 StartCalibration as 0"
    "$OBJ org.magcald.Manager1 StartCalibrationWithOptions asa{sv} 0 0"
    "$OBJ org.magcald.Manager1 NextHeading d 90"
    "$OBJ org.magcald.Manager1 CancelCalibration"
    "$OBJ org.magcald.Manager1 AcceptCalibration as 0"
    "$OBJ org.magcald.Manager1 ForceAcceptCalibration as 0"
    "$OBJ org.magcald.Manager1 ImportCalibration sadadddsb hmc 3 0 0 0 9 1 0 0 0 1 0 0 0 1 56 0.3 vm false"
    "$OBJ org.magcald.Manager1 SetAttitude ddd 0 0 1"
    "$OBJ/sensors/hmc org.magcald.Sensor1 ResetCalibration"
    "$OBJ/sensors/hmc org.magcald.Sensor1 Rollback u 1"
)

# ==== boot 2 and later: after the reboot ==================================================================
if [ "$BOOT" -ge 2 ]; then
    before=$(cat "$ST/biases.json" 2>/dev/null)
    setup_stub 120 || finish   # level turns at once: a heading for the bridge
    if until_ok 60 all_calibrated; then
        after=$(biases)
        if [ -n "$before" ] && [ "$after" = "$before" ]; then
            pass "reboot: magcald started at boot, every sensor calibrated with the same bias as before ($after)"
        else
            fail "reboot: the calibrations changed: before $before, after $after"
        fi
    else
        fail "reboot: not every sensor calibrated and reading 60 s after the test started: $(magcalctl status 2>&1 | tail -4 | tr '\n' '|')"
    fi

    # magcald-bridge under its own unit, the VM's gpsd reading its HDT
    cat >/etc/magcald/bridge.conf <<'EOF'
[dbus]
bus = "system"
[nmea]
rate_hz = 5
sentences = ["HDG", "HDT"]
[nmea.tcp]
listen = "127.0.0.1:10110"
EOF
    printf 'DEVICES="tcp://127.0.0.1:10110"\nGPSD_OPTIONS="-n"\nUSBAUTO="false"\nSTART_DAEMON="true"\n' >/etc/default/gpsd
    if systemctl enable --now magcald-bridge >/dev/null 2>&1 && until_ok 15 systemctl is-active --quiet magcald-bridge; then
        systemctl restart gpsd.socket gpsd.service
        att=$(timeout 30 bash -c 'exec 3<>/dev/tcp/127.0.0.1/2947 || exit 1
            printf "?WATCH={\"enable\":true,\"json\":true};\n" >&3
            grep -m1 "\"class\":\"ATT\".*\"heading\"" <&3' 2>/dev/null)
        true_heading=$(busctl get-property org.magcald.Magcald1 $OBJ org.magcald.Manager1 TrueHeading 2>/dev/null)
        if [ -n "$att" ]; then
            pass "magcald-bridge.service: gpsd reads its HDT: ${att:0:160} (magcald: $true_heading)"
        else
            fail "magcald-bridge.service: gpsd reported no ATT heading within 30 s (magcald TrueHeading $true_heading; bridge: $(journalctl -u magcald-bridge -b -o cat | tail -2 | tr '\n' '|'))"
        fi
    else
        fail "magcald-bridge.service did not start: $(systemctl status magcald-bridge 2>&1 | tail -4 | tr '\n' '|')"
    fi

    # remove keeps the calibrations, purge removes them
    apt-get remove -y -q magcald magcald-emulation >"$R/apt-remove.log" 2>&1
    if [ ! -e /usr/sbin/magcald ] && ls /var/lib/magcald/*.json >/dev/null 2>&1; then
        pass "apt-get remove: the programs gone, /var/lib/magcald kept ($(ls /var/lib/magcald | tr '\n' ' '))"
    else
        fail "apt-get remove: /usr/sbin/magcald $( [ -e /usr/sbin/magcald ] && echo still there || echo gone), /var/lib/magcald: $(ls /var/lib/magcald 2>&1 | tr '\n' ' ')"
    fi
    apt-get purge -y -q magcald >>"$R/apt-remove.log" 2>&1
    if [ ! -e /var/lib/magcald ]; then pass "apt-get purge: /var/lib/magcald removed"; else fail "apt-get purge left /var/lib/magcald"; fi
    finish
fi

# ==== boot 1 ==============================================================================================
t=$SECONDS
if dpkg -i "$SHARE"/debs/magcald_*.deb "$SHARE"/debs/magcald-emulation_*.deb >"$R/dpkg-install.log" 2>&1; then
    pass "dpkg -i magcald magcald-emulation ($((SECONDS - t)) s)"
else
    fail "dpkg -i: $(tail -5 "$R/dpkg-install.log" | tr '\n' '|')"
    finish
fi
# From now on the stub is there at every boot, as a board's I2C controller would be. qemu's PIIX4 SMBus
# first, so the numbering stays (loaded early, the stub took i2c-0 and PIIX4 i2c-1 on the second boot).
printf '%s\n' i2c_piix4 i2c-stub >/etc/modules-load.d/magcald-vm.conf
echo "options i2c-stub chip_addr=$STUB_ADDRS" >/etc/modprobe.d/magcald-vm.conf
setup_stub 0 || finish
write_sensors

# F2: only sensors.d written by the administrator (the package's magcald.conf, or its defaults without one)
shipped=$(dpkg-query -W -f='${Conffiles}\n' magcald | grep -q ' /etc/magcald/magcald.conf ' && echo "the package's /etc/magcald/magcald.conf" || echo "no magcald.conf: the built-in defaults")
t=$SECONDS
systemctl start magcald
sleep 3
restarts=$(systemctl show -p NRestarts --value magcald)
if systemctl is-active --quiet magcald && [ "$restarts" = 0 ]; then
    pass "systemctl start magcald with only sensors.d written ($shipped): active, no restarts ($((SECONDS - t)) s)"
else
    fail "systemctl start magcald with only sensors.d written ($shipped): $(systemctl is-active magcald), NRestarts $restarts: $(journalctl -u magcald -b -o cat | tail -2 | tr '\n' '|')"
fi
[ -f /etc/magcald/magcald.conf ] || log "no /etc/magcald/magcald.conf after the install: the test writes its own (F2)"
write_magcald_conf
systemctl reset-failed magcald 2>/dev/null
t=$SECONDS
if systemctl restart magcald && until_ok 30 all_states_are uncalibrated ok; then
    pass "systemctl start magcald: active, every sensor reading ($((SECONDS - t)) s)"
    echo "boot 1: systemctl start magcald to every sensor reading $((SECONDS - t)) s" >>"$R/timings"
else
    fail "systemctl start magcald: $(systemctl is-active magcald); $(magcalctl status 2>&1 | tail -4 | tr '\n' '|'); $(journalctl -u magcald -b -o cat | tail -3 | tr '\n' '|')"
fi

# Fields of the model's size from all three (a client streaming: the sensors read only then)
w=$(timeout 20 magcalctl watch --seconds 3 --json 2>/dev/null | tail -1)
norms=$(jq -r '.sensors[] | "\(.name) \(((.raw_uT[0] // 0) * (.raw_uT[0] // 0) + (.raw_uT[1] // 0) * (.raw_uT[1] // 0) + (.raw_uT[2] // 0) * (.raw_uT[2] // 0)) | sqrt)"' <<<"$w" 2>/dev/null)
fn=$(status_json | jq -r '.field_norm_uT')
bad=$(awk -v f="$fn" '{ if (!($2 > f / 2 && $2 < f * 2)) print $1 "=" $2 }' <<<"$norms" | tr '\n' ' ')
if [ "$(wc -l <<<"$norms")" = 3 ] && [ -z "$bad" ]; then
    pass "every sensor reads a field of the model's size ($fn uT): $(tr '\n' ' ' <<<"$norms")"
else
    fail "raw field norms not within 2x of the model's $fn uT: ${bad:-$(tr '\n' ' ' <<<"$norms")} (watch: ${w:0:200})"
fi

if [ -f "$SHARE/exec" ]; then
    log "--exec: running the given file"
    "$SHARE/exec" >"$R/exec.out" 2>&1
    echo $? >"$R/exec.rc"
    [ -f "$SHARE/only-exec" ] && finish
fi

if out=$(magcalctl status 2>&1); then pass "magcalctl status: $(head -1 <<<"$out")"; else fail "magcalctl status: $out"; fi

# The sweep, as root on the system bus
t=$SECONDS
restarts_before=$(systemctl show -p NRestarts --value magcald)
if out=$(timeout 200 magcalctl calibrate --accept 2>&1) && until_ok 10 all_calibrated; then
    pass "magcalctl calibrate --accept as root: every sensor calibrated ($((SECONDS - t)) s): $(grep -E '^(hmc|qmc|iio) ' <<<"$out" | awk '{print $1, $2}' | tr '\n' ' ')"
    echo "boot 1: magcalctl calibrate --accept $((SECONDS - t)) s" >>"$R/timings"
else
    fail "magcalctl calibrate --accept as root ($((SECONDS - t)) s): $(tail -6 <<<"$out" | tr '\n' '|')"
fi
# A fit that held the loop past WatchdogSec would have had magcald killed and restarted mid-sweep (the
# fit runs off the loop thread since a loaded TCG run showed exactly that: "recipient disconnected").
restarts_after=$(systemctl show -p NRestarts --value magcald)
if [ "$restarts_after" = "$restarts_before" ]; then
    pass "no restart of magcald during the sweep and its fit (NRestarts $restarts_after)"
else
    fail "magcald restarted during the sweep (NRestarts $restarts_before -> $restarts_after): $(journalctl -u magcald -b --no-pager 2>/dev/null | grep -iE 'watchdog|dumped|killed|abort' | tail -3 | tr '\n' '|')"
fi
biases >"$ST/biases.json"

# nobody: reads yes, changes no
if runuser -u nobody -- magcalctl status >/dev/null 2>&1 &&
   runuser -u nobody -- busctl get-property org.magcald.Magcald1 $OBJ org.magcald.Manager1 Heading >/dev/null 2>&1; then
    pass "as nobody: magcalctl status and property reads allowed"
else
    fail "as nobody: reads refused: $(runuser -u nobody -- magcalctl status 2>&1 | tail -2 | tr '\n' '|')"
fi
allowed=""
for call in "${STATE_CHANGING[@]}"; do
    # shellcheck disable=SC2086
    if out=$(runuser -u nobody -- busctl call org.magcald.Magcald1 $call 2>&1) || ! grep -qi 'access.denied\|AccessDenied\|not allowed\|denied' <<<"$out"; then
        allowed+="${call#* org.magcald.} -> ${out:-ok}; "
    fi
done
now=$(biases)
if [ -z "$allowed" ] && [ "$now" = "$(cat "$ST/biases.json")" ]; then
    pass "as nobody: all ${#STATE_CHANGING[@]} state-changing methods denied, the calibrations untouched"
elif [ -n "$allowed" ]; then
    fail "as nobody: not denied: $allowed"
else
    fail "as nobody: the calibrations changed: $(cat "$ST/biases.json") -> $now"
fi

# a member of group magcal
id navapp >/dev/null 2>&1 || useradd --system --no-create-home --groups magcal navapp
if out=$(runuser -u navapp -- busctl call org.magcald.Magcald1 $OBJ org.magcald.Manager1 StartCalibration as 0 2>&1) &&
   out2=$(runuser -u navapp -- busctl call org.magcald.Magcald1 $OBJ org.magcald.Manager1 CancelCalibration 2>&1); then
    pass "as a member of group magcal: StartCalibration and CancelCalibration allowed"
else
    fail "as a member of group magcal: ${out:-} ${out2:-}"
fi
[ "$(biases)" = "$(cat "$ST/biases.json")" ] || fail "after the cancelled sweep: the calibrations changed: $(biases)"

# Manager1.AcceptLearned and SetCourseReference under the installed bus policy and the daemon's own check:
# root and a member of magcal get through (AcceptLearned reaches the state check: nothing is learned, so
# org.magcald.Error.NotRunning; SetCourseReference is recorded in CourseReference), nobody gets the bus's
# org.freedesktop.DBus.Error.AccessDenied and nothing is recorded. dbus-send prints the error's name.
send_as() {   # send_as USER METHOD ARGS...: dbus-send's reply or "Error NAME: message"
    local u=$1 m=$2
    shift 2
    runuser -u "$u" -- dbus-send --system --print-reply --dest=org.magcald.Magcald1 $OBJ "org.magcald.Manager1.$m" "$@" 2>&1
}
course_ref() { busctl get-property org.magcald.Magcald1 $OBJ org.magcald.Manager1 CourseReference 2>&1; }
learn_bad=""
for u in nobody root navapp; do
    out=$(send_as "$u" AcceptLearned array:string:)
    case $u in
        nobody) want=org.freedesktop.DBus.Error.AccessDenied ;;
        *) want=org.magcald.Error.NotRunning ;;
    esac
    grep -q "^Error $want:" <<<"$out" || learn_bad+="$u: AcceptLearned expected $want, got: ${out:0:200}; "
done
ref0=$(course_ref)
out=$(send_as nobody SetCourseReference double:45 double:7 double:1)
grep -q '^Error org.freedesktop.DBus.Error.AccessDenied:' <<<"$out" || learn_bad+="nobody: SetCourseReference expected AccessDenied, got: ${out:0:200}; "
[ "$(course_ref)" = "$ref0" ] || learn_bad+="nobody's denied SetCourseReference was recorded: $(course_ref); "
for u in root:90 navapp:-90; do
    out=$(send_as "${u%%:*}" SetCourseReference "double:${u#*:}" double:10 double:1.5) ||
        learn_bad+="${u%%:*}: SetCourseReference failed: ${out:0:200}; "
    want=$(( (${u#*:} + 360) % 360 ))
    grep -Eq "^\(dddt\) $want 10 1\.5 [1-9]" <<<"$(course_ref)" || learn_bad+="${u%%:*}: CourseReference after SetCourseReference ${u#*:}: $(course_ref); "
done
# SetLoad (mode interference's current) the same way: denied to nobody (Load unchanged), recorded in Load for
# root and a member of magcal.
load_now() { busctl get-property org.magcald.Magcald1 $OBJ org.magcald.Manager1 Load 2>&1; }
out=$(send_as nobody SetLoad double:7)
grep -q '^Error org.freedesktop.DBus.Error.AccessDenied:' <<<"$out" || learn_bad+="nobody: SetLoad expected AccessDenied, got: ${out:0:200}; "
[ "$(load_now)" = "d 0" ] || learn_bad+="nobody's denied SetLoad was recorded: $(load_now); "
for u in root:12.5 navapp:0; do
    out=$(send_as "${u%%:*}" SetLoad "double:${u#*:}") || learn_bad+="${u%%:*}: SetLoad failed: ${out:0:200}; "
    [ "$(load_now)" = "d ${u#*:}" ] || learn_bad+="${u%%:*}: Load after SetLoad ${u#*:}: $(load_now); "
done
# The new Sensor1 properties read on the installed daemon (HMC5843 in the VM: no thermometer, no load term,
# its mounting as configured).
sensor_obj=$OBJ/sensors/hmc
N='-?nan'
for prop in "Temperature:d $N" "TemperatureCoefficients:ad 3 $N $N $N" "Interference:ad 3 $N $N $N" "MountingSuspect:ad 0"; do
    got=$(busctl get-property org.magcald.Magcald1 "$sensor_obj" org.magcald.Sensor1 "${prop%%:*}" 2>&1)
    grep -Eiqx "${prop#*:}" <<<"$got" || learn_bad+="$sensor_obj ${prop%%:*}: expected ${prop#*:}, got $got; "
done
if [ -z "$learn_bad" ]; then
    pass "SetLoad: root and group magcal recorded in Load, nobody denied; Temperature, TemperatureCoefficients, Interference, MountingSuspect read on $sensor_obj"
    pass "AcceptLearned and SetCourseReference: root and group magcal allowed (AcceptLearned -> NotRunning, nothing learned; course recorded: $(course_ref)), nobody -> org.freedesktop.DBus.Error.AccessDenied ($(send_as nobody AcceptLearned array:string: | head -c 120))"
else
    fail "AcceptLearned/SetCourseReference/SetLoad access or new properties: $learn_bad"
fi

# reload applies a changed rate_hz
pid=$(main_pid)
sed -i 's/^rate_hz = 30/rate_hz = 15/' /etc/magcald/sensors.d/hmc.conf
systemctl reload magcald
if until_ok 15 sh -c "busctl get-property org.magcald.Magcald1 $OBJ/sensors/hmc org.magcald.Sensor1 RateHz | grep -qx 'd 15'" && [ "$(main_pid)" = "$pid" ]; then
    pass "systemctl reload magcald: hmc's RateHz 30 -> 15, the same process ($pid)"
else
    fail "systemctl reload magcald: RateHz $(busctl get-property org.magcald.Magcald1 $OBJ/sensors/hmc org.magcald.Sensor1 RateHz 2>&1), MainPID $pid -> $(main_pid)"
fi

# SIGKILL: Restart= brings it back with its calibrations
pid=$(main_pid)
t=$SECONDS
systemctl kill -s SIGKILL magcald
if until_ok 30 sh -c "p=\$(systemctl show -p MainPID --value magcald); [ \"\$p\" != 0 ] && [ \"\$p\" != $pid ] && systemctl is-active --quiet magcald" &&
   until_ok 30 all_calibrated; then
    pass "systemctl kill -s SIGKILL: restarted by Restart= (pid $pid -> $(main_pid)), every calibration in force again ($((SECONDS - t)) s)"
else
    fail "systemctl kill -s SIGKILL: $(systemctl is-active magcald), pid $pid -> $(main_pid): $(magcalctl status 2>&1 | tail -3 | tr '\n' '|')"
fi

# SIGSTOP: the watchdog kills and restarts it
pid=$(main_pid)
t=$SECONDS
kill -STOP "$pid"
if until_ok 70 sh -c "p=\$(systemctl show -p MainPID --value magcald); [ \"\$p\" != 0 ] && [ \"\$p\" != $pid ] && systemctl is-active --quiet magcald" &&
   journalctl -u magcald -b -o cat | grep -qi 'watchdog timeout'; then
    until_ok 30 all_calibrated
    pass "a SIGSTOPped magcald: killed by the watchdog and restarted ($((SECONDS - t)) s, pid $pid -> $(main_pid))"
else
    fail "a SIGSTOPped magcald: pid $pid -> $(main_pid), $(journalctl -u magcald -b -o cat | grep -i watchdog | tail -1)"
    kill -CONT "$pid" 2>/dev/null
fi

# systemd-analyze security under the real manager
sec=$(systemd-analyze security --no-pager magcald 2>&1 | grep -i 'overall exposure level')
score=$(grep -o '[0-9]*\.[0-9]' <<<"$sec" | head -1)
if [ -n "$score" ] && awk -v s="$score" 'BEGIN { exit !(s <= 2.5) }'; then
    pass "systemd-analyze security magcald: ${sec#→ }"
else
    fail "systemd-analyze security magcald: ${sec:-no overall exposure line} (at most 2.5 expected)"
fi
echo "boot 1: systemd-analyze security magcald: ${sec#→ }" >>"$R/timings"

# no permission errors in the journal
perm=$(journalctl -u magcald -b -o cat | grep -Ei 'permission denied|operation not permitted|credentials unavailable|read-only file system|EACCES|EPERM' | sort | uniq -c | head -5)
if [ -z "$perm" ]; then pass "journalctl -u magcald: no permission errors"; else fail "journalctl -u magcald: $(tr '\n' '|' <<<"$perm")"; fi

finish
