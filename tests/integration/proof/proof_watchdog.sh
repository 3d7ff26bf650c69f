#!/bin/bash
# The systemd watchdog, against a fake NOTIFY_SOCKET (notify_listener.py) with WATCHDOG_USEC = 1 s:
#   - READY=1 and STATUS= arrive; WATCHDOG=1 pings arrive while the loop turns, never more than
#     WATCHDOG_USEC apart (systemd kills at WATCHDOG_USEC; the daemon pings every third of it)
#   - the main loop stalled (SIGSTOP of the daemon for 3 s): no ping during the stall, so the listener's
#     largest gap exceeds WATCHDOG_USEC and a real systemd would have noticed; pings resume after SIGCONT
#   - SIGHUP: RELOADING=1 followed by READY=1; SIGTERM: STOPPING=1 and exit 0
source "$(dirname "$0")/harness.sh"

start_bus
write_config
NLOG="$WORK/notify.log"
python3 "$PROOF_DIR/notify_listener.py" "$WORK/notify.sock" "$NLOG" 80 &
LISTENER=$!
EXTRA_PIDS+=("$LISTENER")
for _ in $(seq 50); do [ -S "$WORK/notify.sock" ] && break; sleep 0.1; done
export NOTIFY_SOCKET="$WORK/notify.sock" WATCHDOG_USEC=1000000
start_magcald
unset NOTIFY_SOCKET WATCHDOG_USEC
wait_for 5 "READY=1 on the notify socket" grep -q "READY=1" "$NLOG"
grep -q "^[0-9.]* STATUS=" "$NLOG" || fail "no STATUS= line: $(head "$NLOG")"
log "READY=1 and $(grep -m1 STATUS= "$NLOG" | cut -d' ' -f2-)"
sleep 4
# gaps START END: largest gap between consecutive WATCHDOG=1 in [START, END] (wall-clock seconds).
gaps() { awk -v a="$1" -v b="$2" '$2 == "WATCHDOG=1" && $1 >= a && $1 <= b { if (p) { g = $1 - p; if (g > m) m = g } p = $1; n++ } END { printf "%d %.3f\n", n, m }' "$NLOG"; }
now() { echo "$EPOCHREALTIME"; }   # the listener stamps with time.time(): same clock, no process start
t_run=$(now)
read -r n_before gap_before < <(gaps 0 "$t_run")
[ "$n_before" -ge 8 ] || fail "only $n_before WATCHDOG=1 pings in the first ~5 s"
[ "$(echo "$gap_before < 1.0" | bc)" = 1 ] || fail "pings up to ${gap_before}s apart while the loop turns: systemd (WATCHDOG_USEC 1 s) would kill it"
log "running loop: $n_before pings, largest gap ${gap_before}s"

kill -STOP "$MAGCALD_PID"
t_stop=$(now)   # after the stop: a ping sent before it may still be in flight for a moment
sleep 3
n_during=$(awk -v a="$t_stop" '$2 == "WATCHDOG=1" && $1 > a + 0.1' "$NLOG" | wc -l)
kill -CONT "$MAGCALD_PID"
t_cont=$(now)
[ "$n_during" -eq 0 ] || fail "$n_during pings arrived while the daemon was stopped"
sleep 2
read -r n_after gap_stall < <(gaps "$(echo "$t_stop - 1" | bc)" "$(now)")
[ "$n_after" -ge 3 ] || fail "pings did not resume after SIGCONT ($n_after)"
[ "$(echo "$gap_stall > 1.0" | bc)" = 1 ] || fail "the stall shows a gap of only ${gap_stall}s"
log "stalled 3 s: no ping during the stall, gap ${gap_stall}s > WATCHDOG_USEC (1 s) -> systemd would act; $n_after pings after SIGCONT"

kill -HUP "$MAGCALD_PID"
wait_for 5 "RELOADING=1 then READY=1 after SIGHUP" bash -c "awk '/RELOADING=1/ {r=1} r && /READY=1/ {ok=1} END {exit !ok}' '$NLOG'"
log "SIGHUP: RELOADING=1 then READY=1"
stop_magcald
sleep 0.3
grep -q "STOPPING=1" "$NLOG" || fail "no STOPPING=1 on SIGTERM"
log "SIGTERM: STOPPING=1, exit 0"
log "PASS"
