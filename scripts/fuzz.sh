#!/bin/bash
# Bounded libFuzzer run of every target in tests/fuzz (clang, ASan+UBSan, separate build dir).
#   scripts/fuzz.sh                 # CI: FUZZ_SECONDS (default 30) per target
#   FUZZ_SECONDS=600 scripts/fuzz.sh  # the longer run whose figures are in RELIABILITY.md
# Env: FUZZ_BUILD_DIR (build/fuzz), FUZZ_TARGETS (space-separated names, default all that built),
#      FUZZ_JOBS (parallel targets, default 1: the machine has 2 cores), FUZZ_BUILD_ONLY=1 (build the
#      targets and stop: scripts/test.sh builds them under `nice` beside other stages' tests).
# Each target starts from its seed corpus tests/fuzz/corpus/<target>/ (read-only) plus a working corpus
# in the build dir (kept between runs); a crash leaves crash-* in $FUZZ_BUILD_DIR/artifacts/<target>/
# and makes the script exit 1. A summary line per target: execs, exec/s, coverage (cov/ft), corpus size.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
BUILD=${FUZZ_BUILD_DIR:-build/fuzz}
SECONDS_PER=${FUZZ_SECONDS:-30}
ALL="csv_samples emulation_config config calibration_file dbus_args"
TARGETS=${FUZZ_TARGETS:-$ALL}

FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -gline-tables-only"
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
    CCACHE_BASEDIR=$SRC CCACHE_NOHASHDIR=true \
    cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release \
        -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
        -DCMAKE_C_FLAGS="$FLAGS" -DCMAKE_CXX_FLAGS="$FLAGS" -DCMAKE_CXX_FLAGS_RELEASE="-O1" \
        -DMAGCAL_FUZZ=ON -DMAGCAL_BENCHMARKS=OFF >/dev/null
fi
built=()
[ -n "${FUZZ_BUILD_ONLY:-}" ] && echo "== fuzz: building $TARGETS"
for t in $TARGETS; do
    if CCACHE_BASEDIR=$SRC CCACHE_NOHASHDIR=true cmake --build "$BUILD" -j"${BUILD_JOBS:-2}" --target "fuzz_$t" >"$BUILD/fuzz_$t.build.log" 2>&1; then
        built+=("$t")
    else
        echo "fuzz_$t: does not build (see $BUILD/fuzz_$t.build.log)"; tail -5 "$BUILD/fuzz_$t.build.log"
        [ -n "${FUZZ_ALLOW_MISSING:-}" ] || exit 1
    fi
done

[ -n "${FUZZ_BUILD_ONLY:-}" ] && { echo "== fuzz: built ${built[*]}"; exit 0; }

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
run_one() {
    local t=$1 work="$BUILD/corpus/$1" art="$BUILD/artifacts/$1/" dict=""
    mkdir -p "$work" "$art"
    [ -f "tests/fuzz/$t.dict" ] && dict="-dict=tests/fuzz/$t.dict"
    local log="$BUILD/fuzz_$t.log" rc=0
    "$BUILD/tests/fuzz/fuzz_$t" "$work" "tests/fuzz/corpus/$t" $dict -max_total_time="$SECONDS_PER" \
        -max_len=65536 -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 -artifact_prefix="$art" \
        >"$log" 2>&1 || rc=$?
    local execs cov ft units speed
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
    cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1 | cut -d' ' -f2)
    ft=$(grep -oE 'ft: [0-9]+' "$log" | tail -1 | cut -d' ' -f2)
    units=$(ls "$work" | wc -l)
    printf '%-18s %4ss  execs %-10s exec/s %-7s cov %-6s ft %-6s corpus %-5s %s\n' "$t" "$SECONDS_PER" \
        "${execs:-?}" "${speed:-?}" "${cov:-?}" "${ft:-?}" "$units" "$([ $rc -eq 0 ] && echo ok || echo "CRASH rc=$rc, see $log")"
    return $rc
}
pids=()
for t in "${built[@]}"; do
    if [ "${FUZZ_JOBS:-1}" -gt 1 ]; then
        run_one "$t" & pids+=($!)
        if [ ${#pids[@]} -ge "${FUZZ_JOBS}" ]; then wait "${pids[0]}" || status=1; pids=("${pids[@]:1}"); fi
    else
        run_one "$t" || status=1
    fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
