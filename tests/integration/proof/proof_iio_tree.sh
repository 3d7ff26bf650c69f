#!/bin/bash
# Hostile IIO trees through the real magcald (private bus, emulated I2C platform beside them): every
# hostile device is its own sensor, and each must fault with a FaultReason naming its file (and, for bad
# values, the value) while the twelve emulated HMC5843s and a good IIO device keep reading.
#   6  in_magn_x_raw is a FIFO: faulted at once ("is a FIFO"), not blocked in open(); a SIGHUP that
#      removes that sensor leaves D-Bus answering within 5 s; SIGTERM ends magcald within 5 s
#   7  in_magn_x_raw a symlink to /dev/zero, `name` a 3 GB sparse file: faulted ("symbolic link",
#      "longer than 4096 bytes"), no std::bad_alloc, the daemon's RSS stays under 100 MB
#   8  raw nan, inf, 1e300, 0x1p8; in_magn_scale 0, -0.001, 1e308: faulted naming file and value, never
#      State ok with a NaN or 1e299 µT field
source "$(dirname "$0")/harness.sh"
DEVS="$WORK/sys/bus/iio/devices"
# make_dev N NAME SCALE: a device reading (300, 100, 650) counts
make_dev() {
    local d="$DEVS/iio:device$1"
    mkdir -p "$d"
    echo "$2" >"$d/name"
    echo "$3" >"$d/in_magn_scale"
    echo 300 >"$d/in_magn_x_raw"; echo 100 >"$d/in_magn_y_raw"; echo 650 >"$d/in_magn_z_raw"
}
# name:file:value:expected text in FaultReason (tab separated). Device 0 is the good one.
CASES="fifo	in_magn_x_raw	FIFO	is a FIFO
zero	in_magn_x_raw	ZERO	is a symbolic link
huge	name	HUGE	longer than 4096 bytes
rawnan	in_magn_x_raw	nan	is not a raw count
rawinf	in_magn_y_raw	inf	is not a raw count
rawbig	in_magn_z_raw	1e300	is not a raw count
rawhex	in_magn_x_raw	0x1p8	is not a raw count
scale0	in_magn_scale	0	is zero
scaleneg	in_magn_scale	-0.001	is negative
scalebig	in_magn_scale	1e308	is not a scale"
make_dev 0 hmc5843 0.000007692
n=1
while IFS=$'\t' read -r name file value _; do
    make_dev $n hmc5843 0.000007692
    d="$DEVS/iio:device$n"
    case "$value" in
        FIFO) rm "$d/$file"; mkfifo "$d/$file" ;;
        ZERO) rm "$d/$file"; ln -s /dev/zero "$d/$file" ;;
        HUGE) truncate -s 3G "$d/$file" ;;
        *) echo "$value" >"$d/$file" ;;
    esac
    n=$((n + 1))
done <<<"$CASES"
# The good device's raw values change, as a measuring chip's do (else it is stuck).
put() { echo "$3" >"$1/.$2" && mv -f "$1/.$2" "$1/$2"; }
( k=0; while :; do put "$DEVS/iio:device0" in_magn_x_raw $((300 + k % 3)); k=$((k + 1)); sleep 0.05; done ) &
WRITER=$!
EXTRA_PIDS+=("$WRITER")

start_bus
write_config
sed -i 's/^always_on = .*/always_on = true/' "$CONF"/sensors.d/*.conf
iio_conf() { printf 'name = "%s"\nbackend = "iio"\niio_device = "%s"\nrate_hz = 10\nalways_on = true\n' "$1" "$2" >"$CONF/sensors.d/$1.conf"; }
iio_conf good "$DEVS/iio:device0"
n=1
while IFS=$'\t' read -r name _; do iio_conf "$name" "$DEVS/iio:device$n"; n=$((n + 1)); done <<<"$CASES"
start_magcald

# ---- every hostile sensor faults, naming its file (and value) ----
while IFS=$'\t' read -r name file value expect; do
    wait_for 20 "$name faulted" eval '[ "$(state '"$name"')" = faulted ]'
    reason=$(sprop "$name" FaultReason)
    grep -qF "$file" <<<"$reason" || fail "$name: FaultReason does not name $file: $reason"
    grep -qF "$expect" <<<"$reason" || fail "$name: FaultReason lacks '$expect': $reason"
    case "$value" in FIFO | ZERO | HUGE) ;; *) grep -qF -- "$value" <<<"$reason" || fail "$name: FaultReason does not give the value $value: $reason" ;; esac
    log "$name ($file = $value): $reason"
done <<<"$CASES"
# ... while the others read: the good IIO device at raw/1300 G, s00 on the emulated bus.
wait_for 20 "good reading" eval '[ "$(state good)" != faulted ] && [ "$(samples good)" -gt 5 ]'
awk '{ exit !($2 >= 23.0 && $2 <= 23.3 && $4 >= 49.9 && $4 <= 50.1) }' <<<"$(sprop good RawField)" ||
    fail "good RawField $(sprop good RawField), expected (23.1, 7.7, 50.0) µT"
c0=$(samples s00); g0=$(samples good)
sleep 1
[ "$(samples s00)" -gt "$c0" ] && [ "$(samples good)" -gt "$g0" ] || fail "s00 or good stopped reading beside the hostile tree"
rss=$(rss_kb "$MAGCALD_PID")
[ "$rss" -lt "${PROOF_RSS_LIMIT_KB:-100000}" ] || fail "magcald RSS $rss kB after reading the hostile tree"
log "every hostile device faulted naming its file; good and s00 read on; RSS $rss kB"
grep -q "bad_alloc\|terminate" "$LOG" && fail "the log shows an abort: $(grep -m1 'bad_alloc\|terminate' "$LOG")"

# ---- a SIGHUP that removes the FIFO sensor: D-Bus answers promptly ----
rm "$CONF/sensors.d/fifo.conf"
kill -HUP "$MAGCALD_PID"
t0=$(date +%s.%N)
wait_for 10 "the reload that removes fifo" grep -q "reload: configuration applied" "$LOG"
timeout 5 "${BUSCTL[@]}" get-property $NAME $MPATH $MIFACE Version >/dev/null || fail "D-Bus does not answer after the SIGHUP that removed fifo"
t1=$(date +%s.%N)
el=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
awk -v e="$el" 'BEGIN { exit !(e < 5) }' || fail "reload + a D-Bus answer took $el s"
"${BUSCTL[@]}" get-property $NAME $MPATH/sensors/fifo $SIFACE State >/dev/null 2>&1 && fail "fifo still on the bus after the reload"
log "SIGHUP removing fifo: applied and D-Bus answering after $el s"

# ---- SIGTERM ends magcald promptly ----
pid=$MAGCALD_PID
t0=$(date +%s.%N)
stop_magcald
el=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
awk -v e="$el" 'BEGIN { exit !(e < 5) }' || fail "SIGTERM took $el s"
log "SIGTERM: magcald (pid $pid) exited 0 after $el s"
log "PASS"
