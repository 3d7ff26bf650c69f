#!/bin/bash
# The test suite under sanitizers (g++, the project's normal compiler):
#   1. ASan + UBSan (-DMAGCAL_SANITIZE=ON, -O1) in build/asan: the whole ctest suite — unit tests and
#      the integration and proof tests, which run the sanitized magcald, magcalctl and emulation preload
#      library on private buses. SANITIZE_UNIT_ONLY=1 limits it to the unit-test programs (faster).
#   2. TSan (-DMAGCAL_TSAN=ON, -O1) in build/tsan: the threaded parts — test_daemon (acquisition
#      workers, sample queue, Service), test_io (per-bus locks), test_emu (shared emulated hardware).
# Usage: scripts/sanitizers.sh [asan|tsan|all|asan-build|asan-test|tsan-build|tsan-test]   (default all).
# The -build and -test halves let scripts/test.sh build under `nice` beside other stages' tests and run
# the tests afterwards. Exit 0 only when every run is clean.
# Env: SAN_JOBS (build jobs, default 2), SAN_TEST_JOBS (ctest -j, default 4: most of the suite waits on
# sockets and emulated time, as in the main suite), SAN_BUILD_ROOT (build/).
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
ROOT=${SAN_BUILD_ROOT:-build}
JOBS=${SAN_JOBS:-2}
TJOBS=${SAN_TEST_JOBS:-4}
WHAT=${1:-all}
export CCACHE_BASEDIR=$SRC CCACHE_NOHASHDIR=true
t0=$SECONDS

configure() {   # configure DIR OPTION
    [ -f "$1/CMakeCache.txt" ] && return 0
    cmake -S . -B "$1" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" \
        -D"$2"=ON -DMAGCAL_BENCHMARKS=OFF >"$1.configure.log" 2>&1 || { cat "$1.configure.log"; exit 1; }
}
# Test programs that exist in this checkout (one per tests/<module> with sources).
# A folder without sources (tests/vm, tests/packaging) is no program; the function's own status is 0 either
# way (a last folder without sources once made it return ls's 2, and `set -o pipefail` ended the ASan suite
# silently with exit 2).
unit_targets() {
    local d m
    for d in tests/*/; do
        m=$(basename "$d")
        case $m in integration|fuzz|data) continue ;; esac
        if compgen -G "$d*.cpp" >/dev/null; then echo "test_$m"; fi
    done
    return 0
}

asan_targets() {
    local targets
    targets=$(unit_targets | tr '\n' ' ')
    if [ -z "${SANITIZE_UNIT_ONLY:-}" ]; then targets="$targets all"; fi
    echo "$targets"
}

build_asan() {
    local B=$ROOT/asan
    mkdir -p "$ROOT"
    configure "$B" MAGCAL_SANITIZE
    echo "== ASan+UBSan: building $(asan_targets)"
    cmake --build "$B" -j"$JOBS" --target $(asan_targets)
}

test_asan() {
    local B=$ROOT/asan
    # detect_leaks: the tests must not leak either. The emulation preload is an ASan-built .so loaded
    # before libasan; verify_asan_link_order=0 lets that run (integration only).
    # quarantine_size_mb=64: freed memory is held 64 MiB deep (default 256 MiB) before reuse, still far
    # more than any use-after-free window in this code, and it bounds how far a sanitized daemon's RSS
    # can creep without a leak (with 256 MiB, proof.load measured +8.7 MB once and +98 MB on CI).
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:verify_asan_link_order=0:quarantine_size_mb=64
    export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    # proof.load bounds the daemon's RSS growth under load: the quarantine (64 MiB) plus as much again
    # for ASan's per-thread caches and size-class regions. LeakSanitizer checks leaks at exit.
    export PROOF_RSS_GROWTH_KB=131072
    export BRIDGE_RSS_GROWTH_KB=131072  # bridge.fault's flood, proof.bridge_hostile's 22 MB batch: the same reason
    # Absolute RSS bounds, for an ASan-built program's larger start (shadow, quarantine): proof.iio_tree
    # (100 MB plain; 161 MB measured under ASan) and ctl.import_bounded (64 MiB plain; ~100 MB at start).
    # proof.bridge_hostile's peak (64 MiB, the unit's MemoryMax, plain; 133 MB under ASan).
    export PROOF_RSS_LIMIT_KB=262144 CTL_RSS_LIMIT_KB=196608 BRIDGE_HWM_LIMIT_KB=262144
    # gnss.learn_from_driving drives 7 minutes by contract (checked in the main suite); here it drives 150 s,
    # past the first learned calibration (80-104 s measured) and through the same code: the sanitizers look
    # for memory and UB errors on the path, and the ASan suite is on CI's critical path.
    export LEARN_S=150
    # Only the unit tests of the programs built here (their gtest names start with "<module>."); other
    # ctest entries (ctl.*, docs.*, integration) need binaries this pass does not build.
    local modules label
    modules=$(unit_targets | sed 's/^test_//' | paste -sd'|')
    label=(-LE integration -R "^($modules)\.")
    [ -z "${SANITIZE_UNIT_ONLY:-}" ] && label=()
    echo "== ASan+UBSan: ctest"
    ctest --test-dir "$B" --output-on-failure -j"$TJOBS" --timeout 900 "${label[@]}"
    echo "== ASan+UBSan passed after $((SECONDS - t0)) s"
}

tsan_targets() {
    local targets="" t all
    all=" $(unit_targets | tr '\n' ' ') "
    for t in test_daemon test_io test_emu; do
        [[ $all == *" $t "* ]] && targets="$targets $t"
    done
    echo "$targets"
}

build_tsan() {
    local B=$ROOT/tsan
    mkdir -p "$ROOT"
    configure "$B" MAGCAL_TSAN
    echo "== TSan: building $(tsan_targets)"
    cmake --build "$B" -j"$JOBS" --target $(tsan_targets)
}

test_tsan() {
    local B=$ROOT/tsan targets
    targets=$(tsan_targets)
    export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:report_signal_unsafe=0
    # gcc 12's TSan cannot map its shadow with the kernel's 28+ bits of mmap randomisation: run without
    # ASLR (setarch -R), which changes nothing else.
    local norand=()
    if setarch "$(uname -m)" -R true 2>/dev/null; then norand=(setarch "$(uname -m)" -R); fi
    echo "== TSan: running"
    local rc=0
    for t in $targets; do
        local log=$B/$t.tsan.log
        if "${norand[@]}" "$B/tests/$t" --gtest_brief=1 >"$log" 2>&1; then
            echo "$t: $(grep -E '^\[  PASSED  \]' "$log" || echo passed) (TSan clean)"
        else
            rc=1
            echo "$t: FAILED under TSan (log $log)"
            grep -A30 -m3 -E 'WARNING: ThreadSanitizer|FAILED|FATAL' "$log" | head -80
        fi
    done
    [ $rc -eq 0 ] && echo "== TSan passed after $((SECONDS - t0)) s"
    return $rc
}

case $WHAT in
    asan) build_asan; test_asan ;;
    tsan) build_tsan; test_tsan ;;
    all) build_asan; test_asan; build_tsan; test_tsan ;;
    asan-build) build_asan ;;
    asan-test) test_asan ;;
    tsan-build) build_tsan ;;
    tsan-test) test_tsan ;;
    *) echo "usage: $0 [asan|tsan|all|asan-build|asan-test|tsan-build|tsan-test]" >&2; exit 2 ;;
esac
