#!/bin/bash
# Builds the Debian packages magcald and magcald-emulation (debian/: dh with CMake, debhelper compat 13)
# with `dpkg-buildpackage -us -uc -b` from Debian 12 packages only, and puts the .deb files in build/deb/.
#
#   bash scripts/build-deb.sh                 # for this machine's architecture
#   bash scripts/build-deb.sh --arch arm64    # cross-built on an amd64 machine
#
# Native: installs the build dependencies that debian/control names (apt-get build-dep) on this machine.
# Cross (arm64 on amd64): Debian 12's libgeographiclib-dev is not multiarch-co-installable, so installing
# its :arm64 build dependencies would remove the machine's own -dev package. The cross build therefore
# runs in a Debian 12 chroot (made once with mmdebstrap, kept in build/cross-arm64/root, amd64 + arm64
# dpkg architectures) with crossbuild-essential-arm64 and the multiarch :arm64 -dev packages.
# The source is copied (without build/ and .git) so the work tree gets no debian/ build litter.
# Env: MAGCAL_DEB_OPTIONS (more DEB_BUILD_OPTIONS; scripts/test.sh passes noautodbgsym: the -dbgsym
# package's xz compression took ~90 s of CPU and no test reads it), DEB_JOBS (parallel jobs, default nproc), MAGCAL_CROSS_ROOT (the chroot), MAGCAL_DEB_OUT
# (default build/deb). Exit 0 with the .deb paths printed; 1 when a step failed.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
HOST_ARCH=$(dpkg --print-architecture)
ARCH=$HOST_ARCH
while [ $# -gt 0 ]; do
    case $1 in
        --arch) ARCH=${2:?--arch needs amd64 or arm64}; shift 2 ;;
        --arch=*) ARCH=${1#--arch=}; shift ;;
        -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
        *) echo "build-deb: unknown argument $1 (usage: $0 [--arch amd64|arm64])" >&2; exit 2 ;;
    esac
done
case $ARCH in amd64|arm64) ;; *) echo "build-deb: --arch must be amd64 or arm64, not $ARCH" >&2; exit 2 ;; esac
OUT=${MAGCAL_DEB_OUT:-build/deb}
JOBS=${DEB_JOBS:-$(nproc)}
t0=$SECONDS
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive

apt_install() {   # apt_install PKG...: only what is missing, one apt-get update at most
    local missing=() p
    for p in "$@"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    echo "build-deb: installing ${missing[*]}"
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

copy_source() {   # copy_source DEST: the source tree without build output and git metadata
    rm -rf "$1"
    mkdir -p "$1"
    tar -C "$SRC" --exclude=./build --exclude=./.git --exclude='./obj-*' -cf - . | tar -C "$1" -xf -
}

collect() {   # collect DIR: move the .deb files dpkg-buildpackage wrote next to the source copy
    mkdir -p "$OUT"
    rm -f "$OUT"/magcald*_"$ARCH".deb "$OUT"/magcald*_"$ARCH".buildinfo "$OUT"/magcald*_"$ARCH".changes
    mv "$1"/magcald*_"$ARCH".deb "$1"/magcald*_"$ARCH".buildinfo "$1"/magcald*_"$ARCH".changes "$OUT"/
    echo "build-deb: $ARCH packages in $OUT after $((SECONDS - t0)) s:"
    ls -1 "$OUT"/magcald*_"$ARCH".deb
}

# Debian's cache of compiled objects is reused between package builds (debhelper points HOME elsewhere).
ccache_env() {
    command -v ccache >/dev/null || return 0
    export CCACHE_DIR=${CCACHE_DIR:-$(ccache -k cache_dir)}
}

if [ "$ARCH" = "$HOST_ARCH" ]; then
    apt_install dpkg-dev debhelper fakeroot
    if ! dpkg-checkbuilddeps >/dev/null 2>&1; then
        echo "build-deb: installing the build dependencies of debian/control"
        $SUDO apt-get update -qq
        $SUDO apt-get build-dep -y -qq "$SRC" >/dev/null
    fi
    WORK=$SRC/build/deb-src
    copy_source "$WORK/magcald"
    ccache_env
    export CCACHE_BASEDIR=$WORK/magcald CCACHE_NOHASHDIR=true
    (cd "$WORK/magcald" && DEB_BUILD_OPTIONS="nocheck parallel=$JOBS ${MAGCAL_DEB_OPTIONS:-}" dpkg-buildpackage -us -uc -b) \
        >"$WORK/build.log" 2>&1 || { tail -40 "$WORK/build.log"; echo "build-deb: dpkg-buildpackage failed (log $WORK/build.log)" >&2; exit 1; }
    collect "$WORK"
    exit 0
fi

# ---- cross build in a chroot --------------------------------------------------------------------
[ "$HOST_ARCH" = amd64 ] && [ "$ARCH" = arm64 ] || { echo "build-deb: cross builds only from amd64 to arm64" >&2; exit 2; }
ROOT=${MAGCAL_CROSS_ROOT:-$SRC/build/cross-arm64/root}
MIRROR=${MAGCAL_DEBIAN_MIRROR:-http://deb.debian.org/debian}
if [ ! -x "$ROOT/usr/bin/dpkg-buildpackage" ]; then
    apt_install mmdebstrap
    echo "build-deb: making the Debian 12 cross-build chroot $ROOT (once)"
    mkdir -p "$(dirname "$ROOT")"
    rm -rf "$ROOT.partial"
    mmdebstrap --quiet --variant=buildd --architectures=amd64,arm64 \
        --include=debhelper,crossbuild-essential-arm64,ccache,qemu-user-static \
        bookworm "$ROOT.partial" "deb $MIRROR bookworm main" "deb $MIRROR bookworm-updates main" \
        "deb ${MIRROR%/debian}/debian-security bookworm-security main"
    mv "$ROOT.partial" "$ROOT"
fi
mounted=()
unmount_all() {
    local m
    for m in "${mounted[@]}"; do umount -l "$m" 2>/dev/null || true; done
}
trap unmount_all EXIT
# mmdebstrap made the device nodes in $ROOT/dev; the build needs /proc too.
if ! mountpoint -q "$ROOT/proc"; then
    mount -t proc proc "$ROOT/proc"
    mounted+=("$ROOT/proc")
fi
source scripts/root-files.sh
copy_resolv_conf "$ROOT"
in_root() { chroot "$ROOT" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LANG=C.UTF-8 \
    DEBIAN_FRONTEND=noninteractive "$@"; }
copy_source "$ROOT/build/magcald"
# pkgconf:arm64 brings aarch64-linux-gnu-pkg-config, which dh's cmake passes to CMake; a native
# pkg-config also satisfies "pkg-config" in debian/control, so it is named here.
if ! in_root sh -c 'cd /build/magcald && dpkg-checkbuilddeps -a arm64 && dpkg-query -W pkgconf:arm64' >/dev/null 2>&1; then
    echo "build-deb: installing the :arm64 build dependencies of debian/control in the chroot"
    in_root apt-get update -qq
    in_root apt-get build-dep -y -qq -a arm64 /build/magcald >/dev/null
    in_root apt-get install -y -qq --no-install-recommends pkgconf:arm64 >/dev/null
fi
in_root sh -c "cd /build/magcald && CCACHE_DIR=/var/cache/ccache CCACHE_BASEDIR=/build/magcald CCACHE_NOHASHDIR=true \
    DEB_BUILD_OPTIONS='nocheck parallel=$JOBS' dpkg-buildpackage -a arm64 -us -uc -b" >"$ROOT/build/build.log" 2>&1 ||
    { tail -40 "$ROOT/build/build.log"; echo "build-deb: cross dpkg-buildpackage failed (log $ROOT/build/build.log)" >&2; exit 1; }
collect "$ROOT/build"
