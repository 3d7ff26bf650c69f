#!/bin/bash
# arm64: the cross-built packages checked against amd64, on an amd64 machine (not part of .ci/run: the
# cross build alone takes longer than CI can spare; figures in BENCHMARKS.md).
#   1. scripts/build-deb.sh --arch arm64 (cross build in a Debian 12 chroot) and scripts/build-deb.sh;
#   2. the arm64 `magcalctl fit --json` and `magcalctl field --json`, run under qemu-aarch64-static
#      (called directly, no binfmt; the arm64 libraries come from the chroot via -L), print JSON equal to
#      the amd64 output within 1e-9 relative, on the test recordings (the ALS test points, the real
#      HMC5883L recordings) and on WMM2025/IGRF14 at a few places and dates;
#   3. the arm64 magcald under qemu, with the arm64 preload library, on the emulated paper platform and
#      a private bus: --check-config passes, the sweep completes, a heading is published
#      (tests/packaging/emulated_run.sh).
# Env: ARM64_SKIP_BUILD=1 (use the .deb files in build/deb), MAGCAL_CROSS_ROOT (see build-deb.sh),
# REF_MAGCALCTL (an amd64 magcalctl to compare with instead of the amd64 package's, e.g. build/test's).
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
t0=$SECONDS
step() { echo "== $* ($((SECONDS - t0)) s)"; }
fail() { echo "test-arm64: FAILED: $*" >&2; exit 1; }
VERSION=$(sed -n 's/^project(magcald VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
ROOT=${MAGCAL_CROSS_ROOT:-$SRC/build/cross-arm64/root}

# ---- 1 ----------------------------------------------------------------------------------------------
if [ -z "${ARM64_SKIP_BUILD:-}" ]; then
    step "cross-building the arm64 packages"
    b0=$SECONDS
    bash scripts/build-deb.sh --arch arm64
    echo "arm64 package build: $((SECONDS - b0)) s"
    step "building the amd64 packages (the reference)"
    bash scripts/build-deb.sh
fi
W=$SRC/build/arm64-test
rm -rf "$W"
mkdir -p "$W"
ARCHES="amd64 arm64"
[ -n "${REF_MAGCALCTL:-}" ] && ARCHES=arm64   # the amd64 reference from a build tree instead of the deb
for a in $ARCHES; do
    for p in magcald magcald-emulation; do
        f=build/deb/${p}_${VERSION}_$a.deb
        [ -f "$f" ] || fail "missing $f (run without ARM64_SKIP_BUILD)"
        dpkg -x "$f" "$W/$a"
    done
done
QEMU=$(command -v qemu-aarch64-static || true)
if [ -z "$QEMU" ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends qemu-user-static >/dev/null
    QEMU=$(command -v qemu-aarch64-static) || fail "no qemu-aarch64-static"
fi
[ -d "$ROOT/lib/aarch64-linux-gnu" ] || fail "no arm64 libraries in $ROOT (made by build-deb.sh --arch arm64)"
Q=("$QEMU" -L "$ROOT")
ARM_CTL=$W/arm64/usr/bin/magcalctl
AMD_CTL=${REF_MAGCALCTL:-$W/amd64/usr/bin/magcalctl}
[ "$(od -A n -t x1 -j 18 -N 2 "$ARM_CTL" | tr -d ' ')" = b700 ] || fail "$ARM_CTL is not an arm64 (EM_AARCH64) ELF file"
"${Q[@]}" "$ARM_CTL" --version >/dev/null 2>&1 || "${Q[@]}" "$ARM_CTL" --help >/dev/null || fail "the arm64 magcalctl does not start under qemu"

# ---- 2 ----------------------------------------------------------------------------------------------
step "arm64 magcalctl fit and field under qemu against amd64"
MODELS=$W/arm64/usr/share/magcald/magnetic   # one model directory for both: "model_dir" is in the JSON
REAL=tests/data/real/sunsided_hmc5883l/set-2
ALS=tests/data/als/als_test_points_N1000_sigma0.39.csv
cases=(
    "fit --json $ALS"
    "fit --json --field-norm 56 $ALS"
    "fit --json --method ols --field-norm 56 $ALS"
    "fit --json --method sphere $ALS"
    "fit --json --lat 51.08 --lon -114.13 --alt 1100 --date 2026-12-12 --model-dir $MODELS $ALS"
    "fit --json --units G --columns mx_gauss,my_gauss,mz_gauss $REAL/full-sphere/hmc5883l_mag_derived.csv"
    "fit --json --units G --columns mx_gauss,my_gauss,mz_gauss $REAL/roll-and-tilt-at-45-90/hmc5883l_mag_derived.csv"
    "field --json --model-dir $MODELS --lat 51.08 --lon -114.13 --alt 1100 --date 2026-12-12"
    "field --json --model-dir $MODELS --lat -33.87 --lon 151.21 --date 2025.5"
    "field --json --model-dir $MODELS --lat 78.22 --lon 15.65 --alt 500 --date 2029-06-30"
    "field --json --model-dir $MODELS --model igrf14 --lat 0 --lon 0 --date 2020-01-01"
    "field --json --model-dir $MODELS --model igrf14 --lat 64.14 --lon -21.94 --date 2027-03-01"
)
sub() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", a - b }'; }
n=0
qemu_fit_s=0 native_fit_s=0
for c in "${cases[@]}"; do
    n=$((n + 1))
    read -r -a args <<<"$c"
    s0=$(date +%s.%N)
    ra=0 rb=0
    "$AMD_CTL" "${args[@]}" >"$W/case$n.amd64.json" 2>"$W/case$n.amd64.err" || ra=$?
    s1=$(date +%s.%N)
    "${Q[@]}" "$ARM_CTL" "${args[@]}" >"$W/case$n.arm64.json" 2>"$W/case$n.arm64.err" || rb=$?
    s2=$(date +%s.%N)
    [ $ra = $rb ] || fail "magcalctl $c: exit $ra on amd64, $rb on arm64"
    [ $ra = 0 ] || [ "${args[0]}" = fit ] || fail "magcalctl $c exited $ra: $(cat "$W/case$n.amd64.err")"
    res=$(python3 tests/packaging/json_close.py "$W/case$n.amd64.json" "$W/case$n.arm64.json" 1e-9) ||
        fail "magcalctl $c: arm64 differs from amd64:"$'\n'"$res"
    printf '%-2d %-100s exit %d, %s; amd64 %.3f s, arm64 under qemu %.3f s\n' "$n" "magcalctl $c" "$ra" "${res##*$'\n'}" \
        "$(sub "$s1" "$s0")" "$(sub "$s2" "$s1")"
    if [ "$n" = 6 ]; then native_fit_s=$(sub "$s1" "$s0"); qemu_fit_s=$(sub "$s2" "$s1"); fi
done
echo "$n cases: arm64 JSON = amd64 JSON within 1e-9 relative; fit of the 8190-sample full-sphere recording: amd64 $native_fit_s s, arm64 under qemu $qemu_fit_s s"

# ---- 3 ----------------------------------------------------------------------------------------------
step "arm64 magcald under qemu on the emulated platform"
A=$W/arm64
MA=aarch64-linux-gnu
MAGCALD=$A/usr/sbin/magcald MAGCALCTL=$A/usr/bin/magcalctl PRELOAD=$A/usr/lib/$MA/magcald/libmagcald-emu-preload.so \
EMULATION=$A/usr/share/magcald-emulation/paper-platform.toml EXAMPLES=$A/usr/share/doc/magcald/examples \
MODEL_DIR=$A/usr/share/magcald/magnetic RUN="${Q[*]}" PRELOAD_VIA=qemu \
    bash tests/packaging/emulated_run.sh || fail "the arm64 daemon under qemu"
echo "PASS: arm64 packages agree with amd64 and run under qemu ($((SECONDS - t0)) s)"
