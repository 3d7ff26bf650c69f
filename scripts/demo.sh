#!/bin/bash
# The README's first command: magcald on emulated hardware, a calibration sweep, and headings.
#
#   bash scripts/demo.sh            (fresh Debian 12, as root; no hardware needed)
#
# 1. installs the build dependencies (scripts/install-deps.sh) and builds magcald, magcalctl and the
#    emulation preload library (with scripts/test.sh's flags, scripts/build-flags.sh, so ccache serves
#    both; build/demo);
# 2. starts a private dbus-daemon and magcald on the emulated paper platform (twelve HMC5843 behind two
#    TCA9548A muxes, the "screw" configuration: config/emulation/paper-platform.toml), with its config,
#    state and emulation files in a temporary directory; the emulated platform first waves through a
#    calibration sweep, then turns level at 20 °/s (the truth log records its attitude);
# 3. runs `magcalctl calibrate --accept` (progress bars, then the result table);
# 4. waits for the level turn and compares headings with the truth: uncalibrated (raw samples) against
#    calibrated (the daemon's per-sensor and array headings), RMS and max error per sensor;
# 5. writes the HTML calibration report of s00 (the sensor next to the screw) and stops everything.
#
# Environment: MAGCAL_DEMO_BUILD_DIR (default build/demo), MAGCAL_DEMO_SKIP_BUILD=1 (use that build dir
# as it is), MAGCAL_DEMO_OUT (where the report goes; default: the temporary directory, which is then
# kept), MAGCAL_DEMO_KEEP=1 (keep the temporary directory anyway), MAGCAL_DEMO_WORK (use this directory
# instead of a new temporary one), MAGCAL_DEMO_SWEEP_S (length of the sweep phase, default 75 s),
# MAGCAL_DEMO_PREPARE_ONLY=1 (write and check the config and emulation files, then stop: for tests),
# MAGCAL_DEMO_HOLD=1 (keep magcald running at the end, until Ctrl-C, to try the D-Bus examples).
# Exit code: 0 when every step worked, 1 when one failed (the message says which), 130 on Ctrl-C.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD=${MAGCAL_DEMO_BUILD_DIR:-build/demo}
START=$SECONDS

step() { printf '\n\033[1m== %s\033[0m  (%ds)\n' "$*" "$((SECONDS - START))"; }
die() {
    printf 'demo: FAILED: %s\n' "$*" >&2
    if [ -n "${LOG:-}" ] && [ -f "$LOG" ]; then
        echo "---- last lines of magcald's log ($LOG) ----" >&2
        tail -n 30 "$LOG" >&2
    fi
    exit 1
}

# ---- 1. dependencies and build -------------------------------------------------------------------
if [ -z "${MAGCAL_DEMO_SKIP_BUILD:-}" ]; then
    step "installing build dependencies"
    bash scripts/install-deps.sh
    step "building magcald, magcalctl and the emulation library ($BUILD)"
    # The flags of scripts/test.sh's build, and ccache with paths relative to this checkout: a demo built
    # in a second clone (CI's fresh-clone step) compiles almost nothing, it hits the test build's cache.
    export CCACHE_BASEDIR=$ROOT CCACHE_NOHASHDIR=true
    mkdir -p "$BUILD"   # a fresh clone has no build/ yet
    source scripts/build-flags.sh
    magcal_build_flags "$ROOT"
    cmake -S . -B "$BUILD" -G Ninja "${MAGCAL_BUILD_FLAGS[@]}" -DBUILD_TESTING=OFF -DMAGCAL_BENCHMARKS=OFF >"$BUILD/demo.cmake.log" 2>&1 ||
        { cat "$BUILD/demo.cmake.log" >&2; die "cmake configure failed"; }
    env "${MAGCAL_BUILD_ENV[@]}" cmake --build "$BUILD" -j"$(nproc)" --target magcald magcalctl magcal_emu_preload magcald-emu-clock || die "build failed"
fi
case "$BUILD" in /*) B=$BUILD ;; *) B=$ROOT/$BUILD ;; esac
MAGCALD=$B/daemon/magcald/magcald
MAGCALCTL=$B/daemon/magcalctl/magcalctl
PRELOAD=$B/emulation/preload/libmagcald-emu-preload.so
EMU_CLOCK=$B/emulation/clock/magcald-emu-clock
for f in "$MAGCALD" "$MAGCALCTL" "$PRELOAD"; do [ -x "$f" ] || [ -f "$f" ] || die "missing $f (build it, or unset MAGCAL_DEMO_SKIP_BUILD)"; done
for p in dbus-daemon busctl python3 od; do command -v "$p" >/dev/null || die "$p is not installed (scripts/install-deps.sh)"; done

# ---- 2. a private bus and magcald on the emulated platform ----------------------------------------
if [ -n "${MAGCAL_DEMO_WORK:-}" ]; then
    WORK=$MAGCAL_DEMO_WORK
    mkdir -p "$WORK"
else
    WORK=$(mktemp -d /tmp/magcald-demo.XXXXXX)
fi
BUS_ADDR="unix:path=$WORK/bus.sock"
LOG=$WORK/magcald.log
BUS_PID="" MAGCALD_PID="" RECORD_PID=""
export MAGCALD_EMULATION_STATE=$WORK/emu-state   # a fresh emulated world: platform time 0 = magcald's start
OUT=${MAGCAL_DEMO_OUT:-$WORK}
mkdir -p "$OUT"

cleanup() {
    local rc=$?
    trap - EXIT INT TERM
    set +e   # stop everything even if a step of the clean-up fails
    if [ -n "$RECORD_PID" ]; then
        kill -INT "$RECORD_PID" 2>/dev/null
        wait "$RECORD_PID" 2>/dev/null
    fi
    if [ -n "$MAGCALD_PID" ] && kill -0 "$MAGCALD_PID" 2>/dev/null; then
        kill -TERM "$MAGCALD_PID"
        for _ in $(seq 50); do kill -0 "$MAGCALD_PID" 2>/dev/null || break; sleep 0.1; done
        kill -KILL "$MAGCALD_PID" 2>/dev/null || true
        wait "$MAGCALD_PID" 2>/dev/null || true
    fi
    if [ -n "$BUS_PID" ] && kill -0 "$BUS_PID" 2>/dev/null; then
        kill "$BUS_PID" 2>/dev/null || true
        wait "$BUS_PID" 2>/dev/null || true
    fi
    if [ $rc -eq 0 ] && [ -z "${MAGCAL_DEMO_KEEP:-}" ] && [ "$OUT" != "$WORK" ]; then
        rm -rf "$WORK"
    else
        echo "demo files kept in $WORK"
    fi
    exit $rc
}
trap cleanup EXIT
trap 'echo; echo "demo: interrupted"; exit 130' INT TERM

step "starting a private dbus-daemon and magcald on the emulated paper platform"
# The calibration sweep phase lasts SWEEP_S seconds of platform time (magcalctl's sweep ends by itself
# well before: the spiral reaches the coverage threshold after about 50 s), then level turns follow.
SWEEP_S=${MAGCAL_DEMO_SWEEP_S:-75}
TURN_DPS=20
EMU=$WORK/emulation.toml
awk -v truth="$WORK/truth.csv" -v sweep="$SWEEP_S" -v dps="$TURN_DPS" '
    /^\[platform\]/ { in_platform = 1 }
    in_platform && /^trajectory *=/ { next }                       # replaced by the phases below
    in_platform && /^# *truth_log/ { print "truth_log = \"" truth "\""; next }
    /^\[\[bus\]\]/ && !phases {
        print "[[platform.phase]]\ntrajectory = \"sweep\"\nseconds = " sweep "\n"
        print "[[platform.phase]]\ntrajectory = \"yaw\"\nrate_dps = " dps "\nattitude_deg = [0, 0, 0]\n"
        phases = 1; in_platform = 0
    }
    { print }' config/emulation/paper-platform.toml >"$EMU"
grep -q '^truth_log' "$EMU" && grep -q 'platform.phase' "$EMU" || die "could not prepare the emulation file $EMU"

# The emulated Earth field (NED, µT) fixes Hm and the declination the truth is compared with.
read -r FN FE FD < <(sed -n 's/^field_ned_uT *= *\[\([^]]*\)\].*/\1/p' "$EMU" | tr ',' ' ')
read -r HM DECL < <(awk -v n="$FN" -v e="$FE" -v d="$FD" 'BEGIN { printf "%.4f %.4f\n", sqrt(n*n+e*e+d*d), atan2(e, n)*45/atan2(1,1) }')

mkdir -p "$WORK/etc/sensors.d" "$WORK/state"
cp config/sensors.d/*.conf "$WORK/etc/sensors.d/"
sed -e "s|^bus = .*|bus = \"$BUS_ADDR\"|" -e "s|^state_dir = .*|state_dir = \"$WORK/state\"|" \
    -e "s|^control_group = .*|control_group = \"root\"|" config/magcald.conf >"$WORK/etc/magcald.conf"
cat >>"$WORK/etc/magcald.conf" <<EOF

# demo: the emulation's field magnitude (its location's WMM value on its date), so fits are scaled to it
[field]
norm_uT = $HM
EOF

"$MAGCALD" --config "$WORK/etc" --check-config >/dev/null || die "the demo configuration is invalid"
if [ -n "${MAGCAL_DEMO_PREPARE_ONLY:-}" ]; then   # tests: config and emulation files only
    echo "demo: prepared $WORK (Hm $HM µT, declination $DECL°, sweep $SWEEP_S s)"
    exit 0
fi

source scripts/private-bus.sh
launch_private_bus "$WORK/bus.conf" "$WORK/bus.sock" session "$OPEN_BUS_POLICY" || die "cannot start the demo's bus"

LD_PRELOAD=$PRELOAD MAGCALD_EMULATION=$EMU "$MAGCALD" --config "$WORK/etc" >>"$LOG" 2>&1 &
MAGCALD_PID=$!
CTL=("$MAGCALCTL" --bus "$BUS_ADDR")
for _ in $(seq 200); do
    busctl --address="$BUS_ADDR" get-property org.magcald.Magcald1 /org/magcald/Magcald1 org.magcald.Manager1 Version >/dev/null 2>&1 && break
    kill -0 "$MAGCALD_PID" 2>/dev/null || die "magcald exited at start"
    sleep 0.1
done
kill -0 "$MAGCALD_PID" 2>/dev/null || die "magcald exited at start"
echo "bus      $BUS_ADDR"
echo "magcald  pid $MAGCALD_PID, config $WORK/etc, state $WORK/state, log $LOG"
echo "emulated $EMU (truth log $WORK/truth.csv)"
"${CTL[@]}" status || die "magcalctl status failed"

# Platform time of the emulation = CLOCK_MONOTONIC - epoch; magcald-emu-clock reads the epoch from the
# shared emulation state (its layout is emulation/shared_state.cpp's). It maps the daemon's sample
# timestamps (CLOCK_MONOTONIC) onto the truth log's time.
for _ in $(seq 50); do [ -s "$MAGCALD_EMULATION_STATE" ] && break; sleep 0.1; done
[ -x "$EMU_CLOCK" ] || die "missing $EMU_CLOCK (build the magcald-emu-clock target, or unset MAGCAL_DEMO_SKIP_BUILD)"
EPOCH_NS=$("$EMU_CLOCK" "$MAGCALD_EMULATION_STATE") || die "no emulated world in $MAGCALD_EMULATION_STATE"

# Raw samples of s00 for the report: recorded from the start of the sweep until the end of the turn.
"${CTL[@]}" record s00 --seconds 900 --out "$WORK/s00-raw.csv" >"$WORK/record.log" 2>&1 &
RECORD_PID=$!

# ---- 3. the calibration sweep ---------------------------------------------------------------------
step "magcalctl calibrate --accept   (the emulated platform waves itself through the sweep)"
"${CTL[@]}" calibrate --accept --timeout "$SWEEP_S" || die "magcalctl calibrate --accept failed (exit $?)"
"${CTL[@]}" status

# ---- 4. headings on a level turn, before and after calibration ------------------------------------
step "headings during a level turn at ${TURN_DPS} °/s, compared with the emulation's truth"
now_platform() { python3 -c "import time; print(time.clock_gettime_ns(time.CLOCK_MONOTONIC) / 1e9 - $EPOCH_NS / 1e9)"; }
T=$(now_platform)
WAIT=$(awk -v t="$T" -v s="$SWEEP_S" 'BEGIN { w = s + 1.5 - t; print (w > 0 ? w : 0) }')
echo "platform time ${T%.*} s: the level turn starts at ${SWEEP_S} s; waiting ${WAIT%.*} s"
sleep "$WAIT"
TURN_S=$(awk -v d="$TURN_DPS" 'BEGIN { print 360 / d + 1 }')
"${CTL[@]}" watch --json --rate 10 --seconds "$TURN_S" >"$WORK/watch.jsonl" || die "magcalctl watch failed"
kill -INT "$RECORD_PID" 2>/dev/null || true
wait "$RECORD_PID" 2>/dev/null || true
RECORD_PID=""
python3 scripts/demo_headings.py --watch "$WORK/watch.jsonl" --truth "$WORK/truth.csv" --epoch-ns "$EPOCH_NS" \
    --declination "$DECL" --sensors-dir "$WORK/etc/sensors.d" --from-t "$SWEEP_S" ||
    die "the heading comparison failed"

# ---- 5. the report --------------------------------------------------------------------------------
step "writing the calibration report of s00"
[ -s "$WORK/s00-raw.csv" ] || die "no raw samples of s00 were recorded: $(cat "$WORK/record.log")"
"${CTL[@]}" export s00 --format json >"$WORK/s00-calibration.json" || die "magcalctl export s00 failed"
# Samples and truth on one clock (platform time); the reference headings are those of the level turn
# only (the report's heading figure is a level heading; during the sweep the platform is tilted).
awk -F, -v e="$EPOCH_NS" 'BEGIN { OFS = "," } /^#/ || /^t_s/ { print; next } { $1 = sprintf("%.6f", $1 - e / 1e9); print }' \
    "$WORK/s00-raw.csv" >"$WORK/s00-platform-time.csv"
awk -F, -v s="$SWEEP_S" 'NR == 1 { print "t_s,yaw_deg"; next } $1 >= s + 0.5 { print $1 "," $4 }' "$WORK/truth.csv" >"$WORK/level-turn-headings.csv"
"${CTL[@]}" report --from "$WORK/s00-platform-time.csv" --calibration "$WORK/s00-calibration.json" \
    --headings "$WORK/level-turn-headings.csv" --declination "$DECL" --field-norm "$HM" \
    --title "magcald demo: s00 (screw), emulated paper platform" --out "$OUT/magcald-demo-report.html" \
    --svg-dir "$OUT/magcald-demo-figures" || die "magcalctl report failed"

step "done in $((SECONDS - START)) s"
echo "report:   $OUT/magcald-demo-report.html   (open it in a browser; SVG figures in $OUT/magcald-demo-figures)"
if [ -n "${MAGCAL_DEMO_HOLD:-}" ]; then   # keep the daemon for the README's busctl/gdbus examples
    echo "magcald keeps running; in another shell:"
    echo "  export DBUS_SYSTEM_BUS_ADDRESS=$BUS_ADDR"
    echo "  busctl get-property org.magcald.Magcald1 /org/magcald/Magcald1 org.magcald.Manager1 Heading HeadingAccuracy"
    echo "Ctrl-C stops it."
    trap 'exit 0' INT TERM
    while kill -0 "$MAGCALD_PID" 2>/dev/null; do sleep 1; done
    die "magcald exited while holding"
fi
echo "stopping magcald and the private bus"
