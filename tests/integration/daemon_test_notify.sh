#!/bin/bash
# systemd notification with a fake NOTIFY_SOCKET (daemon_notify_listen) and WATCHDOG_USEC=1 s:
#   - READY=1 arrives exactly once, with a STATUS= sensor summary ("12 sensors: ...")
#   - WATCHDOG=1 pings arrive from the main loop at least every 0.5 s (half the watchdog interval)
#   - SIGTERM gives STOPPING=1 and exit 0
source "$(dirname "$0")/daemon_harness.sh"
: "${NOTIFY_LISTEN:?}"

start_bus
write_config
"$NOTIFY_LISTEN" "$WORK/notify.sock" 30 >"$WORK/notify.txt" &
LISTEN=$!
for _ in $(seq 50); do [ -S "$WORK/notify.sock" ] && break; sleep 0.05; done
export NOTIFY_SOCKET="$WORK/notify.sock" WATCHDOG_USEC=1000000
start_magcald
unset NOTIFY_SOCKET WATCHDOG_USEC
ready_seen() { grep -q "READY=1" "$WORK/notify.txt"; }
wait_for 5 "READY=1" ready_seen
grep -q "READY=1.*STATUS=12 sensors" "$WORK/notify.txt" || fail "READY=1 without a STATUS summary: $(grep READY "$WORK/notify.txt")"
grep -q "ready anyway" "$LOG" && fail "READY=1 came from the maximum wait, not from every sensor probed"
sleep 3
stop_magcald
wait "$LISTEN" || true
[ "$(grep -c 'READY=1' "$WORK/notify.txt")" = 1 ] || fail "READY=1 sent $(grep -c 'READY=1' "$WORK/notify.txt") times"
grep -q "STOPPING=1" "$WORK/notify.txt" || fail "no STOPPING=1 at SIGTERM"
pings=$(grep -c '^[0-9]* WATCHDOG=1$' "$WORK/notify.txt" || true)
gap=$(awk '/ WATCHDOG=1$/ { if (last != "") { d = $1 - last; if (d > max) max = d } last = $1 } END { print max + 0 }' "$WORK/notify.txt")
[ "$pings" -ge 6 ] || fail "only $pings WATCHDOG=1 pings in ~3.5 s"
[ "$gap" -le 600 ] || fail "WATCHDOG=1 pings $gap ms apart, more than half of WATCHDOG_USEC=1 s"
log "READY=1 once with '$(grep READY=1 "$WORK/notify.txt" | sed 's/.*STATUS=//')', $pings WATCHDOG=1 pings (max gap $gap ms), STOPPING=1"
log "PASS"
