#!/bin/bash
# The installed packages in their own habitat: a Debian 12 VM (qemu, TCG: no KVM needed) where systemd is
# PID 1, dbus-daemon serves the system bus with the installed policy, and the kernel's i2c-stub and hmc5843
# IIO driver give a real /dev/i2c-N and a real IIO device. Never systemd on this machine: only in the VM.
#
#   bash scripts/test-vm.sh [--exec FILE [--only-exec]] [--keep]
#
#   1. the image (cached): mmdebstrap --variant=apt of bookworm with systemd-sysv, dbus, udev, kmod,
#      i2c-tools, linux-image-amd64, initramfs-tools, procps, gpsd, jq, libnss-systemd and the computed
#      Depends of magcald and magcald-emulation (so the .deb files install offline inside), turned into an
#      ext4 image (mkfs.ext4 -d) with the kernel and a small initrd beside it, in build/vm/image-KEY
#      (KEY: a hash of the package list and of this script's image recipe; reused while it matches). The apt cache is kept in
#      build/vm/apt-cache between builds (sync-in/sync-out hooks). systemd-tmpfiles is diverted to a
#      no-op while the maintainer scripts run in the root (it once cleaned this machine's shared /tmp) and
#      restored afterwards; the build fails unless the real binary is back;
#   2. each run: a fresh qcow2 overlay on the image, a 9p share with the packages, the guest script
#      (tests/vm/guest.sh), the --exec file and a results folder; a unit in the image
#      (magcald-vm-test.service, after multi-user.target) mounts the share, runs the guest script and powers
#      off. The guest installs the packages, loads i2c-stub, starts magcald-stub-feeder (the emulated chips
#      of /usr/share/magcald-emulation/i2c-stub.toml played into the stub), binds the kernel's hmc5843
#      driver, writes the sensors and starts magcald, then runs its checks (tests/vm/guest.sh lists them).
#      The overlay is booted twice: the second boot checks that the calibrations survive a reboot, the
#      bridge under its own unit with the VM's gpsd, and remove/purge;
#   3. prints every check as PASS/FAIL and a summary with timings. Exit 0 only when every check passed.
#
# --exec FILE: after the install and `systemctl start magcald` (sensors fed and reading), FILE is copied
#   into the VM and run there as root; its output and exit status are printed here, and the script exits
#   with its status when it failed (else 1 if a check failed, else 0). The VM's own checks run too
#   unless --only-exec (one boot only).
# --keep: keep the run's overlay (build/vm/run/overlay.qcow2) and the image's root directory; the logs
#   (build/vm/run/console-N.log, build/vm/run/share/results/) are always kept.
# Env: TEST_VM_SKIP_BUILD=1 (use the .deb files in MAGCAL_DEB_OUT as they are; default: scripts/build-deb.sh
#   first), MAGCAL_DEB_OUT (default build/deb), MAGCAL_VM_DIR (default build/vm), MAGCAL_VM_BOOT_TIMEOUT
#   (seconds per boot, default 900: TCG on a loaded 2-core machine is slow), MAGCAL_VM_MEMORY (default 1536M), MAGCAL_DEBIAN_MIRROR.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
t_stage=$SECONDS
EXEC_FILE="" ONLY_EXEC=0 KEEP=0
while [ $# -gt 0 ]; do
    case $1 in
        --exec) EXEC_FILE=${2:?--exec needs a file}; shift 2 ;;
        --exec=*) EXEC_FILE=${1#--exec=}; shift ;;
        --only-exec) ONLY_EXEC=1; shift ;;
        --keep) KEEP=1; shift ;;
        -h|--help) sed -n '2,35p' "$0"; exit 0 ;;
        *) echo "test-vm: unknown argument $1 (usage: $0 [--exec FILE [--only-exec]] [--keep])" >&2; exit 2 ;;
    esac
done
[ "$ONLY_EXEC" = 0 ] || [ -n "$EXEC_FILE" ] || { echo "test-vm: --only-exec needs --exec FILE" >&2; exit 2; }
[ -z "$EXEC_FILE" ] || [ -f "$EXEC_FILE" ] || { echo "test-vm: --exec: no file $EXEC_FILE" >&2; exit 2; }
[ "$(id -u)" -eq 0 ] || { echo "test-vm: needs root (mmdebstrap --mode=root, mkfs.ext4 -d of a root-owned tree)" >&2; exit 2; }
[ "$(dpkg --print-architecture)" = amd64 ] || { echo "test-vm: the VM is amd64; run it on an amd64 machine" >&2; exit 2; }
step() { echo "== $* ($((SECONDS - t_stage)) s)"; }
die() { echo "test-vm: FAILED: $*" >&2; exit 1; }

VM_DIR=${MAGCAL_VM_DIR:-$SRC/build/vm}
DEB_DIR=${MAGCAL_DEB_OUT:-$SRC/build/deb}
BOOT_TIMEOUT=${MAGCAL_VM_BOOT_TIMEOUT:-900}
MEMORY=${MAGCAL_VM_MEMORY:-1536M}
MIRROR=${MAGCAL_DEBIAN_MIRROR:-http://deb.debian.org/debian}
VERSION=$(sed -n 's/^project(magcald VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
mkdir -p "$VM_DIR"

# ---- the packages -------------------------------------------------------------------------------------
if [ -z "${TEST_VM_SKIP_BUILD:-}" ]; then
    step "building the packages"
    MAGCAL_DEB_OUT=$DEB_DIR bash scripts/build-deb.sh
fi
DEB=$DEB_DIR/magcald_${VERSION}_amd64.deb
EMU=$DEB_DIR/magcald-emulation_${VERSION}_amd64.deb
[ -f "$DEB" ] && [ -f "$EMU" ] || die "missing $DEB or $EMU (scripts/build-deb.sh builds them)"

# ---- host tools ---------------------------------------------------------------------------------------
missing=()
for tool in qemu-system-x86_64:qemu-system-x86 qemu-img:qemu-utils mmdebstrap:mmdebstrap mkfs.ext4:e2fsprogs; do
    command -v "${tool%%:*}" >/dev/null || missing+=("${tool#*:}")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "test-vm: installing ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# ---- image recipe (everything from here to the end marker is part of the image's cache key) ------------
# libnss-systemd (priority standard, on every standard install): without it dbus-daemon drops the
# connection of a DynamicUser= service (magcald-bridge) to the system bus.
BASE_PACKAGES="systemd-sysv dbus udev kmod i2c-tools linux-image-amd64 initramfs-tools procps gpsd jq libnss-systemd"
depends_of() {   # the first alternative of each Depends entry, without versions
    dpkg-deb --field "$1" Depends | tr ',' '\n' | sed 's/|.*//; s/(.*)//; s/[[:space:]]//g' | grep -v '^$'
}
PACKAGES=$({ tr ' ' '\n' <<<"$BASE_PACKAGES"; depends_of "$DEB"; depends_of "$EMU"; } | grep -vx 'magcald' | sort -u | paste -sd, -)

write_hooks() {   # write_hooks DIR: the mmdebstrap hooks
    mkdir -p "$1"
    cat >"$1/essential.sh" <<'EOF'
#!/bin/sh
# Before the maintainer scripts of systemd, udev, dbus, ... run in the root: systemd-tmpfiles must never
# run outside the VM (it once cleaned the shared /tmp of the build machine). A no-op stands in for it.
set -eu
root=$1
for f in /bin/systemd-tmpfiles /usr/bin/systemd-tmpfiles; do
    chroot "$root" dpkg-divert --quiet --local --rename --divert "$f.magcald-vm" --add "$f"
done
printf '#!/bin/sh\n# magcald-vm no-op (scripts/test-vm.sh): systemd-tmpfiles never runs during the image build\nexit 0\n' \
    >"$root/usr/bin/systemd-tmpfiles"
chmod 755 "$root/usr/bin/systemd-tmpfiles"
[ -L "$root/bin" ] || cp -p "$root/usr/bin/systemd-tmpfiles" "$root/bin/systemd-tmpfiles"
# A small initrd (the kernel's postinst builds it): the root is virtio-blk ext4, nothing else is needed.
mkdir -p "$root/etc/initramfs-tools/conf.d"
echo MODULES=list >"$root/etc/initramfs-tools/conf.d/magcald-vm.conf"
printf '%s\n' virtio_pci virtio_blk ext4 crc32c_generic >"$root/etc/initramfs-tools/modules"
EOF
    cat >"$1/customize.sh" <<'EOF'
#!/bin/sh
# After every package is installed: the real systemd-tmpfiles back (checked), then the VM's own setup.
set -eu
root=$1 out=$2
for f in /usr/bin/systemd-tmpfiles /bin/systemd-tmpfiles; do
    if [ -f "$root$f" ] && grep -q 'magcald-vm no-op' "$root$f"; then rm -f "$root$f"; fi
done
for f in /bin/systemd-tmpfiles /usr/bin/systemd-tmpfiles; do
    chroot "$root" dpkg-divert --quiet --local --rename --remove "$f"
done
if chroot "$root" dpkg-divert --list | grep -q systemd-tmpfiles; then
    echo "customize: systemd-tmpfiles is still diverted" >&2; exit 1
fi
[ "$(head -c 4 "$root/bin/systemd-tmpfiles" | od -An -c | tr -d ' ')" = '177ELF' ] ||
    { echo "customize: /bin/systemd-tmpfiles is not the real (ELF) binary" >&2; exit 1; }
if chroot "$root" dpkg --verify systemd | grep systemd-tmpfiles; then
    echo "customize: /bin/systemd-tmpfiles differs from the systemd package's" >&2; exit 1
fi
echo "customize: the real systemd-tmpfiles is back ($(chroot "$root" dpkg -S /bin/systemd-tmpfiles))"

rm -f "$root/etc/dpkg/dpkg.cfg.d/99mmdebstrap"   # --dpkgopt's force-conf*: for the image build only
echo magcald-vm >"$root/etc/hostname"
printf '127.0.0.1 localhost magcald-vm\n::1 localhost ip6-localhost ip6-loopback\n' >"$root/etc/hosts"
echo '/dev/vda / ext4 rw,errors=remount-ro 0 1' >"$root/etc/fstab"
chroot "$root" passwd --delete root >/dev/null   # a console login when debugging with --keep
# Nothing the test does not need at boot (timers would only cost CPU under TCG).
for u in apt-daily.timer apt-daily-upgrade.timer dpkg-db-backup.timer e2scrub_all.timer fstrim.timer \
         systemd-networkd-wait-online.service getty@tty1.service; do
    ln -sf /dev/null "$root/etc/systemd/system/$u"
done
mkdir -p "$root/usr/local/sbin" "$root/mnt/share"
cat >"$root/usr/local/sbin/magcald-vm-run" <<'RUN'
#!/bin/sh
# The test share (qemu -virtfs mount_tag=share): the guest script, the packages, the results folder.
mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 share /mnt/share || exit 1
mkdir -p /mnt/share/results
exec /bin/bash /mnt/share/guest.sh >>/mnt/share/results/guest.log 2>&1
RUN
chmod 755 "$root/usr/local/sbin/magcald-vm-run"
cat >"$root/etc/systemd/system/magcald-vm-test.service" <<'UNIT'
[Unit]
Description=magcald VM test (scripts/test-vm.sh)
After=multi-user.target
# In [Unit], not [Service] (there they are ignored and the VM never stops).
SuccessAction=poweroff
FailureAction=poweroff

[Service]
Type=oneshot
ExecStart=/usr/local/sbin/magcald-vm-run
TimeoutStartSec=infinity
StandardOutput=journal+console

[Install]
WantedBy=multi-user.target
UNIT
ln -sf ../magcald-vm-test.service "$root/etc/systemd/system/multi-user.target.wants/magcald-vm-test.service"
cp "$root"/boot/vmlinuz-* "$out/vmlinuz"
cp "$root"/boot/initrd.img-* "$out/initrd.img"
EOF
    chmod 755 "$1/essential.sh" "$1/customize.sh"
}

build_image() {   # build_image DIR: the ext4 image, kernel and initrd in DIR
    local dir=$1 root=$1.root part=$1.partial cache=$VM_DIR/apt-cache
    # An interrupted mmdebstrap can leave proc, sys, devpts and dev/shm mounted in the root: never
    # remove through a mount (and never cross into another file system).
    if grep -q " $root/" /proc/mounts; then die "file systems still mounted under $root (umount them first): $(grep " $root/" /proc/mounts | cut -d' ' -f2 | tr '\n' ' ')"; fi
    rm -rf --one-file-system "$root" "$part"
    mkdir -p "$root" "$part" "$cache"
    write_hooks "$part/hooks"
    mmdebstrap --quiet --mode=root --variant=apt --format=directory --skip=essential/unlink \
        --dpkgopt=force-confdef --dpkgopt=force-confold \
        --include="$PACKAGES" \
        --setup-hook='mkdir -p "$1/var/cache/apt/archives/"' \
        --setup-hook="sync-in $cache /var/cache/apt/archives/" \
        --essential-hook="$part/hooks/essential.sh \"\$1\"" \
        --customize-hook="$part/hooks/customize.sh \"\$1\" $part" \
        --customize-hook="sync-out /var/cache/apt/archives $cache" \
        bookworm "$root" "deb $MIRROR bookworm main" "deb $MIRROR bookworm-updates main" \
        "deb ${MIRROR%/debian}/debian-security bookworm-security main" >"$part/mmdebstrap.log" 2>&1 ||
        { tail -30 "$part/mmdebstrap.log"; die "mmdebstrap could not make the VM root (log $part/mmdebstrap.log)"; }
    local mb
    mb=$(du -sm "$root" | cut -f1)
    mkfs.ext4 -q -F -L magcald-vm -d "$root" "$part/root.ext4" "$((mb + mb / 4 + 400))M"
    [ "$KEEP" = 1 ] || rm -rf --one-file-system "$root"
    rm -rf "$dir"
    mv "$part" "$dir"
}
# ---- end of image recipe ------------------------------------------------------------------------------

RECIPE=$(sed -n '/^# ---- image recipe/,/^# ---- end of image recipe/p' "$0")
KEY=$(printf '%s\n%s\n' "$PACKAGES" "$RECIPE" | sha256sum | cut -c1-16)
IMG=$VM_DIR/image-$KEY
t_image=$SECONDS
if [ -s "$IMG/root.ext4" ] && [ -s "$IMG/vmlinuz" ] && [ -s "$IMG/initrd.img" ]; then
    image_note="cached ($IMG)"
    step "VM image $KEY: cached"
else
    step "building the VM image $KEY (packages: $PACKAGES)"
    for old in "$VM_DIR"/image-*; do
        [ -e "$old" ] && [ "$old" != "$IMG" ] && rm -rf "$old"
    done
    build_image "$IMG"
    image_note="built in $((SECONDS - t_image)) s"
    echo "VM image: $(du -sm "$IMG/root.ext4" | cut -f1) MB ext4 (sparse: $(du -m --apparent-size "$IMG/root.ext4" | cut -f1) MB), initrd $(du -k "$IMG/initrd.img" | cut -f1) kB"
fi
t_image=$((SECONDS - t_image))

# ---- the run ------------------------------------------------------------------------------------------
RUN=$VM_DIR/run
rm -rf "$RUN"
mkdir -p "$RUN/share/debs" "$RUN/share/results"
cp "$DEB" "$EMU" "$RUN/share/debs/"
cp tests/vm/guest.sh "$RUN/share/guest.sh"
if [ -n "$EXEC_FILE" ]; then
    cp "$EXEC_FILE" "$RUN/share/exec"
    chmod 755 "$RUN/share/exec"
fi
[ "$ONLY_EXEC" = 0 ] || touch "$RUN/share/only-exec"
qemu-img create -q -f qcow2 -b "$IMG/root.ext4" -F raw "$RUN/overlay.qcow2"

boot_times=()
QEMU_PID=""
trap '[ -z "$QEMU_PID" ] || kill "$QEMU_PID" 2>/dev/null || true' EXIT   # a stopped script stops its VM
# no_timer_check: a loaded host once made the guest's early check of the 8254 timer through the IO-APIC
# fail under TCG ("Kernel panic - not syncing: IO-APIC + timer doesn't work!" at 0.036 s, boot 2 of a
# warm CI run beside TSan's tests); the check proves nothing about an emulated board.
boot() {   # boot N: one boot of the overlay, until the VM powers off (or the timeout)
    local n=$1 t0=$SECONDS started="" pid rc=0
    qemu-system-x86_64 -accel tcg,thread=multi -cpu max -smp 2 -m "$MEMORY" -nodefaults -display none \
        -serial "file:$RUN/console-$n.log" -no-reboot \
        -kernel "$IMG/vmlinuz" -initrd "$IMG/initrd.img" -append "root=/dev/vda rw console=ttyS0 panic=-1 quiet no_timer_check" \
        -drive "file=$RUN/overlay.qcow2,if=virtio,format=qcow2,cache=unsafe" \
        -virtfs "local,path=$RUN/share,mount_tag=share,security_model=none" \
        -device virtio-rng-pci -nic none &
    pid=$!
    QEMU_PID=$pid
    while kill -0 "$pid" 2>/dev/null; do
        if [ -z "$started" ] && [ -f "$RUN/share/results/boot-$n.started" ]; then
            started=$((SECONDS - t0))
            echo "   boot $n: the test unit started $started s after qemu"
        fi
        if [ $((SECONDS - t0)) -gt "$BOOT_TIMEOUT" ]; then
            echo "   boot $n: no power-off after $BOOT_TIMEOUT s: stopping qemu" >&2
            kill "$pid" 2>/dev/null || true
            rc=1
            break
        fi
        sleep 1
    done
    wait "$pid" 2>/dev/null || true
    QEMU_PID=""
    boot_times+=("boot $n: to test ${started:-?} s, whole $((SECONDS - t0)) s")
    [ -f "$RUN/share/results/boot-$n.done" ] || { echo "   boot $n: the guest script did not finish (console: $RUN/console-$n.log)" >&2; rc=1; }
    return $rc
}

show_new_checks() {   # the PASS/FAIL lines the guest wrote since the last call
    local f=$RUN/share/results/checks
    [ -f "$f" ] || return 0
    tail -n +"$((shown + 1))" "$f" | sed 's/^/   /'
    shown=$(wc -l <"$f")
}
shown=0
boots_ok=1
t_boots=$SECONDS
step "boot 1: install, start, checks"
boot 1 || boots_ok=0
show_new_checks
if [ "$ONLY_EXEC" = 0 ] && [ "$boots_ok" = 1 ]; then
    step "boot 2 (the same disk): after a reboot"
    boot 2 || boots_ok=0
    show_new_checks
fi
t_boots=$((SECONDS - t_boots))

exec_rc=0
if [ -n "$EXEC_FILE" ]; then
    echo "== --exec $EXEC_FILE: output"
    cat "$RUN/share/results/exec.out" 2>/dev/null || echo "(no output: it did not run)"
    exec_rc=$(cat "$RUN/share/results/exec.rc" 2>/dev/null || echo 125)
    echo "== --exec $EXEC_FILE: exit status $exec_rc"
fi

if [ "$boots_ok" = 0 ] || grep -q '^FAIL' "$RUN/share/results/checks" 2>/dev/null; then
    echo "---- the guest's log (tail; whole: $RUN/share/results/guest.log) ----"
    tail -n 60 "$RUN/share/results/guest.log" 2>/dev/null || true
    for c in "$RUN"/console-*.log; do
        [ -f "$c" ] && { echo "---- $c (tail) ----"; tail -n 15 "$c"; }
    done
fi
[ "$KEEP" = 1 ] || rm -f "$RUN/overlay.qcow2"

passed=$(grep -c '^PASS' "$RUN/share/results/checks" 2>/dev/null || true)
failed=$(grep -c '^FAIL' "$RUN/share/results/checks" 2>/dev/null || true)
echo "== summary: ${passed:-0} passed, ${failed:-0} failed; load $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
echo "   image: $image_note"
for b in "${boot_times[@]}"; do echo "   $b"; done
sed 's/^/   guest: /' "$RUN/share/results/timings" 2>/dev/null || true
echo "   VM stage: $((SECONDS - t_stage)) s (boots $t_boots s)"
[ "$exec_rc" = 0 ] || exit "$exec_rc"
[ "$boots_ok" = 1 ] && [ "${failed:-0}" = 0 ] && [ "${passed:-0}" -gt 0 ] || { echo "test-vm: FAILED"; exit 1; }
echo "PASS: the VM checks ($((SECONDS - t_stage)) s)"
