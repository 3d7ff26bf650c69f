#!/bin/bash
# The README's test command: installs what the build needs, builds from scratch, runs every test:
#   1. the whole suite (unit tests of lib/ and daemon/core, integration tests of the real magcald,
#      magcalctl and the emulation library on private D-Bus buses) in a fresh build with the Debian
#      package's flags (scripts/build-flags.sh: what ships is what is tested);
#   2. the whole suite again under ASan+UBSan (sanitized daemon, CLI and preload library too), the
#      threaded parts under TSan (scripts/sanitizers.sh);
#   3. every libFuzzer target for a bounded time (scripts/fuzz.sh, FUZZ_SECONDS each, default 20);
#   4. the README's first command in a fresh clone of this checkout (scripts/fresh-clone-demo.sh): it
#      mostly waits for the emulated sweep, so it runs in the background beside steps 2 and 3, and its
#      build hits the ccache of step 1;
#   5. the Debian packages (scripts/build-deb.sh, its build hits the ccache of step 1 too: same flags),
#      linted, installed into a throwaway root and run (scripts/test-deb.sh), also in the background
#      beside steps 2 and 3, followed in that same background job by
#   6. the packages installed in a Debian 12 VM under a real systemd, system bus and kernel
#      (scripts/test-vm.sh: qemu, i2c-stub, the hmc5843 IIO driver), output in build/vm.log.
#      MAGCAL_TEST_DEB=0 leaves 5 and 6 out, MAGCAL_TEST_VM=0 only 6.
# ctest runs at -j(2·nproc): the integration tests mostly wait on sockets and emulated time (the daemon
# takes ~1 % of a core), so two per core overlap their waits; the proof tests stay RUN_SERIAL.
# MAGCAL_QUICK=1 runs step 1 only (for development).
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$SECONDS
TEST_DEB=${MAGCAL_TEST_DEB:-1}
TEST_VM=${MAGCAL_TEST_VM:-1}
[ -n "${MAGCAL_QUICK:-}" ] && TEST_DEB=0
if [ "$TEST_DEB" = 1 ]; then bash scripts/install-deps.sh --packaging; else bash scripts/install-deps.sh; fi
bash scripts/install-nav-clients.sh   # gpsd and signalk-server for the bridge tests
export CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=true
BUILD=${MAGCAL_BUILD_DIR:-build/test}
rm -rf "$BUILD"
source scripts/build-flags.sh   # the package's flags: test what ships, share ccache with demo and .deb
magcal_build_flags .
cmake -S . -B "$BUILD" -G Ninja "${MAGCAL_BUILD_FLAGS[@]}"
env "${MAGCAL_BUILD_ENV[@]}" cmake --build "$BUILD" -j"$(nproc)"
echo "== build finished after $((SECONDS - t0)) s"
ctest --test-dir "$BUILD" --output-on-failure -j"$((2 * $(nproc)))" --timeout 600 | tee "$BUILD/ctest.log"
total=$(sed -n 's/.*tests failed out of \([0-9]*\).*/\1/p' "$BUILD/ctest.log" | tail -1)
echo "== main suite finished after $((SECONDS - t0)) s"
if [ -z "${MAGCAL_QUICK:-}" ]; then
  trap 'kill $(jobs -p) 2>/dev/null || true' EXIT   # the background steps end with this script
  bash scripts/fresh-clone-demo.sh >build/fresh-clone.log 2>&1 &
  fresh_pid=$!
  deb_pid=""
  if [ "$TEST_DEB" = 1 ]; then
    # exit 1: the packages failed, 3: the VM test failed
    { (bash scripts/build-deb.sh && TEST_DEB_SKIP_BUILD=1 bash scripts/test-deb.sh) >build/deb.log 2>&1 || exit 1
      [ "$TEST_VM" = 1 ] || exit 0
      TEST_VM_SKIP_BUILD=1 bash scripts/test-vm.sh >build/vm.log 2>&1 || exit 3; } &
    deb_pid=$!
  fi
  rm -rf build/asan build/tsan build/fuzz
  bash scripts/sanitizers.sh all
  echo "== sanitizers finished after $((SECONDS - t0)) s"
  FUZZ_SECONDS=${FUZZ_SECONDS:-20} bash scripts/fuzz.sh
  echo "== fuzzing finished after $((SECONDS - t0)) s"
  if [ -n "$deb_pid" ]; then
    deb_rc=0
    wait "$deb_pid" || deb_rc=$?
    grep -E '^(== |build-deb: .* after|PASS|test-deb:)' build/deb.log || true
    if [ $deb_rc -eq 3 ]; then
      grep -E '^(== |   |PASS|test-vm:)' build/vm.log || true
      echo "== the VM test failed (build/vm.log)"; exit 1
    fi
    [ $deb_rc -eq 0 ] || { tail -60 build/deb.log; echo "== the Debian packages failed (build/deb.log)"; exit 1; }
    echo "== Debian packages finished after $((SECONDS - t0)) s"
    if [ "$TEST_VM" = 1 ]; then
      grep -E '^(== |   |PASS|test-vm:)' build/vm.log || true
      echo "== VM test finished after $((SECONDS - t0)) s"
    fi
  fi
  fresh_rc=0
  wait "$fresh_pid" || fresh_rc=$?
  cat build/fresh-clone.log
  [ $fresh_rc -eq 0 ] || { echo "== the README's first command failed in a fresh clone"; exit 1; }
  echo "== fresh-clone demo finished after $((SECONDS - t0)) s"
fi
echo "magcald: ${total:-0} passed, 0 failed"
