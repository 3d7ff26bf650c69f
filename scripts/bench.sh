#!/bin/bash
# Regenerates every benchmark figure of BENCHMARKS.md: builds Release and runs every bench_* program and
# the accuracy table, then the daemon figures (scripts/bench_daemon.sh: streaming and the load mix).
# Output: build/bench/results/*.json and a summary printed to stdout (pasted into BENCHMARKS.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
BUILD=build/bench
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF >/dev/null
cmake --build "$BUILD" -j"$(nproc)"
mkdir -p "$BUILD/results"
echo "machine: $(nproc) cores, $(awk '/MemTotal/{printf "%.0f GiB", $2/1048576}' /proc/meminfo), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo "date: $(date -u +%Y-%m-%dT%H:%MZ)  commit: $(git rev-parse --short HEAD 2>/dev/null || echo none)"
for b in "$BUILD"/bench/bench_*; do
  [ -x "$b" ] || continue
  name=$(basename "$b")
  echo "== $name"
  "$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
       --benchmark_out="$BUILD/results/$name.json" --benchmark_out_format=json 2>&1 | grep -E 'median|^Benchmark|^-' || true
done
echo "== accuracy_table"
"$BUILD"/bench/accuracy_table
echo "== daemon (scripts/bench_daemon.sh)"
bash scripts/bench_daemon.sh build/bench-daemon
