#!/bin/bash
# Daemon figures for BENCHMARKS.md: the real magcald on the emulated paper platform (12 x
# HMC5843 at 50 Hz), private bus, measured from outside:
#   1. streaming: one client holds a stream claim for BENCH_SECONDS (default 30) -> daemon CPU time per
#      sensor-sample (/proc/PID/stat utime+stime over the summed SampleCount; and the scheduler's exact
#      run time, the threads' /proc/PID/task/*/schedstat, which has no 10-ms tick), resident memory (VmRSS),
#      latency from the acquisition deadline (Samples time_us, CLOCK_MONOTONIC) to the client's receipt
#      (p50, p99, max)
#   2. load: the same during a calibration sweep with 50 streamers, 20 property readers and one stuck
#      client (tests/integration/proof/proof_load.sh)
#   BENCH_CLIENTS=0: part 1 with no client instead (every sensor always_on, so samples flow unclaimed);
#   BENCH_LOAD=0: part 1 only.
# Usage: scripts/bench_daemon.sh [BUILD_DIR] (default build/bench-daemon, configured and built as needed)
# Output: a text report on stdout and in $BENCH_DAEMON_OUT (default BUILD_DIR/bench_daemon.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
B=${1:-build/bench-daemon}
OUT=${BENCH_DAEMON_OUT:-$B/bench_daemon.txt}
export CCACHE_BASEDIR=$SRC CCACHE_NOHASHDIR=true
if [ -z "${MAGCALD:-}" ]; then   # else: MAGCALD, EMU_PRELOAD, TRUTH_CHECK, LOAD_CLIENT given by the caller
    [ -f "$B/CMakeCache.txt" ] || cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAGCAL_BENCHMARKS=OFF >/dev/null
    cmake --build "$B" -j"${BUILD_JOBS:-2}" --target magcald magcalctl magcal_emu_preload daemon_truth_check proof_load_client >/dev/null
    B=$(cd "$B" && pwd)
    export MAGCALD=$B/daemon/magcald/magcald MAGCALCTL=$B/daemon/magcalctl/magcalctl
    export EMU_PRELOAD=$(ls "$B"/emulation/preload/*.so | head -1)
    export TRUTH_CHECK=$B/tests/integration/daemon_truth_check LOAD_CLIENT=$B/tests/integration/proof_load_client
fi
B=$(dirname "$(dirname "$(dirname "$MAGCALD")")")
export EMULATION=$SRC/config/emulation/paper-platform.toml SOURCE_DIR=$SRC
SECS=${BENCH_SECONDS:-30}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# 1. Streaming to one client.
bash -s "$SECS" "$tmp/stream.txt" "${BENCH_CLIENTS:-1}" <<'EOS'
source "$SOURCE_DIR/tests/integration/proof/harness.sh"
SECS=$1 OUTF=$2 CLIENTS=$3
start_bus
write_config
[ "$CLIENTS" = 0 ] && sed -i 's/^always_on = false/always_on = true/' "$CONF"/sensors.d/*.conf
start_magcald
pid=$MAGCALD_PID
if [ "$CLIENTS" = 0 ]; then sleep "$SECS" & else "$LOAD_CLIENT" --address "$BUS_ADDR" --streamers 1 --seconds "$SECS" >"$WORK/c.json" & fi
C=$!
sleep 2
n1=0; for s in $(sensor_names); do n1=$((n1 + $(samples "$s"))); done
w1=$(awk '/^voluntary_ctxt_switches/ {print $2}' "/proc/$pid/task/$pid/status")   # the loop thread's sleeps
run_ns() { cat /proc/"$1"/task/*/schedstat | awk '{s += $1} END {print s}'; }   # ns on a CPU, all threads
c1=$(cpu_ticks "$pid"); s1=$(run_ns "$pid"); t1=$EPOCHREALTIME; r1=$(rss_kb "$pid"); rmax=$r1
while kill -0 "$C" 2>/dev/null; do r=$(rss_kb "$pid"); [ "$r" -gt "$rmax" ] && rmax=$r; sleep 1; done
wait "$C"
w2=$(awk '/^voluntary_ctxt_switches/ {print $2}' "/proc/$pid/task/$pid/status")
c2=$(cpu_ticks "$pid"); s2=$(run_ns "$pid"); t2=$EPOCHREALTIME; r2=$(rss_kb "$pid")
n2=0; for s in $(sensor_names); do n2=$((n2 + $(samples "$s"))); done
md=0; for s in $(sensor_names); do md=$((md + $(missed "$s"))); done
hz=$(getconf CLK_TCK)
{
    echo "streaming, $CLIENTS client(s), 12 sensors x 50 Hz, ${SECS}s:"
    printf '  daemon CPU: %.2f s over %.1f s wall = %.1f %% of one core\n' "$(echo "($c2 - $c1) / $hz" | bc -l)" "$(echo "$t2 - $t1" | bc -l)" "$(echo "100 * ($c2 - $c1) / $hz / ($t2 - $t1)" | bc -l)"
    printf '  CPU per sensor-sample: %.1f us (%d samples, %.1f samples/s)\n' "$(echo "($c2 - $c1) / $hz * 1000000 / ($n2 - $n1)" | bc -l)" $((n2 - n1)) "$(echo "($n2 - $n1) / ($t2 - $t1)" | bc -l)"
    printf '  CPU per sensor-sample, scheduler run time: %.2f us\n' "$(echo "($s2 - $s1) / 1000 / ($n2 - $n1)" | bc -l)"
    printf '  loop thread wake-ups: %.2f per 20 ms cycle (%d voluntary context switches)\n' "$(echo "($w2 - $w1) / (($t2 - $t1) * 50)" | bc -l)" $((w2 - w1))
    echo "  RSS: ${r1} kB at start of window, max ${rmax} kB, ${r2} kB at end"
    echo "  missed deadlines (whole run): $md"
    [ "$CLIENTS" = 0 ] || python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); print("  latency deadline -> client: p50 %.3f ms, p99 %.3f ms, max %.3f ms over %d batches (%d entries); batches missing: %d" % (r["latency_ms_p50"], r["latency_ms_p99"], r["latency_ms_max"], r["latency_samples"], r["entries_total"], r["missing_max"]))' "$WORK/c.json"
} >"$OUTF"
stop_magcald
EOS

# 2. The load test's figures.
[ "${BENCH_LOAD:-1}" = 0 ] && : >"$tmp/load.txt" || BENCH_OUT="$tmp/load.txt" LOAD_SECONDS=$SECS bash tests/integration/proof/proof_load.sh >"$tmp/load.log" 2>&1 || { cat "$tmp/load.log"; echo "load test failed" >&2; }

{
    echo "# magcald daemon figures — scripts/bench_daemon.sh, $(date -u +%Y-%m-%dT%H:%MZ)"
    echo "# machine: $(nproc) CPUs, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(uname -r); load average $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "# build: $B ($(grep -m1 CMAKE_BUILD_TYPE: "$B/CMakeCache.txt" | cut -d= -f2)); emulated hardware via LD_PRELOAD (no real I2C timing)"
    cat "$tmp/stream.txt"
    echo "load (tests/integration/proof/proof_load.sh):"
    sed 's/^/  /' "$tmp/load.txt" 2>/dev/null || echo "  (load test did not produce figures)"
} | tee "$OUT"
