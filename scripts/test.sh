#!/bin/bash
# The README's test command: installs what the build needs, builds from scratch, runs every test:
#   1. the whole suite (unit tests of lib/ and daemon/core, integration tests of the real magcald,
#      magcalctl and the emulation library on private D-Bus buses) in a fresh build with the Debian
#      package's flags (scripts/build-flags.sh: what ships is what is tested);
#   2. the whole suite again under ASan+UBSan (sanitized daemon, CLI and preload library too), the
#      threaded parts under TSan (scripts/sanitizers.sh);
#   3. every libFuzzer target for a bounded time (scripts/fuzz.sh, FUZZ_SECONDS each, default 20);
#   4. the README's first command in a fresh clone of this checkout (scripts/fresh-clone-demo.sh);
#   5. the Debian packages (scripts/build-deb.sh), linted, installed into a throwaway root and run
#      (scripts/test-deb.sh), then installed into a VM booted with Debian's kernel and systemd
#      (scripts/test-vm.sh). MAGCAL_TEST_DEB=0 leaves packages and VM out, MAGCAL_TEST_VM=0 the VM only.
#
# How it fits a 2-core machine (BENCHMARKS.md, "CI time"): the suites mostly wait on sockets and emulated
# time, so every later stage's *build* runs niced beside an earlier stage's *tests*: the ASan build beside
# the main suite; the TSan and fuzzing builds and runs and the VM beside the ASan suite. A niced build takes
# mostly the CPU the tests leave idle, so the tests see the machine nearly as if alone. The packages and
# the fresh-clone demo run in the background from the end of the main build (their builds hit the main
# build's ccache). At the end a table gives every stage's start, end and length.
# ctest runs at -j(3·nproc) (CTEST_JOBS) for the same reason: the main suite's tests took 235 s of CPU in
# 1 011 s of wall time at -j4 (BENCHMARKS.md); the proofs whose verdicts are about time stay RUN_SERIAL.
# MAGCAL_QUICK=1 runs the build and the main suite only (for development).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/ci-stages.sh
trap 'rc=$?; kill $(jobs -p) 2>/dev/null || true; stage_table; exit $rc' EXIT
TEST_DEB=${MAGCAL_TEST_DEB:-1}
TEST_VM=${MAGCAL_TEST_VM:-1}
[ -n "${MAGCAL_QUICK:-}" ] && TEST_DEB=0
# Priorities follow the critical path (build -> ASan build -> ASan suite -> TSan -> fuzzing): the suites'
# tests at 0, the builds of the next stages at 10 (a test that wakes gets ~90 % of a contended core), the
# packages at 19 (off the path: they only have to end before the run does).
NICE=(nice -n 10)
NICE_BG=(nice -n 19)

install_deps() {
    if [ "$TEST_DEB" = 1 ]; then bash scripts/install-deps.sh --packaging; else bash scripts/install-deps.sh; fi
    bash scripts/install-nav-clients.sh   # gpsd and signalk-server for the bridge tests
}
stage deps install_deps

export CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=true
BUILD=${MAGCAL_BUILD_DIR:-build/test}
main_build() {
    rm -rf "$BUILD"
    source scripts/build-flags.sh   # the package's flags: test what ships, share ccache with demo and .deb
    magcal_build_flags .
    # The benchmarks are no test's input (scripts/bench.sh builds them in its own folder).
    cmake -S . -B "$BUILD" -G Ninja "${MAGCAL_BUILD_FLAGS[@]}" -DMAGCAL_BENCHMARKS=OFF
    env "${MAGCAL_BUILD_ENV[@]}" cmake --build "$BUILD" -j"$(nproc)"
}
stage build main_build

main_suite() {
    ctest --test-dir "$BUILD" --output-on-failure -j"${CTEST_JOBS:-$((3 * $(nproc)))}" --timeout 600 | tee "$BUILD/ctest.log"
    [ "${PIPESTATUS[0]}" -eq 0 ]
}
if [ -n "${MAGCAL_QUICK:-}" ]; then
    stage "main suite" main_suite
    total=$(sed -n 's/.*tests failed out of \([0-9]*\).*/\1/p' "$BUILD/ctest.log" | tail -1)
    echo "magcald: ${total:-0} passed, 0 failed"
    exit 0
fi

# Background from here: the README's first command in a fresh clone, and the packages (then the VM).
rm -rf build/asan build/tsan build/fuzz
stage_bg "fresh-clone demo" build/fresh-clone.log bash scripts/fresh-clone-demo.sh
fresh_pid=$STAGE_PID
deb_pid=""
packages() {   # no -dbgsym package: no test reads it, and compressing it was ~90 s of CPU
    MAGCAL_DEB_OPTIONS=noautodbgsym "${NICE_BG[@]}" bash scripts/build-deb.sh && TEST_DEB_SKIP_BUILD=1 bash scripts/test-deb.sh
}
if [ "$TEST_DEB" = 1 ]; then
    stage_bg packages build/deb.log packages
    deb_pid=$STAGE_PID
fi
# The ASan build beside the main suite.
stage_bg "ASan build (nice 10)" build/asan-build.log "${NICE[@]}" bash scripts/sanitizers.sh asan-build
asan_build_pid=$STAGE_PID

stage "main suite" main_suite
total=$(sed -n 's/.*tests failed out of \([0-9]*\).*/\1/p' "$BUILD/ctest.log" | tail -1)

stage_wait "$asan_build_pid" build/asan-build.log "ASan build"
# The VM after the packages (it boots the .deb just built), beside the ASan suite, which mostly waits:
# beside the ASan build it took half the CPU of the critical path. qemu (TCG) at the builds' priority,
# so the suite's timing verdicts come first; the VM's checks allow for a slow guest.
vm_pid=""
if [ -n "$deb_pid" ]; then
    stage_wait "$deb_pid" build/deb.log packages
    grep -E '^(== |build-deb: .* after|PASS|test-deb:)' build/deb.log || true
    if [ "$TEST_VM" = 1 ]; then
        TEST_VM_SKIP_BUILD=1 stage_bg "VM (installed, systemd)" build/vm.log "${NICE[@]}" bash scripts/test-vm.sh
        vm_pid=$STAGE_PID
    fi
fi
# TSan and fuzzing beside the ASan suite (which mostly waits on emulated time): both builds first, then
# their runs, so the builds take the CPU the suite leaves idle and only the short runs can be left over
# when it ends. Run after it, TSan's tests and fuzzing were ≈ 7 min of the critical path; with the runs
# between the two builds, the fuzz build was (BENCHMARKS.md, "CI time"). Each keeps its own stage line;
# niced, so the ASan suite's timing verdicts come first.
later_stages() {
    stage "TSan build (nice 10)" "${NICE[@]}" bash scripts/sanitizers.sh tsan-build
    stage "fuzz build (nice 10)" env FUZZ_BUILD_ONLY=1 "${NICE[@]}" bash scripts/fuzz.sh
    stage "TSan" "${NICE[@]}" bash scripts/sanitizers.sh tsan-test
    stage fuzzing env FUZZ_SECONDS="${FUZZ_SECONDS:-20}" "${NICE[@]}" bash scripts/fuzz.sh
}
stage_bg "TSan + fuzzing (background)" build/later.log later_stages
later_pid=$STAGE_PID
stage "ASan+UBSan suite" bash scripts/sanitizers.sh asan-test
stage_wait "$later_pid" build/later.log "TSan + fuzzing"
grep -E '^(== |test_[a-z]+: |fuzz_)' build/later.log || true

if [ -n "$vm_pid" ]; then
    stage_wait "$vm_pid" build/vm.log "the VM stage"
    grep -E '^(== |   |PASS|FAIL|test-vm:)' build/vm.log || true
fi
stage_wait "$fresh_pid" build/fresh-clone.log "the README's first command in a fresh clone"
cat build/fresh-clone.log
echo "magcald: ${total:-0} passed, 0 failed"
