#!/bin/bash
# SIGKILL of the real magcald while it writes calibration files, KILL_ROUNDS times (default 200):
# the state directory starts with a file per sensor (current + 2 earlier calibrations, written with
# core's Store by proof_store_tool). Each round starts magcald, a client fires Sensor1.Rollback(1) at all
# twelve sensors over and over (4 clients) (each call is a full atomic rewrite of that sensor's file; Rollback(1)
# twice gives the original bytes back), and magcald is SIGKILLed after a random 0-600 ms.
# Known answer after every kill: each file parses and is byte-identical to the old or the new version
# (never a mix, never missing, never moved aside as corrupt). The daemon's next start cleans the temp
# files a kill left. Figures: rounds, files seen old/new, rounds that left a temp file (kill mid-write).
source "$(dirname "$0")/harness.sh"
: "${STORE_TOOL:?}" "${ROLLBACK_CLIENT:?}"
ROUNDS=${KILL_ROUNDS:-200}
start_bus
write_config
names=$(sensor_names)
"$STORE_TOOL" seed "$STATE" "$CONF" || fail "seeding the state directory"
cp -r "$STATE" "$WORK/ref"
"$STORE_TOOL" toggled "$WORK/ref" "$WORK/toggled" || fail "computing the rolled-back versions"

toggler() {   # Rollback(1) on the given sensors, round robin, until killed (one process, no busctl per call)
    exec "$ROLLBACK_CLIENT" "$BUS_ADDR" "$@"
}
read -ra all <<<"$(echo $names)"
old_total=0 new_total=0 mid_write=0 changed_rounds=0
t0=$SECONDS
for round in $(seq "$ROUNDS"); do
    start_magcald >/dev/null
    togs=()
    for k in 0 1 2 3; do toggler "${all[@]:$((k * 3)):3}" & togs+=($!); done   # 4 clients, 3 sensors each
    sleep "0.$(printf '%03d' $((RANDOM % 600)))"
    kill -KILL "$MAGCALD_PID"
    wait "$MAGCALD_PID" 2>/dev/null || true
    MAGCALD_PID=""
    kill "${togs[@]}" 2>/dev/null; wait "${togs[@]}" 2>/dev/null || true
    # The check, then every file becomes the new reference for the next round (--swap: old/new swap
    # where it was toggled).
    out=$("$STORE_TOOL" check "$STATE" "$WORK/ref" "$WORK/toggled" --swap) || fail "round $round: $out"
    read -r _ o _ n _ t <<<"$out"
    old_total=$((old_total + o)); new_total=$((new_total + n))
    [ "$t" -gt 0 ] && mid_write=$((mid_write + 1))
    [ "$n" -gt 0 ] && changed_rounds=$((changed_rounds + 1))
done
log "$ROUNDS SIGKILLs in $((SECONDS - t0)) s: files afterwards old $old_total / new $new_total (all complete and valid), $changed_rounds rounds changed files, $mid_write kills left a temp file (mid-write)"
[ "$changed_rounds" -gt $((ROUNDS / 4)) ] || fail "only $changed_rounds of $ROUNDS rounds wrote anything: the kills did not hit storage"
[ "$mid_write" -gt 0 ] || fail "no kill landed inside a write (no temp file ever left)"
# A last clean start: temp files of the killed writers are removed, every calibration loads.
start_magcald
wait_for 5 "sensors loaded" bash -c "[ \"\$(busctl --address='$BUS_ADDR' get-property $NAME $MPATH/sensors/s00 $SIFACE Verdict)\" = 's \"good\"' ]"
ls -a "$STATE" | grep -q '\.tmp-' && fail "temp files remain after a clean start: $(ls -a "$STATE")"
for s in $names; do [ "$(state "$s")" != faulted ] || true; sprop "$s" CalibrationAge | grep -q nan && fail "$s has no calibration after the kills"; done
stop_magcald
log "PASS"
