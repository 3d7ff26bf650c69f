#!/bin/bash
# magcald-bridge figures for BENCHMARKS.md: the real magcald on an emulated still platform with all twelve
# HMC5843 at 50 Hz (private bus; tests/integration/bridge_harness.sh), the bridge at 10 Hz with NMEA
# (HDG, HDT, HDM) over TCP to 16 connected, reading clients, NMEA over UDP and Signal K deltas over UDP
# (with the twelve per-sensor updates), for BENCH_SECONDS (default 60):
#   - bridge CPU: utime+stime from /proc/PID/stat over the run, as % of one core
#   - bridge memory: VmRSS at the end
#   - latency from a heading's acquisition cycle (Samples time_us, CLOCK_MONOTONIC) to its bytes handed to
#     every socket, p50/p99/max, as the bridge measures it per send (printed when it stops)
#   - what the 16 clients received (sentences per second each)
# Usage: scripts/bench_bridge.sh [BUILD_DIR] (default build/test; needs magcald, magcald-bridge,
# magcal_emu_preload, daemon_truth_check built there).
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
B=$(cd "${1:-build/test}" && pwd)
export MAGCALD=$B/daemon/magcald/magcald BRIDGE=$B/daemon/bridge/magcald-bridge
export EMU_PRELOAD=$(ls "$B"/emulation/preload/*.so | head -1) TRUTH_CHECK=$B/tests/integration/daemon_truth_check
export EMULATION=$SRC/config/emulation/paper-platform.toml SOURCE_DIR=$SRC WORLD_SENSORS=12
export BENCH_SECONDS=${BENCH_SECONDS:-60}
bash <<'EOS'
source "$SOURCE_DIR/tests/integration/bridge_harness.sh"
start_world
TCP=$(free_port tcp); UDP=$(free_port udp); SKU=$(free_port udp)
cat >"$BRIDGE_CONF" <<EOT
[dbus]
bus = "$BUS_ADDR"
[nmea]
rate_hz = 10
sentences = ["HDG", "HDT", "HDM"]
[nmea.tcp]
listen = "127.0.0.1:$TCP"
max_clients_per_peer = 16   # all 16 clients connect from 127.0.0.1
[nmea.udp]
send_to = "127.0.0.1:$UDP"
[signalk]
per_sensor = true
[signalk.udp]
send_to = "127.0.0.1:$SKU"
EOT
start_bridge
wait_heading 10
python3 - "$TCP" "$UDP" "$SKU" "$BENCH_SECONDS" >"$WORK/clients.txt" <<'EOP' &
import select, socket, sys, time
tcp, udp, sku, secs = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
conns = [socket.create_connection(("127.0.0.1", tcp)) for _ in range(16)]
us = []
for p in (udp, sku):
    u = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); u.bind(("127.0.0.1", p)); us.append(u)
lines = [0] * 16; dgrams = [0, 0]
t0 = time.monotonic()
while time.monotonic() - t0 < secs:
    r, _, _ = select.select(conns + us, [], [], 0.5)
    for s in r:
        d = s.recv(65536)
        if s in us: dgrams[us.index(s)] += 1
        else: lines[conns.index(s)] += d.count(b"\n")
el = time.monotonic() - t0
print("tcp clients: %d, sentences/s each: min %.1f max %.1f; nmea udp datagrams/s %.1f; signalk udp deltas/s %.1f"
      % (len(conns), min(lines) / el, max(lines) / el, dgrams[0] / el, dgrams[1] / el))
EOP
CL=$!
EXTRA_PIDS+=("$CL")
sleep 2
ticks=$(getconf CLK_TCK)
cpu() { awk '{print $14 + $15}' "/proc/$BRIDGE_PID/stat"; }
c0=$(cpu); t0=$(date +%s.%N)
sleep $((BENCH_SECONDS - 4))
c1=$(cpu); t1=$(date +%s.%N)
rss=$(awk '/^VmRSS/ {print $2}' "/proc/$BRIDGE_PID/status")
wait "$CL"
stop_bridge
python3 -c "import sys; c0,c1,t0,t1,hz=map(float,sys.argv[1:]); print('bridge CPU: %.3f %% of one core (%.2f s CPU in %.1f s)' % (100*(c1-c0)/hz/(t1-t0), (c1-c0)/hz, t1-t0))" "$c0" "$c1" "$t0" "$t1" "$ticks"
echo "bridge VmRSS: $rss KiB"
cat "$WORK/clients.txt"
grep -E "latency|tcp port|udp:" "$BRIDGE_LOG" | sed 's/^.*info[^ ]* //'
EOS
