#!/bin/bash
# An installed magcald on the installed emulation: a private dbus-daemon (never the machine's bus), the
# packaged example configuration (bus, state dir and control group pointed at a temporary directory),
# the packaged preload library and emulated paper platform (twelve HMC5843 behind two muxes). Checks:
#   1. `magcald --check-config` accepts the example configuration (exit 0);
#   2. the daemon owns org.magcald.Magcald1 and all twelve sensors read (State "uncalibrated": reading,
#      no calibration yet);
#   3. `magcalctl calibrate --accept` ends the sweep by itself and accepts 12 of 12 sensors;
#   4. the sensors are calibrated (State "ok") and, with a client streaming (magcalctl watch), a heading
#      is published: Manager1.Heading is a number
#      in [0, 360) (NaN before any calibration).
# Used by scripts/test-deb.sh (amd64, inside the install chroot) and scripts/test-arm64.sh (arm64
# binaries under qemu-aarch64-static; RUN is then the qemu command line).
# Env: MAGCALD MAGCALCTL PRELOAD EMULATION EXAMPLES (installed paths), MODEL_DIR (magnetic models,
# default the installed /usr/share/magcald/magnetic), RUN (command prefix, default none),
# PRELOAD_VIA (env: LD_PRELOAD in the environment; qemu: RUN gets -E LD_PRELOAD=...),
# SWEEP_TIMEOUT_S (default 110), KEEP_WORK=1.
set -euo pipefail
: "${MAGCALD:?}" "${MAGCALCTL:?}" "${PRELOAD:?}" "${EMULATION:?}" "${EXAMPLES:?}"
MODEL_DIR=${MODEL_DIR:-/usr/share/magcald/magnetic}
read -r -a RUN <<<"${RUN:-}"
HERE=$(cd "$(dirname "$0")" && pwd)
WORK=$(mktemp -d /tmp/magcald-pkg-run.XXXXXX)
BUS_ADDR="unix:path=$WORK/bus.sock"
BUS_PID="" MAGCALD_PID=""
t0=$SECONDS
log() { printf '[%3ds] %s\n' "$((SECONDS - t0))" "$*"; }
fail() {
    echo "FAIL: $*" >&2
    [ -f "$WORK/magcald.log" ] && { echo "---- magcald's log ----" >&2; tail -n 30 "$WORK/magcald.log" >&2; }
    exit 1
}
cleanup() {
    local rc=$?
    if [ -n "$MAGCALD_PID" ] && kill -0 "$MAGCALD_PID" 2>/dev/null; then
        kill -TERM "$MAGCALD_PID"
        for _ in $(seq 100); do kill -0 "$MAGCALD_PID" 2>/dev/null || break; sleep 0.1; done
        kill -KILL "$MAGCALD_PID" 2>/dev/null || true
    fi
    [ -n "$BUS_PID" ] && kill "$BUS_PID" 2>/dev/null || true
    wait 2>/dev/null || true
    if [ $rc -eq 0 ] && [ -z "${KEEP_WORK:-}" ]; then rm -rf "$WORK"; else echo "files kept in $WORK" >&2; fi
    exit $rc
}
trap cleanup EXIT

# The example configuration as shipped, on a private bus; the field norm is the emulation's field.
mkdir -p "$WORK/etc/sensors.d" "$WORK/state"
cp "$EXAMPLES"/sensors.d/*.conf "$WORK/etc/sensors.d/"
sed -e "s|^bus = .*|bus = \"$BUS_ADDR\"|" -e "s|^state_dir = .*|state_dir = \"$WORK/state\"|" \
    -e "s|^control_group = .*|control_group = \"root\"|" -e "s|^# *path = .*|path = \"$MODEL_DIR\"|" \
    "$EXAMPLES/magcald.conf" >"$WORK/etc/magcald.conf"
grep -q "^path = \"$MODEL_DIR\"" "$WORK/etc/magcald.conf" || fail "could not point [magnetic_model] path at $MODEL_DIR"
read -r FN FE FD < <(sed -n 's/^field_ned_uT *= *\[\([^]]*\)\].*/\1/p' "$EMULATION" | tr ',' ' ')
printf '\n[field]\nnorm_uT = %s\n' "$(awk -v n="$FN" -v e="$FE" -v d="$FD" 'BEGIN { printf "%.4f", sqrt(n*n+e*e+d*d) }')" \
    >>"$WORK/etc/magcald.conf"

# The packaged platform, its trajectory split as in the demo: a sweep, then level turns (a magnetometer-only
# heading needs the platform level: NaN while the sweep tilts it through every orientation).
EMU=$WORK/emulation.toml
awk '/^\[platform\]/ { p = 1 }
     p && /^trajectory *=/ { next }
     /^\[\[bus\]\]/ && !done { print "[[platform.phase]]\ntrajectory = \"sweep\"\nseconds = 60\n"
                                print "[[platform.phase]]\ntrajectory = \"yaw\"\nrate_dps = 20\nattitude_deg = [0, 0, 0]\n"; done = 1; p = 0 }
     { print }' "$EMULATION" >"$EMU"
[ "$(grep -c '^\[\[platform.phase\]\]' "$EMU")" = 2 ] || fail "could not add the sweep and level phases to $EMULATION"

# 1
out=$("${RUN[@]}" "$MAGCALD" --config "$WORK/etc" --check-config 2>&1) || fail "magcald --check-config: $out"
log "1. magcald --check-config accepts the packaged example configuration"

# 2
source "$HERE/../../scripts/private-bus.sh"
launch_private_bus "$WORK/bus.conf" "$WORK/bus.sock" session "$OPEN_BUS_POLICY" || fail "no private bus"
export MAGCALD_EMULATION=$EMU MAGCALD_EMULATION_STATE=$WORK/emu-state GEOGRAPHICLIB_MAGNETIC_PATH=$MODEL_DIR
if [ "${PRELOAD_VIA:-env}" = qemu ]; then
    "${RUN[@]}" -E LD_PRELOAD="$PRELOAD" "$MAGCALD" --config "$WORK/etc" >>"$WORK/magcald.log" 2>&1 &
else
    LD_PRELOAD=$PRELOAD "${RUN[@]}" "$MAGCALD" --config "$WORK/etc" >>"$WORK/magcald.log" 2>&1 &
fi
MAGCALD_PID=$!
BUSCTL=(busctl --address="$BUS_ADDR")
mprop() { "${BUSCTL[@]}" get-property org.magcald.Magcald1 /org/magcald/Magcald1 org.magcald.Manager1 "$1"; }
for _ in $(seq 600); do
    mprop Version >/dev/null 2>&1 && break
    kill -0 "$MAGCALD_PID" 2>/dev/null || fail "magcald exited at start"
    sleep 0.1
done
mprop Version >/dev/null 2>&1 || fail "magcald did not own org.magcald.Magcald1 within 60 s"
ok=0
for s in $(ls "$WORK/etc/sensors.d" | sed 's/\.conf$//'); do
    st=$("${BUSCTL[@]}" get-property org.magcald.Magcald1 "/org/magcald/Magcald1/sensors/$s" org.magcald.Sensor1 State)
    [ "$st" = 's "uncalibrated"' ] && ok=$((ok + 1))
done
[ $ok = 12 ] || fail "$ok of 12 emulated sensors reading (State uncalibrated)"
log "2. magcald $(mprop Version | cut -d' ' -f2) on the bus, 12 of 12 emulated sensors reading"

# 3
rc=0
"${RUN[@]}" "$MAGCALCTL" --bus "$BUS_ADDR" calibrate --accept --json --timeout "${SWEEP_TIMEOUT_S:-110}" \
    >"$WORK/calibrate.json" 2>"$WORK/calibrate.err" || rc=$?
[ $rc -eq 0 ] || fail "magcalctl calibrate --accept exited $rc: $(cat "$WORK/calibrate.err")"
grep -q '"outcome": "accepted 12 of 12 sensor(s)"' "$WORK/calibrate.json" || fail "not all accepted: $(grep outcome "$WORK/calibrate.json")"
log "3. sweep: $(grep -E '"(outcome|elapsed_s)"' "$WORK/calibrate.json" | tr -d '\n' | tr -s ' ')"

# 4
for s in $(ls "$WORK/etc/sensors.d" | sed 's/\.conf$//'); do
    st=$("${BUSCTL[@]}" get-property org.magcald.Magcald1 "/org/magcald/Magcald1/sensors/$s" org.magcald.Sensor1 State)
    [ "$st" = 's "ok"' ] || fail "$s: State $st after the accepted sweep"
done
"${RUN[@]}" "$MAGCALCTL" --bus "$BUS_ADDR" watch --json --rate 5 --seconds 40 >"$WORK/watch.jsonl" 2>&1 &
WATCH_PID=$!
h=""
for _ in $(seq 150); do   # the level turn starts 60 s after magcald's start
    h=$(mprop Heading | awk '{print $2}')
    awk -v h="$h" 'BEGIN { exit !(h == h + 0 && h >= 0 && h < 360) }' && break
    sleep 0.2
done
kill "$WATCH_PID" 2>/dev/null || true
wait "$WATCH_PID" 2>/dev/null || true
awk -v h="$h" 'BEGIN { exit !(h == h + 0 && h >= 0 && h < 360) }' ||
    fail "no heading published (Heading = $h; watch: $(tail -c 600 "$WORK/watch.jsonl"))"
log "4. heading published: $h° (accuracy $(mprop HeadingAccuracy | awk '{print $2}')°)"
echo "PASS: installed magcald on the installed emulation ($((SECONDS - t0)) s)"
