#!/bin/bash
# The in-use monitor's cost per sensor-sample in the real daemon, for BENCHMARKS.md: magcald on the
# emulated paper platform (12 × HMC5843 at 50 Hz, tumbling: the sweep trajectory at 60 °/s, every A the
# identity so that the imported calibration b = the emulation's b_uT, A⁻¹ = I fits exactly), every sensor
# always_on and no client (the daemon's own sample path, no D-Bus serialisation), private bus.
#   1. paired runs, learn = "off" and "suggest" in alternating order (BENCH_PAIRS, default 3): daemon
#      CPU time (/proc/PID/task/*/schedstat: ns) per sensor-sample (summed SampleCount) over BENCH_SECONDS
#      (default 20) after a 10-s warm-up (the monitors judge from 5 s after the import). Both monitor
#      (learn = "off" monitors too, it only never learns): the pair says what learning adds;
#   2. one run with learn = "suggest" (BENCH_PERF_SECONDS) under `perf record -e cpu-clock -F 20000` (the daemon's on-CPU time,
#      unaffected by the machine's other load): the share of its samples in magcal::InUseMonitor::* and
#      Service's update_monitor, times the CPU per sensor-sample of that run = the monitor's cost.
# Usage: scripts/bench_monitor_daemon.sh BUILD_DIR (with magcald, magcal_emu_preload, daemon_truth_check
# built, e.g. build/test: the package's flags). Output: a text report on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
B=$(cd "${1:?usage: $0 BUILD_DIR}" && pwd)
export MAGCALD=$B/daemon/magcald/magcald MAGCALCTL=$B/daemon/magcalctl/magcalctl
EMU_PRELOAD=$(ls "$B"/emulation/preload/*.so | head -1)
export EMU_PRELOAD
export TRUTH_CHECK=$B/tests/integration/daemon_truth_check SOURCE_DIR=$SRC
export EMULATION=$SRC/config/emulation/paper-platform.toml
SECS=${BENCH_SECONDS:-20} PAIRS=${BENCH_PAIRS:-3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# run MODE PERF OUT: one daemon run; OUT gets "us_per_sample samples cpu_s ok_count monitor_share".
run() {
bash -s "$1" "$2" "$3" "$SECS" <<'EOS'
source "$SOURCE_DIR/tests/integration/daemon_harness.sh"
MODE=$1 PERF=$2 OUTF=$3 SECS=$4
start_bus
use_world --platform 'trajectory = "sweep"' --platform 'rate_dps = 60' --A identity
sed -i 's/^always_on = false/always_on = true/' "$CONF"/sensors.d/*.conf
sed -i "s/^\[calibration\]\$/[calibration]\nlearn = \"$MODE\"/" "$CONF/magcald.conf"
start_magcald
pid=$MAGCALD_PID
python3 -c '
import sys, tomllib
for s in tomllib.load(open(sys.argv[1], "rb"))["bus"][0]["sensor"]:
    print(s["name"], *s["b_uT"], s["noise_uT"])' "$EMULATION" | while read -r n bx by bz sg; do
    "${BUSCTL[@]}" -- call "$NAME" "$MPATH" "$MIFACE" ImportCalibration sadadddsb "$n" 3 "$bx" "$by" "$bz" 9 1 0 0 0 1 0 0 0 1 0 "$sg" bench true >/dev/null || fail "import $n"
done
sleep 10
count() { local n=0 s; for s in $(sensor_names); do n=$((n + $(sprop "$s" SampleCount | awk '{print $2}'))); done; echo $n; }
cpu_ns() { cat /proc/"$pid"/task/*/schedstat | awk '{ s += $1 } END { printf "%.0f", s }'; }   # on-CPU ns, every thread
n1=$(count); c1=$(cpu_ns)
if [ "$PERF" = 1 ]; then
    perf record -q -e cpu-clock -F 20000 -p "$pid" -o "$WORK/perf.data" -- sleep "$SECS" >/dev/null 2>&1
else
    sleep "$SECS"
fi
c2=$(cpu_ns); n2=$(count)
ok=0; for s in $(sensor_names); do [ "$(sprop "$s" Health)" = 's "ok"' ] && ok=$((ok + 1)); done
share=nan
if [ "$PERF" = 1 ]; then
    perf report -i "$WORK/perf.data" --no-children --sort sym --stdio -q 2>/dev/null >"$WORK/perf.txt" || true
    share=$(awk '/InUseMonitor|update_monitor/ { sub("%", "", $1); s += $1 } END { printf "%.3f", s + 0 }' "$WORK/perf.txt")
    perf report -i "$WORK/perf.data" --stdio 2>/dev/null | grep -m1 -i 'of event' | sed 's/^/    perf: /' >&2 || true
    grep -E 'InUseMonitor|update_monitor' "$WORK/perf.txt" | sed 's/^/    perf: /' >&2 || true
    head -8 "$WORK/perf.txt" | sed 's/^/    perf top: /' >&2
fi
awk -v c=$((c2 - c1)) -v n=$((n2 - n1)) -v ok="$ok" -v sh="$share" \
    'BEGIN { printf "%.3f %d %.3f %d %s\n", c / 1e3 / n, n, c / 1e9, ok, sh }' >"$OUTF"
stop_magcald
EOS
}

echo "in-use monitor through the daemon: 12 sensors x 50 Hz tumbling, always_on, no client, ${SECS} s per run, $(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg)"
diffs=()
for p in $(seq "$PAIRS"); do
    if [ $((p % 2)) = 1 ]; then order="off suggest"; else order="suggest off"; fi
    for m in $order; do
        run "$m" 0 "$tmp/$m.$p"
        read -r us n cpu ok _ <"$tmp/$m.$p"
        echo "  pair $p learn=$m: $us us per sensor-sample ($n samples, CPU $cpu s, Health ok $ok/12)"
    done
    d=$(awk -v a="$(cut -d' ' -f1 "$tmp/suggest.$p")" -v b="$(cut -d' ' -f1 "$tmp/off.$p")" 'BEGIN { printf "%.3f", a - b }')
    diffs+=("$d")
    echo "  pair $p: suggest - off = $d us per sensor-sample"
done
echo "  suggest - off per pair: ${diffs[*]} us; median $(printf '%s\n' "${diffs[@]}" | sort -g | awk '{a[NR] = $1} END { print a[int((NR + 1) / 2)] }') us"
SECS=${BENCH_PERF_SECONDS:-$SECS} run suggest 1 "$tmp/perf"
read -r us n cpu ok share <"$tmp/perf"
echo "  perf run learn=suggest: $us us per sensor-sample ($n samples, CPU $cpu s, Health ok $ok/12); InUseMonitor::* + update_monitor: $share % of the daemon's on-CPU samples"
echo "  => the monitor costs $(awk -v u="$us" -v s="$share" 'BEGIN { printf "%.3f", u * s / 100 }') us per sensor-sample in the daemon (goal <= 0.5 us)"
