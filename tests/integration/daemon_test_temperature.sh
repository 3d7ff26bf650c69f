#!/bin/bash
# Temperature compensation through the real daemon: an HMC5983 (h0) and a QMC5883L (q1), both with a bias
# temperature coefficient ([platform.temperature], tempco_uT_per_C about 0.1 µT/°C per axis, t0_c 25), and an
# HMC5843 (h2, no thermometer, no tempco) on the sweeping platform of tests/data/emulation/qmc-mixed.toml's
# kind (120 °/s). Sweep 1 at 15 °C, sweep 2 at 40 °C (the test rewrites the temperature file between them),
# both accepted; then 10 °C while the platform stands still. Known answers:
#   - Temperature reads 15 / 40 / 10 °C on h0 and q1 (the QMC5883L's relative TOUT is anchored at offset 0, as
#     the emulated chip's is), NaN on h2; the stored sweeps record 15 and 40 °C in their provenance (History,
#     and the temp_C column of `magcalctl history`)
#   - after the second sweep TemperatureCoefficients of h0 and q1 are the emulated tempco within 0.012 µT/°C
#     per axis; h2's is NaN×3
#   - at 10 °C, 30 °C below the calibration in force, every sensor's Field (mean over ~2 s of the still
#     phase) is within 0.4 µT of the truth log's field (uncompensated, h0 and q1 would be off by about
#     |c|·30 ≈ 5 µT)
# Platform time runs from just before magcald starts (the daemon creates the world): the test's clock is
# ahead of it by the start-up (< 1 s), which the still phase's margins absorb.
source "$(dirname "$0")/daemon_harness.sh"
SWEEP_S=${TEMPERATURE_SWEEP_S:-72}   # platform time the sweeping ends: both sweeps (about 31 s each) fit before it

TEMP_FILE="$WORK/temperature"
echo 15 >"$TEMP_FILE"
cat >"$WORK/world.toml" <<EOT
[platform]
seed = 5
field_ned_uT = [15.85, 3.75, 52.66]
truth_log = "$WORK/truth.csv"
temperature = { file = "$TEMP_FILE" }
[[platform.phase]]
trajectory = "sweep"
rate_dps = 120
seconds = $SWEEP_S
[[platform.phase]]
trajectory = "still"
attitude_deg = [2, -3, 40]

[[bus]]
number = 1
muxes = [0x70]

[[bus.sensor]]
name = "h0"
chip = "hmc5983"
mux = 0x70
channel = 0
A = [[0.9904, 0.0072, -0.0079], [0.0072, 1.0076, -0.0055], [-0.0079, -0.0055, 1.0080]]
b_uT = [1.21, 0.68, 3.40]
noise_uT = 0.2
tempco_uT_per_C = [0.1, -0.1, 0.1]

[[bus.sensor]]
name = "q1"
chip = "qmc5883l"
mux = 0x70
channel = 1
address = 0x0d
mounting_rpy_deg = [0, 0, 90]
A = [[1.0450, 0.0210, -0.0150], [0.0210, 0.9720, 0.0120], [-0.0150, 0.0120, 1.0310]]
b_uT = [12.40, -8.70, 21.30]
noise_uT = 0.2
tempco_uT_per_C = [-0.1, 0.08, 0.1]

[[bus.sensor]]
name = "h2"
chip = "hmc5843"
mux = 0x70
channel = 2
mounting_rpy_deg = [0, 0, 180]
A = [[1.0112, -0.0061, 0.0043], [-0.0061, 0.9951, 0.0088], [0.0043, 0.0088, 1.0164]]
b_uT = [2.75, -1.90, 0.85]
noise_uT = 0.2
EOT
EMULATION="$WORK/world.toml"

start_bus
write_config
rm -f "$CONF"/sensors.d/*.conf
conf() {   # conf NAME CHANNEL YAW CHIP-LINES
    printf 'device = "/dev/i2c-1"\nmux = { address = 0x70, channel = %s }\nmounting_rpy_deg = [0, 0, %s]\n%b' \
        "$2" "$3" "$4" >"$CONF/sensors.d/$1.conf"
}
conf h0 0 0 'chip = "hmc5983"\ngain = 1\nrate_hz = 75\n'   # the HMC5983's rates: 30, 75, ...
conf q1 1 90 'chip = "qmc5883l"\naddress = 0x0d\nrange_gauss = 2\noversampling = 512\nrate_hz = 50\n'
conf h2 2 180 'chip = "hmc5843"\ngain = 1\nrate_hz = 50\n'

T0=$EPOCHREALTIME
now() { awk -v a="$EPOCHREALTIME" -v b="$T0" 'BEGIN { printf "%.1f", a - b }'; }
start_magcald
# A stream claim (magcalctl watch) keeps the chips measuring between the sweeps: Temperature and Field
# need fresh samples.
"$MAGCALCTL" --bus "$BUS_ADDR" watch --json --rate 1 --seconds 200 >/dev/null 2>"$WORK/watch.err" &
WATCH=$!
EXTRA_PIDS+=("$WATCH")

temp_of() { sprop "$1" Temperature | awk '{print $2}'; }
near() { awk -v x="$1" -v y="$2" -v t="$3" 'BEGIN { exit !(x == x + 0 && (x - y < t && y - x < t)) }'; }
last3() { awk '{ print $(NF - 2), $(NF - 1), $NF }'; }   # Field is (ddd), the coefficients ad 3 ...
temp_is() { near "$(temp_of "$1")" "$2" "$3"; }

wait_for 10 "h0 reading 15 °C" temp_is h0 15 0.05
wait_for 5 "q1 reading 15 °C" temp_is q1 15 0.05
[ "$(temp_of h2)" = nan ] || fail "h2 (HMC5843, no thermometer) Temperature is $(temp_of h2), expected nan"
log "Temperature at 15 °C: h0 $(temp_of h0), q1 $(temp_of q1), h2 $(temp_of h2)"

SWEEP_WAIT_S=60 sweep_and_accept
log "sweep 1 accepted at platform t ≈ $(now) s"
echo 40 >"$TEMP_FILE"
sleep 1.5   # the emulation looks at the file every 0.1 s, the HMC5983's TEMP_OUT is read once a second
SWEEP_WAIT_S=60 sweep_and_accept
log "sweep 2 accepted at platform t ≈ $(now) s (the platform sweeps until $SWEEP_S s)"
echo 10 >"$TEMP_FILE"
awk -v t="$(now)" -v s="$SWEEP_S" 'BEGIN { exit !(t < s - 1) }' || fail "sweep 2 ended after the platform stopped sweeping"

for s in h0 q1; do
    "${BUSCTL[@]}" --json=short call "$NAME" "$MPATH/sensors/$s" "$SIFACE" History |
        python3 -c 'import json,sys; f=json.loads(json.load(sys.stdin)["data"][0]); print(" ".join("%.3f" % r["provenance"].get("temperature_c", float("nan")) for r in [f["current"]] + f["history"]))' \
        >"$WORK/history-$s.txt" || fail "History of $s is not the JSON expected"
    log "$s: History temperatures $(cat "$WORK/history-$s.txt")"
done
"$MAGCALCTL" --bus "$BUS_ADDR" history h0 >"$WORK/history-h0.table" || fail "magcalctl history h0 failed"
grep -Eq '^current .* 40\.0 ' "$WORK/history-h0.table" && grep -Eq '^1 .* 15\.0 ' "$WORK/history-h0.table" ||
    fail "magcalctl history h0 does not show 40.0 and 15.0 °C: $(cat "$WORK/history-h0.table")"

# The still phase: wait for it (and for the temperature to settle at 10 °C), then read Field for ~2 s.
while awk -v t="$(now)" -v s="$SWEEP_S" 'BEGIN { exit !(t < s + 1.5) }'; do sleep 0.2; done
wait_for 15 "h0 reading 10 °C" temp_is h0 10 0.05
wait_for 5 "q1 reading 10 °C" temp_is q1 10 0.05
: >"$WORK/fields.txt"
for _ in $(seq 10); do
    for s in h0 q1 h2; do printf '%s %s\n' "$s" "$(sprop "$s" Field | last3)" >>"$WORK/fields.txt"; done
    sleep 0.2
done
{
    for s in h0 q1 h2; do printf 'coeff %s %s\n' "$s" "$(sprop "$s" TemperatureCoefficients | last3)"; done
    for s in h0 q1 h2; do printf 'temp %s %s\n' "$s" "$(temp_of "$s")"; done
    for s in h0 q1; do printf 'history %s %s\n' "$s" "$(cat "$WORK/history-$s.txt")"; done
} >>"$WORK/fields.txt"
kill "$WATCH" 2>/dev/null || true

python3 - "$WORK/fields.txt" "$WORK/truth.csv" "$SWEEP_S" "$EMULATION" <<'EOP' || fail "temperature compensation answers differ (files in $WORK)"
import csv, math, sys, tomllib
lines = [l.split() for l in open(sys.argv[1]) if l.strip()]
still_from = float(sys.argv[3]) + 0.5
world = tomllib.load(open(sys.argv[4], "rb"))
tempco = {s["name"]: s.get("tempco_uT_per_C", [0, 0, 0]) for s in world["bus"][0]["sensor"]}
bad = []
def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok: bad.append(what)
rows = [r for r in csv.DictReader(l for l in open(sys.argv[2]) if not l.startswith("#")) if float(r["t_s"]) >= still_from]
check(len(rows) > 10, "%d truth rows in the still phase" % len(rows))
truth = [sum(float(r["platform_%s_uT" % a]) for r in rows) / len(rows) for a in "xyz"] if rows else [math.nan] * 3
print("truth field, platform frame: [%.3f, %.3f, %.3f] µT" % tuple(truth))
for s in ("h0", "q1", "h2"):
    f = [list(map(float, l[1:4])) for l in lines if l[0] == s]
    mean = [sum(v[i] for v in f) / len(f) for i in range(3)]
    err = math.dist(mean, truth)
    c = tempco[s]
    print("%s: Field [%.3f, %.3f, %.3f] µT (mean of %d reads); uncompensated the bias would be off by %.2f µT" %
          (s, *mean, len(f), 30 * math.hypot(*c)))
    check(err <= 0.4, "%s: |Field − truth| = %.3f µT at 10 °C (at most 0.4)" % (s, err))
coeff = {l[1]: [float(x) for x in l[2:5]] for l in lines if l[0] == "coeff"}
temp = {l[1]: float(l[2]) for l in lines if l[0] == "temp"}
hist = {l[1]: [float(x) for x in l[2:]] for l in lines if l[0] == "history"}
for s in ("h0", "q1"):
    d = max(abs(a - b) for a, b in zip(coeff[s], tempco[s]))
    check(d <= 0.012, "%s: TemperatureCoefficients [%.4f, %.4f, %.4f] == tempco %s within %.4f (0.012)" % (s, *coeff[s], tempco[s], d))
    check(abs(temp[s] - 10) <= 0.05, "%s: Temperature %.3f °C == 10" % (s, temp[s]))
    check(len(hist[s]) == 2 and abs(hist[s][0] - 40) <= 0.05 and abs(hist[s][1] - 15) <= 0.05,
          "%s: History temperature_c %s == [40, 15]" % (s, hist[s]))
check(all(math.isnan(x) for x in coeff["h2"]), "h2: TemperatureCoefficients %s are NaN×3 (no thermometer)" % coeff["h2"])
check(math.isnan(temp["h2"]), "h2: Temperature is NaN")
sys.exit(1 if bad else 0)
EOP
stop_magcald
log "PASS"
