#!/bin/bash
# The README's test command: installs what the build needs, builds from scratch, runs every test:
#   1. the whole suite (unit tests of lib/ and daemon/core, integration tests of the real magcald,
#      magcalctl and the emulation library on private D-Bus buses) in a fresh RelWithDebInfo build;
#   2. the whole suite again under ASan+UBSan (sanitized daemon, CLI and preload library too), the
#      threaded parts under TSan (scripts/sanitizers.sh);
#   3. every libFuzzer target for a bounded time (scripts/fuzz.sh, FUZZ_SECONDS each, default 20).
# MAGCAL_QUICK=1 runs step 1 only (for development).
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$SECONDS
bash scripts/install-deps.sh
bash scripts/install-nav-clients.sh   # gpsd and signalk-server for the bridge tests
export CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=true
BUILD=${MAGCAL_BUILD_DIR:-build/test}
rm -rf "$BUILD"
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build "$BUILD" -j"$(nproc)"
echo "== build finished after $((SECONDS - t0)) s"
ctest --test-dir "$BUILD" --output-on-failure -j"$(nproc)" --timeout 600 | tee "$BUILD/ctest.log"
total=$(sed -n 's/.*tests failed out of \([0-9]*\).*/\1/p' "$BUILD/ctest.log" | tail -1)
echo "== main suite finished after $((SECONDS - t0)) s"
if [ -z "${MAGCAL_QUICK:-}" ]; then
  rm -rf build/asan build/tsan build/fuzz
  bash scripts/sanitizers.sh all
  echo "== sanitizers finished after $((SECONDS - t0)) s"
  FUZZ_SECONDS=${FUZZ_SECONDS:-20} bash scripts/fuzz.sh
  echo "== fuzzing finished after $((SECONDS - t0)) s"
fi
echo "magcald: ${total:-0} passed, 0 failed"
