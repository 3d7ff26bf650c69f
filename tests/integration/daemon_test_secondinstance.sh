#!/bin/bash
# A second magcald on the same configuration (started by hand while the service runs) changes nothing of
# the running one's: it exits non-zero naming the lock (STATE/magcald.lock) and the holder's pid before it
# prepares the store. Known answers: a temporary file and a multi-file journal planted in the live state
# directory (what a save in progress leaves there) keep their content and mtime; the first daemon still
# answers; the second's log has no "rolled back" and no acquisition start. Without the lock the second
# instance deleted the temporary file and "recovered" the live journal before failing to own its name.
source "$(dirname "$0")/daemon_harness.sh"

start_bus
write_config
start_magcald
[ "$(cat "$STATE/magcald.lock")" = "$MAGCALD_PID" ] || fail "the lock file does not hold the daemon's pid: $(cat "$STATE/magcald.lock" 2>&1)"

# What a save in progress has in the directory at this instant.
printf '{"partial": true' >"$STATE/.s00.json.tmp-999999-1"
printf 's00.json 1 .s00.json.bak-999999\n' >"$STATE/.transaction"
printf '{"old": true}\n' >"$STATE/.s00.json.bak-999999"
touch -d '2020-01-01 00:00:00' "$STATE/.s00.json.tmp-999999-1" "$STATE/.transaction" "$STATE/.s00.json.bak-999999"
before=$(cd "$STATE" && stat -c '%n %Y %s' .s00.json.tmp-999999-1 .transaction .s00.json.bak-999999 && cat .transaction)

second_log="$WORK/second.log"
rc=0
timeout 20 env LD_PRELOAD="$EMU_PRELOAD" MAGCALD_EMULATION="$EMULATION" "$MAGCALD" --config "$CONF" >"$second_log" 2>&1 || rc=$?
[ $rc -ne 0 ] && [ $rc -ne 124 ] || fail "the second magcald exited $rc (expected a refusal): $(cat "$second_log")"
grep -q "magcald.lock is locked by pid $MAGCALD_PID" "$second_log" || fail "the second magcald does not name the lock and its holder: $(cat "$second_log")"
log "second instance: exit $rc, '$(grep -o 'the state directory.*' "$second_log" | head -1)'"

after=$(cd "$STATE" && stat -c '%n %Y %s' .s00.json.tmp-999999-1 .transaction .s00.json.bak-999999 2>&1 && cat .transaction)
[ "$before" = "$after" ] || fail "the second instance changed the live state directory: before [$before] after [$after]"
! grep -q "rolled back" "$second_log" || fail "the second instance recovered the live journal"
[ "$(cat "$STATE/magcald.lock")" = "$MAGCALD_PID" ] || fail "the second instance rewrote the lock file"
log "temporary file, journal and backup untouched (content and mtime)"

mprop Version >/dev/null || fail "the first daemon stopped answering"
rm -f "$STATE/.s00.json.tmp-999999-1" "$STATE/.transaction" "$STATE/.s00.json.bak-999999"
stop_magcald
log "PASS"
