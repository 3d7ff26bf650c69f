#!/bin/bash
# The Debian packages, built and installed for real (amd64, this machine's architecture):
#   1. scripts/build-deb.sh: magcald and magcald-emulation in build/deb/;
#   2. dpkg-deb --info: the dependencies are computed (${shlibs:Depends}: libc6, libsdbus-c++1, ...), and
#      debian/control names no library by hand;
#   3. dpkg-deb --contents: every file where Debian 12's policy and the README put it, the preload
#      library only in magcald-emulation; in /etc only magcald.conf (commented defaults) and the
#      sensors.d example, both listed in the conffiles;
#   4. lintian: no error and no warning (each one fixed or overridden with a comment in debian/);
#   5. a throwaway Debian 12 root (mmdebstrap, no systemd running, like a chroot or container):
#      `apt-get install ./magcald_*.deb ./magcald-emulation_*.deb` succeeds, the maintainer scripts
#      create the users and enable the unit without starting it; the installed daemon passes
#      --check-config and runs the emulated platform with the installed magcald-emulation: sweep and
#      heading (tests/packaging/emulated_run.sh); `apt-get remove` keeps /var/lib/magcald, purge removes it.
# Env: TEST_DEB_SKIP_BUILD=1 (use the .deb files in build/deb as they are), TEST_DEB_ROOT (the throwaway
# root, default build/deb-install/root; made anew each run from a cached base tarball).
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
t0=$SECONDS
step() { echo "== $* ($((SECONDS - t0)) s)"; }
fail() { echo "test-deb: FAILED: $*" >&2; exit 1; }
ARCH=$(dpkg --print-architecture)
VERSION=$(sed -n 's/^project(magcald VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)

# ---- 1 ----------------------------------------------------------------------------------------------
if [ -z "${TEST_DEB_SKIP_BUILD:-}" ]; then
    step "building the packages"
    bash scripts/build-deb.sh
fi
DEB=build/deb/magcald_${VERSION}_$ARCH.deb
EMU=build/deb/magcald-emulation_${VERSION}_$ARCH.deb
[ -f "$DEB" ] && [ -f "$EMU" ] || fail "missing $DEB or $EMU"

# ---- 2 ----------------------------------------------------------------------------------------------
step "dpkg-deb --info: computed dependencies"
for pkg in magcald magcald-emulation; do
    hand=$(awk -v p="$pkg" '/^Package:/ { in_p = ($2 == p) } in_p && /^Depends:/' debian/control)
    [ "$hand" = 'Depends: ${shlibs:Depends}, ${misc:Depends}' ] || fail "debian/control: $pkg has '$hand'"
done
dep=$(dpkg-deb --field "$DEB" Depends)
echo "magcald Depends: $dep"
for lib in 'libc6 (>= ' 'libsdbus-c++1' 'libsystemd0' 'libstdc++6' 'systemd | systemd-standalone-sysusers'; do
    grep -qF "$lib" <<<"$dep" || fail "magcald's Depends lacks $lib: $dep"
done
edep=$(dpkg-deb --field "$EMU" Depends)
echo "magcald-emulation Depends: $edep"
grep -qF 'libc6 (>= ' <<<"$edep" || fail "magcald-emulation's Depends lacks libc6: $edep"

# ---- 3 ----------------------------------------------------------------------------------------------
step "dpkg-deb --contents: file layout"
dpkg-deb --contents "$DEB" | awk '{print $6}' | sed 's|^\./|/|' >build/deb/magcald.contents
dpkg-deb --contents "$EMU" | awk '{print $6}' | sed 's|^\./|/|' >build/deb/magcald-emulation.contents
MA=$(dpkg-architecture -qDEB_HOST_MULTIARCH)
for f in /usr/sbin/magcald /usr/bin/magcalctl /usr/share/bash-completion/completions/magcalctl \
         /lib/systemd/system/magcald.service /usr/lib/sysusers.d/magcald.conf /lib/udev/rules.d/60-magcald-i2c.rules \
         /usr/share/dbus-1/system.d/org.magcald.Magcald1.conf /usr/share/dbus-1/system-services/org.magcald.Magcald1.service \
         /usr/share/dbus-1/interfaces/org.magcald.Manager1.xml /usr/share/dbus-1/interfaces/org.magcald.Sensor1.xml \
         /usr/share/magcald/magnetic/wmm2025.wmm /usr/share/magcald/magnetic/wmm2025.wmm.cof \
         /usr/share/magcald/magnetic/igrf14.wmm /usr/share/magcald/magnetic/igrf14.wmm.cof \
         /usr/share/doc/magcald/copyright /usr/share/doc/magcald/changelog.gz \
         /usr/share/doc/magcald/examples/magcald.conf /usr/share/doc/magcald/examples/sensors.d/s00.conf \
         /usr/share/doc/magcald/examples/sensors.d/s11.conf /usr/share/doc/magcald/examples/bridge.conf \
         /usr/sbin/magcald-bridge /lib/systemd/system/magcald-bridge.service \
         /usr/share/man/man8/magcald-bridge.8.gz; do
    grep -qx "$f" build/deb/magcald.contents || fail "magcald lacks $f"
done
for f in "/usr/lib/$MA/magcald/libmagcald-emu-preload.so" /usr/share/magcald-emulation/paper-platform.toml \
         /usr/share/magcald-emulation/single.toml /usr/share/magcald-emulation/i2c-stub.toml \
         /usr/libexec/magcald-emulation/magcald-stub-feeder /usr/share/doc/magcald-emulation/copyright; do
    grep -qx "$f" build/deb/magcald-emulation.contents || fail "magcald-emulation lacks $f"
done
! grep -q 'emu-preload\|magcald-emulation/' build/deb/magcald.contents || fail "magcald carries emulation files"
# /etc: only the commented defaults and the sensors.d example, both conffiles (an administrator's edit
# survives upgrades); never a sensor (*.conf in sensors.d) and not bridge.conf (its unit is not enabled).
etc_files=$(grep '^/etc/.*[^/]$' build/deb/magcald.contents | sort | tr '\n' ' ')
[ "$etc_files" = "/etc/magcald/magcald.conf /etc/magcald/sensors.d/00-example.conf.example " ] ||
    fail "magcald's files in /etc are: $etc_files"
grep -qx /etc/magcald/sensors.d/ build/deb/magcald.contents || fail "magcald lacks the directory /etc/magcald/sensors.d/"
conffiles=$(dpkg-deb --info "$DEB" conffiles 2>/dev/null | sort | tr '\n' ' ')
[ "$conffiles" = "/etc/magcald/magcald.conf /etc/magcald/sensors.d/00-example.conf.example " ] ||
    fail "magcald's conffiles are: '$conffiles'"
echo "/etc: magcald.conf and sensors.d/00-example.conf.example, both conffiles"
echo "$(wc -l <build/deb/magcald.contents) + $(wc -l <build/deb/magcald-emulation.contents) paths, all in place"

# ---- 4 ----------------------------------------------------------------------------------------------
step "lintian"
command -v lintian >/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends lintian >/dev/null; }
lintian --fail-on error,warning --display-info "$DEB" "$EMU" || fail "lintian reports errors or warnings"
echo "lintian: no errors, no warnings"

# ---- 5 ----------------------------------------------------------------------------------------------
step "installing into a throwaway Debian 12 root"
ROOT=${TEST_DEB_ROOT:-$SRC/build/deb-install/root}
BASE=$(dirname "$ROOT")/bookworm-base.tar
if [ ! -s "$BASE" ]; then
    command -v mmdebstrap >/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends mmdebstrap >/dev/null; }
    mkdir -p "$(dirname "$BASE")"
    mmdebstrap --quiet --variant=apt --format=tar --include=dbus-daemon,ca-certificates bookworm "$BASE.partial" \
        "deb http://deb.debian.org/debian bookworm main" "deb http://deb.debian.org/debian-security bookworm-security main" ||
        fail "mmdebstrap could not make the base root"
    mv "$BASE.partial" "$BASE"
fi
if mountpoint -q "$ROOT/proc" 2>/dev/null; then umount -l "$ROOT/proc"; fi
rm -rf "$ROOT"
mkdir -p "$ROOT"
tar -C "$ROOT" -xf "$BASE"
mount -t proc proc "$ROOT/proc"
trap 'umount -l "$ROOT/proc" 2>/dev/null || true' EXIT
source scripts/root-files.sh
copy_resolv_conf "$ROOT"
mkdir -p "$ROOT/test/debs" "$ROOT/test/tests" "$ROOT/test/scripts"
cp "$DEB" "$EMU" "$ROOT/test/debs/"
cp -r tests/packaging "$ROOT/test/tests/"
cp scripts/private-bus.sh "$ROOT/test/scripts/"
in_root() { chroot "$ROOT" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LANG=C.UTF-8 \
    DEBIAN_FRONTEND=noninteractive "$@"; }
[ ! -d "$ROOT/run/systemd/system" ] || fail "the throwaway root looks like a booted systemd"
in_root apt-get update -qq || fail "apt-get update in the root"
in_root apt-get install -y -q --no-install-recommends "/test/debs/$(basename "$DEB")" "/test/debs/$(basename "$EMU")" \
    >build/deb-install/apt-install.log 2>&1 || { tail -30 build/deb-install/apt-install.log; fail "apt-get install of the packages"; }
grep -E '^magcald: ' build/deb-install/apt-install.log || true
in_root getent passwd magcald >/dev/null || fail "no user magcald after install (sysusers)"
in_root getent group magcal >/dev/null || fail "no group magcal after install (sysusers)"
in_root getent passwd magcald-bridge >/dev/null || fail "no user magcald-bridge after install (sysusers)"
in_root id -nG magcald | grep -qw i2c || fail "magcald is not in group i2c: $(in_root id -nG magcald)"
in_root id -nG magcald-bridge | grep -qw magcal ||
    fail "magcald-bridge is not in group magcal (SetCourseReference): $(in_root id -nG magcald-bridge)"
[ -L "$ROOT/etc/systemd/system/multi-user.target.wants/magcald.service" ] || fail "magcald.service is not enabled"
[ -L "$ROOT/etc/systemd/system/dbus-org.magcald.Magcald1.service" ] || fail "the D-Bus alias of the unit is not enabled"
in_root sh -c 'ls /etc/magcald/sensors.d/*.conf' >/dev/null 2>&1 && fail "the package put sensors in /etc/magcald/sensors.d"
cmp -s "$ROOT/etc/magcald/magcald.conf" config/etc/magcald.conf || fail "the installed /etc/magcald/magcald.conf is not config/etc/magcald.conf"
# What a new user does first: one sensor file next to the shipped magcald.conf passes --check-config.
cp "$ROOT/etc/magcald/sensors.d/00-example.conf.example" "$ROOT/etc/magcald/sensors.d/s00.conf"
in_root /usr/sbin/magcald --config /etc/magcald --check-config || fail "the shipped magcald.conf + the example sensor fail --check-config"
rm "$ROOT/etc/magcald/sensors.d/s00.conf"
echo "installed without a running systemd: users magcald (in i2c) and magcal created, unit enabled, not started"

step "the installed magcald on the installed magcald-emulation"
in_root env MAGCALD=/usr/sbin/magcald MAGCALCTL=/usr/bin/magcalctl \
    PRELOAD="/usr/lib/$MA/magcald/libmagcald-emu-preload.so" EMULATION=/usr/share/magcald-emulation/paper-platform.toml \
    EXAMPLES=/usr/share/doc/magcald/examples bash /test/tests/packaging/emulated_run.sh || fail "the installed daemon on the emulation"

step "apt-get remove keeps the calibrations, purge removes them"
mkdir -p "$ROOT/var/lib/magcald"
echo '{}' >"$ROOT/var/lib/magcald/s00.json"
in_root apt-get remove -y -q magcald magcald-emulation >build/deb-install/apt-remove.log 2>&1 || { tail -20 build/deb-install/apt-remove.log; fail "apt-get remove"; }
[ -f "$ROOT/var/lib/magcald/s00.json" ] || fail "apt-get remove deleted /var/lib/magcald"
[ ! -e "$ROOT/usr/sbin/magcald" ] || fail "apt-get remove left /usr/sbin/magcald"
in_root apt-get purge -y -q magcald >>build/deb-install/apt-remove.log 2>&1 || { tail -20 build/deb-install/apt-remove.log; fail "apt-get purge"; }
[ ! -e "$ROOT/var/lib/magcald" ] || fail "apt-get purge left /var/lib/magcald"
echo "remove kept /var/lib/magcald/s00.json; purge removed /var/lib/magcald"
umount -l "$ROOT/proc" 2>/dev/null || true
echo "PASS: packages built, checked, installed, run and removed ($((SECONDS - t0)) s)"
