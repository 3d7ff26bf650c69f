#!/bin/bash
# The demo's building blocks (scripts/demo.sh, scripts/demo_headings.py), without the minutes-long run:
#   1. demo.sh MAGCAL_DEMO_PREPARE_ONLY=1 writes a magcald config that `magcald --check-config` accepts
#      (demo.sh checks it and fails otherwise) and an emulation file with the sweep/level-turn phases and a
#      truth log; known answer: Hm = |field_ned_uT| = |(15.85, 3.75, 52.66)| = 55.1213 µT, declination
#      atan2(3.75, 15.85) = 13.3110°
#   2. the emulation parser accepts that file: `i2cdetect -y 1` through the preload library shows the two
#      muxes 70 and 71, and the truth log gets its header (t_s, ..., yaw_deg)
#   3. demo_headings.py on a synthetic level turn with known errors: raw vectors exact (before: 0.00°), the
#      daemon's sensor headings +1.50° off and the array heading -0.50° off (after: RMS 1.50 and 0.50)
# Environment (docs_tests.cmake): SOURCE_DIR, BINARY_DIR (magcald, magcalctl, preload built), PYTHON3.
set -euo pipefail
: "${SOURCE_DIR:?}" "${BINARY_DIR:?}" "${PYTHON3:?}"
work=$(mktemp -d /tmp/magcald-docs-test.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# 1
out=$(MAGCAL_DEMO_PREPARE_ONLY=1 MAGCAL_DEMO_SKIP_BUILD=1 MAGCAL_DEMO_BUILD_DIR="$BINARY_DIR" MAGCAL_DEMO_WORK="$work/demo" \
      bash "$SOURCE_DIR/scripts/demo.sh" 2>&1) || fail "demo.sh prepare: $out"
grep -q 'Hm 55.1213 µT, declination 13.3110°' <<<"$out" || fail "unexpected Hm/declination: $out"
grep -q '^norm_uT = 55.1213' "$work/demo/etc/magcald.conf" || fail "no [field] norm_uT in the demo config"
grep -q "^bus = \"unix:path=$work/demo/bus.sock\"" "$work/demo/etc/magcald.conf" || fail "demo config is not on the private bus"
[ "$(grep -c '^\[\[platform.phase\]\]' "$work/demo/emulation.toml")" = 2 ] || fail "expected 2 phases in the emulation file"
echo "1. demo config valid (magcald --check-config), Hm and declination as expected"

# 2
export MAGCALD_EMULATION="$work/demo/emulation.toml" MAGCALD_EMULATION_STATE="$work/emu-state"
det=$(LD_PRELOAD="$BINARY_DIR/emulation/preload/libmagcald-emu-preload.so" i2cdetect -y 1 2>&1) || fail "i2cdetect: $det"
grep -q '^70: 70 71' <<<"$det" || fail "muxes not found: $det"
head -1 "$work/demo/truth.csv" | grep -q '^t_s,roll_deg,pitch_deg,yaw_deg,' || fail "truth log header missing"
echo "2. emulation file parsed: muxes 70 71 answer, truth log written"

# 3
mkdir -p "$work/fx/sensors.d"
printf 'name = "s00"\nmounting_rpy_deg = [0, 0, 0]\n' >"$work/fx/sensors.d/s00.conf"
printf 'name = "s01"\nmounting_rpy_deg = [0, 0, 90]   # x of the sensor points right\n' >"$work/fx/sensors.d/s01.conf"
"$PYTHON3" - "$work/fx" <<'PY'
import json, math, sys
d = sys.argv[1]
D, H, Z, rate, epoch = 10.0, 16.0, 50.0, 20.0, 5.0
with open(d + "/truth.csv", "w") as f:
    f.write("t_s,roll_deg,pitch_deg,yaw_deg\n")
    for k in range(1001):                      # t = 10 .. 30 s, yaw = 20°/s · (t − 10), in (−180, 180]
        t = 10 + 0.02 * k
        y = math.fmod(rate * (t - 10) + 180, 360) - 180
        f.write("%.4f,0,0,%.4f\n" % (t, y))
with open(d + "/watch.jsonl", "w") as f:
    for k in range(150):                       # t = 11 .. 25.9 s
        t = 11 + 0.1 * k
        psi = math.radians(rate * (t - 10) - D)  # magnetic heading
        p = (H * math.cos(psi), -H * math.sin(psi), Z)        # platform frame
        s01 = (p[1], -p[0], p[2])                              # = Rz(90)ᵀ · p
        hd = math.degrees(psi) % 360
        sensors = [{"name": "s00", "time_us": int((t + epoch) * 1e6), "raw_uT": list(p), "heading_deg": (hd + 1.5) % 360},
                   {"name": "s01", "time_us": int((t + epoch) * 1e6), "raw_uT": list(s01), "heading_deg": (hd + 1.5) % 360}]
        f.write(json.dumps({"heading_deg": (hd - 0.5) % 360, "sensors": sensors}) + "\n")
PY
res=$("$PYTHON3" "$SOURCE_DIR/scripts/demo_headings.py" --watch "$work/fx/watch.jsonl" --truth "$work/fx/truth.csv" \
      --epoch-ns 5000000000 --declination 10 --sensors-dir "$work/fx/sensors.d" --from-t 10) || fail "demo_headings.py: $res"
echo "$res"
grep -Eq '^s00 +0\.00 +0\.00 +0\.00 +1\.50 +1\.50 +1\.50 +150$' <<<"$res" || fail "s00 line"
grep -Eq '^s01 +0\.00 +0\.00 +0\.00 +1\.50 +1\.50 +1\.50 +150$' <<<"$res" || fail "s01 line (mounting Rz(90) not applied?)"
grep -Eq '^array +0\.00 +0\.00 +0\.00 +0\.50 +0\.50 +0\.50 +150$' <<<"$res" || fail "array line"
echo "3. demo_headings.py: known errors recovered"
echo PASS
