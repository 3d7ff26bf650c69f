#!/bin/bash
# Storage faults with the real daemon (root: the state directory is a small tmpfs it can fill and remount):
#   - a corrupt calibration file at start: the sensor says so (FaultReason names the file and "corrupt"),
#     is uncalibrated, the file is moved aside with every byte kept; the other sensors load theirs
#   - a read-only state directory: Rollback and ResetCalibration answer org.magcald.Error.StorageFailed
#     with a message, the calibration in force and every file stay as they were, the daemon runs on
#   - a full state directory (tmpfs filled up): the same with "No space left on device"
source "$(dirname "$0")/harness.sh"
: "${STORE_TOOL:?}"
[ "$(id -u)" = 0 ] || { echo "SKIP: needs root (mounts a tmpfs)"; exit 0; }
start_bus
write_config
mkdir -p "$STATE"
mount -t tmpfs -o size=2m tmpfs "$STATE" || { echo "SKIP: cannot mount a tmpfs"; exit 0; }
on_exit 'umount -l "$STATE" 2>/dev/null'
"$STORE_TOOL" seed "$STATE" "$CONF" || fail "seeding"
printf '{"format": "magcald-calibration", "version": 1, "sensor": "s04", "current": {"bias_uT": [1, 2' >"$STATE/s04.json"
cp "$STATE/s04.json" "$WORK/s04.corrupt.orig"
start_magcald
fr=$(sprop s04 FaultReason)
echo "$fr" | grep -q "corrupt" && echo "$fr" | grep -q "s04.json" || fail "s04 does not report its corrupt file: $fr"
sprop s04 CalibrationAge | grep -q nan || fail "s04 uses a corrupt calibration"
aside=$(ls "$STATE" | grep '^s04.json.corrupt-' | head -1)
[ -n "$aside" ] && cmp -s "$STATE/$aside" "$WORK/s04.corrupt.orig" || fail "corrupt file not kept byte for byte (moved to '$aside')"
sprop s05 CalibrationAge | grep -q nan && fail "s05 lost its calibration"
log "corrupt s04.json: reported ($fr), uncalibrated, kept as $aside; s05 loaded its own"

snapshot() { (cd "$STATE" && sha256sum *.json) >"$1"; }
expect_storage_failed() {   # WHAT PATTERN
    local out
    for call in "Rollback u 1" "ResetCalibration"; do
        # shellcheck disable=SC2086
        out=$("${BUSCTL[@]}" call "$NAME" "$MPATH/sensors/s05" "$SIFACE" $call 2>&1) && fail "$1: $call succeeded"
        echo "$out" | grep -qE "$2" || fail "$1: $call answered: $out"
    done
    alive
    log "$1: Rollback and ResetCalibration refused: $out"
}
snapshot "$WORK/before.sum"
age=$(sprop s05 CalibrationAge)
mount -o remount,ro "$STATE" || fail "remount ro"
expect_storage_failed "read-only state directory" "Read-only file system"
mount -o remount,rw "$STATE"
snapshot "$WORK/after.sum"
cmp -s "$WORK/before.sum" "$WORK/after.sum" || fail "files changed while read-only"
[ "$(sprop s05 CalibrationAge | cut -c1-4)" = "$(echo "$age" | cut -c1-4)" ] || fail "s05's calibration in force changed"

# Fill the file system, leaving less than one calibration file free.
dd if=/dev/zero of="$STATE/filler" bs=4k count=100000 2>/dev/null || true
expect_storage_failed "full state directory" "No space left on device|StorageFailed"
rm -f "$STATE/filler"
snapshot "$WORK/after2.sum"
cmp -s "$WORK/before.sum" "$WORK/after2.sum" || fail "files changed on a full disk"
ls -a "$STATE" | grep -q '\.tmp-' && fail "temp files left behind: $(ls -a "$STATE")"
"${BUSCTL[@]}" call "$NAME" "$MPATH/sensors/s05" "$SIFACE" Rollback u 1 >/dev/null || fail "Rollback fails after space is back"
log "space back: Rollback works again"
stop_magcald
log "PASS"
