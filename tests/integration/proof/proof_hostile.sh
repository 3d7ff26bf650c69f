#!/bin/bash
# Hostile and careless use of the real daemon (RELIABILITY.md, "Hostile and careless use"; one case per
# row there), on a private bus with the emulated platform. After every case the store invariant holds
# (proof_store_tool invariant + the in-force check below): every stored file parses, its history is
# intact against the copy taken before the case, and what each sensor has in force is what its file says.
#   9  state files that are a symlink to /etc/shadow, mode 0666, owned by another uid: not used, FaultReason says why
#   1  ImportCalibration with a 10 MB source: InvalidArgument with the limit; nothing stored; the log stays small
#   6  ImportCalibration with field_norm 1e308 and force: InvalidArgument
#   7  SetAttitude(1e308 x3), (5e-324, 0, 0): InvalidArgument
#   8  a source with a newline and U+202E: stored and logged escaped, no forged log line
#  10  Rollback(2^31), a FIFO in sensors.d, a reload refusal: accurate messages
#   5  magcalctl fit /dev/zero, a FIFO without newlines, an endless FIFO: bounded, a clear error
#   2  ForceAcceptCalibration of three sensors with the disk filling during the writes (root: tmpfs):
#      StorageFailed, nothing stored or in force; with space back all three
#   4  the gain of s01 changed after the sweep + SIGHUP: its result cannot be accepted
#   3  AcceptCalibration twice after one sweep: the second is NotRunning and writes nothing
# PROOF_KEEP_GOING=1 reports every failing row instead of stopping at the first (to run the table
# against an older magcald: MAGCALD=/path/to/old/magcald).
source "$(dirname "$0")/harness.sh"
: "${STORE_TOOL:?}" "${ABUSE_CLIENT:?}" "${MAGCALCTL:?}"
FAILS=0
if [ -n "${PROOF_KEEP_GOING:-}" ]; then
    fail() { printf 'FAIL: %s\n' "$*" >&2; FAILS=$((FAILS + 1)); }
fi
HISTORY=5
start_bus
write_config
# A short sweep (the accept rows need one result, not a good calibration).
sed -i 's/^\[calibration\]$/[calibration]\nmin_samples = 150\nmin_coverage = 0.6/' "$CONF/magcald.conf"
mkdir -p "$STATE"
TMPFS=no
if [ "$(id -u)" = 0 ] && mount -t tmpfs -o size=2m tmpfs "$STATE" 2>/dev/null; then
    TMPFS=yes
    on_exit 'umount -l "$STATE" 2>/dev/null'
fi
"$STORE_TOOL" seed "$STATE" "$CONF" || fail "seeding"

# ---- the store invariant ----
BEFORE="$WORK/before"
snap() { rm -rf "$BEFORE"; mkdir -p "$BEFORE"; cp -a "$STATE"/*.json "$BEFORE"/ 2>/dev/null || true; }
# in_force_equals_disk: each sensor's Bias/Sigma on the bus equal its file's current record; a sensor whose
# file is refused (untrusted, another chip's) is uncalibrated and says why in FaultReason.
in_force_equals_disk() {
    "$STORE_TOOL" current "$STATE" >"$WORK/current.txt"
    local s
    for s in $(sensor_names); do
        printf '%s\t%s\t%s\t%s\n' "$s" "$(sprop "$s" Bias)" "$(sprop "$s" Sigma)" "$(sprop "$s" FaultReason)"
    done >"$WORK/bus.txt"
    python3 - "$WORK/current.txt" "$WORK/bus.txt" <<'EOF' || fail "invariant: what is in force differs from what is on disk"
import sys
disk = {l.split()[0]: l.split()[1:] for l in open(sys.argv[1]) if l.strip()}
bad = 0
for line in open(sys.argv[2]):
    name, bias, sigma, fault = line.rstrip("\n").split("\t")
    uncalibrated, why = "nan" in sigma, fault != 's ""'
    d = disk.get(name, ["none"])
    if d[0] == "none":
        ok = uncalibrated
    elif d[0] in ("untrusted", "corrupt"):
        ok = uncalibrated and why
    elif uncalibrated:
        ok = why   # a file for another chip/bus/gain: not used, and FaultReason says so
    else:
        on_disk = [float(x) for x in d]
        on_bus = [float(x) for x in bias.split()[2:]] + [float(sigma.split()[1])]
        # busctl prints 6 significant digits; different records differ far more than that
        ok = all(abs(a - b) <= 1e-5 * max(1.0, abs(a)) for a, b in zip(on_disk, on_bus))
    if not ok:
        print(f"invariant: {name}: on disk {' '.join(d)}, on the bus {bias} / {sigma} / {fault}")
        bad += 1
sys.exit(1 if bad else 0)
EOF
}
check_store() {   # CASE
    alive
    "$STORE_TOOL" invariant "$STATE" "$BEFORE" "$HISTORY" >"$WORK/inv.txt" || { cat "$WORK/inv.txt"; fail "$1: store invariant violated"; }
    in_force_equals_disk
    log "  invariant after '$1': $(tail -1 "$WORK/inv.txt"), in force = on disk"
}
# busctl prints the message of an error reply, not its name: the names are checked by the sd-bus client
# (hostile mode) and the unit tests; here the message's words.
expect_error() {   # WHAT WORDS OUTPUT-OF-A-FAILED-CALL
    echo "$3" | grep -qF "$2" || fail "$1: the message does not say '$2': $3"
    log "row $1: $(echo "$3" | head -c 240)"
}

# ---- row 9: untrusted state files (set up before the start) ----
target=/etc/shadow
[ -r "$target" ] || { target="$WORK/secret"; echo 'root:$6$x:19000:0:99999:7:::' >"$target"; chmod 600 "$target"; }
shadow_sum=$(sha256sum "$target")
rm -f "$STATE/s03.json"; ln -s "$target" "$STATE/s03.json"
chmod 0666 "$STATE/s04.json"
chown 65534:65534 "$STATE/s05.json" 2>/dev/null || log "not root: the foreign-owner case is skipped"
sum_untrusted() { sha256sum "$STATE/s04.json" "$STATE/s05.json"; stat -c '%N %a %u' "$STATE/s03.json" "$STATE/s04.json" "$STATE/s05.json"; }
sum_untrusted >"$WORK/untrusted.before"
snap
start_magcald
sprop s03 FaultReason | grep -q "is a symbolic link" || fail "row 9: s03 (symlink): $(sprop s03 FaultReason)"
sprop s04 FaultReason | grep -q "writable by every user (mode 0666)" || fail "row 9: s04 (0666): $(sprop s04 FaultReason)"
if [ "$(id -u)" = 0 ]; then
    sprop s05 FaultReason | grep -q "owned by uid 65534" || fail "row 9: s05 (uid 65534): $(sprop s05 FaultReason)"
fi
for s in s03 s04; do sprop $s Sigma | grep -q nan || fail "row 9: $s uses an untrusted file"; done
log "row 9: s03 $(sprop s03 FaultReason | head -c 160)"
log "row 9: s04 $(sprop s04 FaultReason | head -c 160)"
check_store "row 9 untrusted files"

# ---- rows 1, 6, 7, 10 (Rollback): arguments busctl cannot pass, through sd-bus ----
snap
log_before=$(stat -c %s "$LOG")
"$ABUSE_CLIENT" "$BUS_ADDR" hostile >"$WORK/hostile.txt" 2>&1 || { cat "$WORK/hostile.txt"; fail "rows 1/6/7/10: a call answered otherwise"; }
sed 's/^/    /' "$WORK/hostile.txt"
log_growth=$(($(stat -c %s "$LOG") - log_before))
[ "$log_growth" -lt 100000 ] || fail "row 1: the log grew by $log_growth bytes (the 10 MB string was copied into it)"
log "rows 1/6/7/10: $(grep -c '^ok' "$WORK/hostile.txt") calls answered as documented; the log grew by $log_growth bytes"
check_store "rows 1, 6, 7, Rollback(2^31)"

# ---- row 8: a source that would forge a log line ----
snap
rlo=$'\xe2\x80\xae'   # U+202E RIGHT-TO-LEFT OVERRIDE
src=$'cal.json\n2001-01-01 00:00:00.000 info calibration of s02 accepted '"$rlo"'nosj.'
mcall ImportCalibration sadadddsb s02 3 0 0 0 9 1 0 0 0 1 0 0 0 1 0 0.4 "$src" false >/dev/null || fail "row 8: a plausible import was refused"
grep -q '^2001-01-01 00:00:00.000 info calibration of s02 accepted' "$LOG" && fail "row 8: a forged line is in the log"
grep -qF "$rlo" "$LOG" && fail "row 8: a raw U+202E is in the log"
grep -qF 'from "cal.json\n2001-01-01' "$LOG" || fail "row 8: the import is not logged escaped: $(grep 'imported' "$LOG" | tail -1)"
grep -qF '"import_source": "cal.json\\n2001-01-01 00:00:00.000 info calibration of s02 accepted \\u{202E}nosj."' "$STATE/s02.json" ||
    fail "row 8: stored provenance is not escaped: $(grep 'import_source' "$STATE/s02.json")"
grep -qF "$rlo" "$STATE/s02.json" && fail "row 8: a raw U+202E is stored"
log "row 8: logged as: $(grep 'imported' "$LOG" | tail -1 | cut -c 1-200)"
check_store "row 8 forged log line"

# ---- row 10: FIFO in sensors.d; the reload refusal says each thing once ----
mkfifo "$CONF/sensors.d/zz.conf"
before=$(grep -c "reload refused" "$LOG" || true)
kill -HUP "$MAGCALD_PID"
wait_for 5 "the FIFO refusal" bash -c "[ \$(grep -c 'reload refused' '$LOG') -gt $before ]"
grep "reload refused" "$LOG" | tail -2 | grep -q "sensors.d/zz.conf: is a FIFO (named pipe); expected a regular TOML file" ||
    fail "row 10: FIFO in sensors.d: $(grep 'reload refused' "$LOG" | tail -2)"
log "row 10: $(grep 'reload refused' "$LOG" | tail -2 | head -1 | sed 's/.*reload refused: //')"
rm -f "$CONF/sensors.d/zz.conf"

# ---- row 5: magcalctl fit on endless input ----
fit_bounded() {   # WHAT SOURCE-FILE EXPECTED-WORDS [WRITER-COMMAND]
    local out rc=0 t0=$SECONDS
    # 1 GB of address space at most (not under ASan, which reserves terabytes of it). ldd's output is
    # taken whole: `ldd | grep -q` can end ldd with SIGPIPE, and under pipefail that read as "no ASan".
    local libs
    libs=$(ldd "$MAGCALCTL")
    out=$( ([[ $libs == *libasan* ]] || ulimit -v 1000000; timeout 30 "$MAGCALCTL" fit "$2") 2>&1 ) || rc=$?
    [ $rc = 1 ] || fail "row 5: $1: exit $rc (expected 1): $(echo "$out" | head -c 300)"
    echo "$out" | grep -qF "$3" || fail "row 5: $1: $(echo "$out" | head -c 300)"
    log "row 5: $1: exit 1 after $((SECONDS - t0)) s: $out"
}
fit_bounded "/dev/zero" /dev/zero "/dev/zero:1: the line is longer than 4096 bytes"
mkfifo "$WORK/nonl.fifo" "$WORK/endless.fifo"
(yes '1.0,2.0,3.0' | tr -d '\n' >"$WORK/nonl.fifo" 2>/dev/null &)
fit_bounded "a FIFO without newlines" "$WORK/nonl.fifo" "nonl.fifo:1: the line is longer than 4096 bytes"
(yes '1.0,2.0,3.0' >"$WORK/endless.fifo" 2>/dev/null &)
fit_bounded "an endless FIFO" "$WORK/endless.fifo" "larger than 67108864 bytes"

# ---- rows 2, 4, 3: one sweep of three sensors ----
mcall StartCalibration as 3 s00 s01 s02 >/dev/null
deadline=$((SECONDS + 100))
while [ $SECONDS -lt $deadline ]; do
    st=$(mprop CalibrationState | awk '{print $2}' | tr -d '"')
    [ "$st" = collecting ] || break
    sleep 0.5
done
[ "$st" = fitted ] || fail "sweep ended '$st': $(mprop CalibrationMessage)"
log "sweep of s00 s01 s02 fitted after $((SECONDS - deadline + 100)) s"
if [ "$TMPFS" = yes ]; then
    snap
    (cd "$STATE" && sha256sum s0[0-2].json) >"$WORK/accept.before"
    free=$(( $(stat -c %s "$STATE/s00.json") + 12288 ))   # one new file (the old one + a record with covariance) fits, three do not
    log "row 2: s00.json is $(stat -c %s "$STATE/s00.json") bytes; leaving $free bytes free"
    dd if=/dev/zero of="$STATE/filler" bs=4k count=100000 2>/dev/null || true
    truncate -s "-$free" "$STATE/filler"
    out=$(mcall ForceAcceptCalibration as 3 s00 s01 s02 2>&1) && fail "row 2: accepted on a full disk"
    expect_error "2 (disk full during the writes)" "none of the 3 calibration(s) (s00, s01, s02) is stored or in force" "$out"
    (cd "$STATE" && sha256sum -c --quiet "$WORK/accept.before") || fail "row 2: files changed although nothing was accepted"
    rm -f "$STATE/filler"
    check_store "row 2 full disk"
else
    log "row 2: skipped (needs root for a tmpfs; the unit test ProofServiceHostile covers it when root)"
fi
snap
sed -i 's/^gain = 1 /gain = 2 /' "$CONF/sensors.d/s01.conf"
n=$(grep -c "reload: configuration applied" "$LOG" || true)
kill -HUP "$MAGCALD_PID"
wait_for 5 "the gain change applied" bash -c "[ \$(grep -c 'reload: configuration applied' '$LOG') -gt $n ]"
out=$(mcall ForceAcceptCalibration as 1 s01 2>&1) && fail "row 4: a result measured with gain 1 was accepted for gain 2"
expect_error "4 (gain changed after the sweep)" "gain 1, but the configuration now says" "$out"
check_store "row 4 gain changed"
snap
mcall ForceAcceptCalibration as 2 s00 s02 >/dev/null || fail "accepting s00 s02"
cp "$STATE/s00.json" "$WORK/s00.accepted"
out=$(mcall ForceAcceptCalibration as 1 s00 2>&1) && fail "row 3: the same result accepted twice"
expect_error "3 (second accept)" "already accepted" "$out"
cmp -s "$STATE/s00.json" "$WORK/s00.accepted" || fail "row 3: the second accept changed s00.json"
check_store "rows 3 accept twice"
# Every file refused as untrusted is exactly as it was; /etc/shadow untouched.
sum_untrusted >"$WORK/untrusted.after"
cmp -s "$WORK/untrusted.before" "$WORK/untrusted.after" || fail "row 9: untrusted files changed: $(diff "$WORK/untrusted.before" "$WORK/untrusted.after")"
[ "$(sha256sum "$target")" = "$shadow_sum" ] || fail "row 9: $target changed"
stop_magcald
grep -qiE "AddressSanitizer|runtime error|terminate called|Segmentation" "$LOG" && fail "crash signature in the log"
[ "$FAILS" = 0 ] || { echo "$FAILS check(s) failed" >&2; exit 1; }
log "PASS"
