#!/bin/bash
# Calibrations and samples leave and re-enter the daemon through magcalctl (paper platform, 12 sensors):
#   - report --all after a sweep: one self-contained HTML file, non-empty, with one <h2> section per sensor
#     (12), made from the daemon's data (Sensor1.GetSweepSamples: as many samples as the sweep used, a(dddd))
#   - GetSweepSamples is readable by uid nobody; ImportCalibration by nobody is AccessDenied (when root)
#   - export (JSON) -> reset of every sensor (all uncalibrated) -> import of the export: every sensor's
#     Bias and Correction are the exported numbers again (|Δ| <= 1e-9) and its State is ok; the stored file's
#     provenance says origin "import"
#   - import of an implausible calibration (nT taken for µT) is refused with InvalidArgument (its field norm
#     is out of range), nothing changes
source "$(dirname "$0")/daemon_harness.sh"
# The paper platform's sweep at twice its rate (120 °/s): the sphere is covered in ~27 s instead of ~49 s,
# and the fits are as good (the sweep test's truth margins stay the same there).
sed 's/^rate_dps = 60$/rate_dps = 120/' "$EMULATION" >"$WORK/platform.toml"
grep -q '^rate_dps = 120$' "$WORK/platform.toml" || fail "no sweep rate of 60 to double in $EMULATION"
EMULATION="$WORK/platform.toml"

start_bus
write_config
start_magcald
"$MAGCALCTL" --bus "$BUS_ADDR" calibrate --accept --json --timeout 110 >"$WORK/calibrate.json" 2>"$WORK/calibrate.err" ||
    fail "magcalctl calibrate --accept failed: $(cat "$WORK/calibrate.err")"
n_sensors=$(sensor_names | wc -l)

# ---- report from the daemon's data ----
"$MAGCALCTL" --bus "$BUS_ADDR" report --all --out "$WORK/report.html" --json >"$WORK/report.json" 2>"$WORK/report.err" ||
    fail "magcalctl report --all failed: $(cat "$WORK/report.err")"
[ -s "$WORK/report.html" ] || fail "report.html is empty"
sections=$(grep -c '<h2>' "$WORK/report.html" || true)
[ "$sections" = "$n_sensors" ] || fail "report.html has $sections <h2> sections, expected $n_sensors"
for s in $(sensor_names); do
    grep -q "<h2>$s</h2>" "$WORK/report.html" || fail "no section for $s in report.html"
done
grep -q '<svg' "$WORK/report.html" || fail "report.html has no figure"
samples=$("${BUSCTL[@]}" call $NAME $MPATH/sensors/s00 $SIFACE GetSweepSamples | awk '{print $2}')
used=$(python3 -c 'import json,sys; print([s["samples"] for s in json.load(open(sys.argv[1]))["sensors"] if s["name"]=="s00"][0])' "$WORK/report.json")
[ "$samples" -gt 100 ] && [ "$samples" = "$used" ] || fail "GetSweepSamples of s00 gave $samples samples, the report used $used"
log "report --all: $sections sections, s00 drawn from $samples sweep samples"

if [ "$(id -u)" = 0 ]; then
    out=$(setpriv --reuid=65534 --regid=65534 --clear-groups "${BUSCTL[@]}" call $NAME $MPATH/sensors/s01 $SIFACE GetSweepSamples 2>&1) ||
        fail "nobody cannot read GetSweepSamples: $out"
    out=$(setpriv --reuid=65534 --regid=65534 --clear-groups "${BUSCTL[@]}" call $NAME $MPATH $MIFACE ImportCalibration \
        sadadddsb s01 3 0 0 0 9 1 0 0 0 1 0 0 0 1 0 0 x false 2>&1) && fail "nobody could import a calibration"
    grep -Eqi "AccessDenied|Access denied" <<<"$out" || fail "nobody's ImportCalibration gave: $out"
fi

# ---- export -> reset -> import ----
dump_calibrations "$WORK/before.txt"
"$MAGCALCTL" --bus "$BUS_ADDR" export --format json --out "$WORK/export.json" || fail "magcalctl export failed"
for s in $(sensor_names); do
    "$MAGCALCTL" --bus "$BUS_ADDR" reset "$s" >/dev/null || fail "magcalctl reset $s failed"
done
for s in $(sensor_names); do
    st=$(sprop "$s" State)
    [ "$st" = 's "uncalibrated"' ] || fail "$s: State $st after reset"
done
"$MAGCALCTL" --bus "$BUS_ADDR" import "$WORK/export.json" >"$WORK/import.out" 2>&1 || fail "magcalctl import failed: $(cat "$WORK/import.out")"
grep -q "imported $n_sensors calibration(s)" "$WORK/import.out" || fail "import output: $(cat "$WORK/import.out")"
dump_calibrations "$WORK/after.txt"
python3 - "$WORK/before.txt" "$WORK/after.txt" <<'EOF' || fail "imported calibrations differ from the exported ones"
import json, sys
def load(p):
    out = {}
    for line in open(p):
        name, rest = line.split(" ", 1)
        dec = json.JSONDecoder()
        a, i = dec.raw_decode(rest.strip())
        b, _ = dec.raw_decode(rest.strip()[i:].strip())
        out[name] = a["data"] + b["data"]
    return out
before, after = load(sys.argv[1]), load(sys.argv[2])
assert before.keys() == after.keys()
worst = max(abs(x - y) for n in before for x, y in zip(before[n], after[n]))
print(f"largest difference after the round trip: {worst:.3g}")
sys.exit(0 if worst <= 1e-9 else 1)
EOF
for s in $(sensor_names); do
    st=$(sprop "$s" State)
    [ "$st" = 's "ok"' ] || fail "$s: State $st after import"
done
python3 -c 'import json,sys; p=json.load(open(sys.argv[1]))["current"]["provenance"]; assert p["origin"]=="import" and p["import_source"]=="magcalctl import "+sys.argv[2], p' \
    "$STATE/s00.json" "$WORK/export.json" || fail "stored provenance of s00 is not origin import from $WORK/export.json"
log "export -> reset -> import: $n_sensors calibrations restored"

# ---- an implausible one is refused ----
cat >"$WORK/bad.json" <<'EOF'
{"format": "magcald-calibration", "version": 1, "calibrations": [{"sensor": "s02", "bias_uT": [1, 2, 3], "correction": [[0.001, 0, 0], [0, 0.001, 0], [0, 0, 0.001]],
                   "field_norm_uT": 0.056, "sigma_uT": 0.0004}]}
EOF
rc=0
"$MAGCALCTL" --bus "$BUS_ADDR" import "$WORK/bad.json" >"$WORK/bad.out" 2>&1 || rc=$?
[ $rc -ne 0 ] || fail "an implausible calibration was imported"
# Hm 0.056 "µT" is outside every field on Earth: a range check, InvalidArgument (force would not help).
grep -q "InvalidArgument" "$WORK/bad.out" && grep -q "outside 1..200" "$WORK/bad.out" || fail "implausible import gave: $(cat "$WORK/bad.out")"
[ "$(sprop_json s02 Bias)" = "$(awk '$1 == "s02" {print $2}' "$WORK/after.txt")" ] || fail "s02's bias changed after a refused import"
stop_magcald
log "PASS"
