#!/bin/bash
# In-use monitoring and learning through the real daemon: three HMC5843s of the paper platform (s01..s03,
# their distortions and noise 0.37..0.39 µT) on a platform that tumbles for good (the sweep trajectory at
# 120 °/s), calibrated by a sweep (accepted as root), then a [[platform.event]] at platform time AT moves
# s01's bias by DB = (6, -8, 0) µT (10 µT). One daemon run, learn = "apply" first, "suggest" after a reload:
#   - s01's Health turns "drifting" within 90 s of the event (the delay is printed)
#   - learn = "apply": s01's Bias within 0.6 µT of the emulation's new b_uT within 5 minutes of the event
#     (the test goes on as soon as it is; the time and the error are printed); History's current
#     calibration has provenance origin "learned", its soft iron (Correction) is the sweep's
#   - s02 and s03 stay "ok" throughout and their Bias is bit-identical to the sweep's
#   - Rollback 1 puts the sweep's calibration back in force (Bias bit-identical to it)
#   - then SIGHUP with learn = "suggest": s01 (its old calibration in force again, off by 10 µT) is
#     "drifting" again, LearnedBias within 0.6 µT of the truth while Bias stays the sweep's, and
#     `magcalctl accept-learned s01` puts it in force (Bias within 0.6 µT; origin "learned")
# Platform time is measured from just before magcald starts (it creates the world): the test's clock runs
# ahead of the platform's by the daemon's start-up (< 1 s), so the delays printed are upper bounds.
source "$(dirname "$0")/daemon_harness.sh"
: "${MAGCALCTL:?}"
ctl() { "$MAGCALCTL" --bus "$BUS_ADDR" "$@"; }
AT=40             # the sweep is fitted and accepted ≈ 30 s after the start, the monitors judge 5 s later
DB="6, -8, 0"

start_bus
# The new truth of s01 (the event's b_uT): the paper platform's b_uT + DB.
read -r -a TRUTH_NEW < <(python3 -c 'import sys, tomllib
s01 = next(s for s in tomllib.load(open(sys.argv[1], "rb"))["bus"][0]["sensor"] if s["name"] == "s01")
print(*[round(b + float(d), 6) for b, d in zip(s01["b_uT"], sys.argv[2].split(","))])' \
    "$SOURCE_DIR/config/emulation/paper-platform.toml" "$DB")
use_world --platform 'trajectory = "sweep"' --platform 'rate_dps = 120' --sensors s01,s02,s03 \
    --section "$(printf '\n[[platform.event]]\nat_s = %s\nsensor = "s01"\nb_uT = [%s]' "$AT" "$(IFS=,; echo "${TRUTH_NEW[*]}")")"
sed -i 's/^always_on = false/always_on = true/' "$CONF"/sensors.d/*.conf
grep -q '^always_on = true' "$CONF/sensors.d/s01.conf" || fail "no always_on line to set in s01.conf"
sed -i 's/^\[calibration\]$/[calibration]\nlearn = "apply"/' "$CONF/magcald.conf"
grep -q '^learn = "apply"' "$CONF/magcald.conf" || fail "learn not set in magcald.conf"

T0=$EPOCHREALTIME
start_magcald
now() { awk -v a="$EPOCHREALTIME" -v b="$T0" 'BEGIN { printf "%.2f", a - b }'; }
health() { sprop "$1" Health | awk '{print $2}' | tr -d '"'; }
vec() { sprop "$1" "$2" | cut -d' ' -f3-; }   # "ad 3 x y z" -> "x y z"
dist() { awk -v a="$1" -v b="$2" 'BEGIN { split(a, x, " "); split(b, y, " "); s = 0; for (i = 1; i <= 3; ++i) s += (x[i] - y[i]) ^ 2; printf "%.3f", sqrt(s) }'; }
TRUTH="${TRUTH_NEW[*]}"
others_unchanged() {
    for s in s02 s03; do
        [ "$(health "$s")" = ok ] || fail "$s is $(health "$s") at t ≈ $(now) s (only s01 changed)"
        [ "$(vec "$s" Bias)" = "${BIAS0[$s]}" ] || fail "$s's Bias moved: $(vec "$s" Bias) (sweep ${BIAS0[$s]})"
    done
}

SWEEP_WAIT_S=$AT sweep_and_accept
declare -A BIAS0
for s in s01 s02 s03; do BIAS0[$s]=$(vec "$s" Bias); done
CORR0=$(vec s01 Correction)
all_ok() { for s in s01 s02 s03; do [ "$(health "$s")" = ok ] || return 1; done; }
while ! all_ok; do
    awk -v t="$(now)" -v a="$AT" 'BEGIN { exit !(t < a - 0.5) }' ||
        fail "not all three ok before the event at $AT s: s01 $(health s01), s02 $(health s02), s03 $(health s03)"
    sleep 0.2
done
log "sweep accepted, all three ok at t ≈ $(now) s; s01 bias ${BIAS0[s01]} (truth after the event: $TRUTH)"

# learn = "apply": drifting, then the bias learned and in force.
t_drift="" t_applied=""
while :; do
    t=$(now)
    awk -v t="$t" -v a="$AT" 'BEGIN { exit !(t < a + 300) }' || fail "s01's Bias not within 0.6 µT of $TRUTH within 300 s of the event: $(vec s01 Bias)"
    h=$(health s01)
    if [ -z "$t_drift" ] && [ "$h" = drifting ]; then
        t_drift=$t
        log "s01 drifting at t ≈ $t s: $(awk -v t="$t" -v a="$AT" 'BEGIN { printf "%.1f", t - a }') s after the event; Drift $(vec s01 Drift)"
    fi
    b=$(vec s01 Bias)
    if [ "$b" != "${BIAS0[s01]}" ]; then
        t_applied=$t
        break
    fi
    awk -v t="$t" -v a="$AT" 'BEGIN { exit !(t < a) }' && [ "$h" != ok ] && fail "s01 is $h before the event (t ≈ $t s)"
    others_unchanged
    sleep 0.2
done
[ -n "$t_drift" ] || fail "s01's Bias changed at t ≈ $t_applied s without Health drifting first"
delay=$(awk -v t="$t_drift" -v a="$AT" 'BEGIN { printf "%.1f", t - a }')
awk -v d="$delay" 'BEGIN { exit !(d <= 90) }' || fail "drifting $delay s after the event (at most 90)"
err=$(dist "$b" "$TRUTH")
log "learn = apply: Bias $b in force at t ≈ $t_applied s, $(awk -v t="$t_applied" -v a="$AT" 'BEGIN { printf "%.1f", t - a }') s after the event; $err µT from the truth (at most 0.6)"
awk -v e="$err" 'BEGIN { exit !(e <= 0.6) }' || fail "the learned bias is $err µT from the truth $TRUTH (at most 0.6)"
[ "$(vec s01 Correction)" = "$CORR0" ] || fail "the learned calibration changed the soft iron: $(vec s01 Correction) (sweep $CORR0)"
others_unchanged
origin_of() { ctl history "$1" --json | python3 -c 'import json, sys; d = json.load(sys.stdin); print(d["current"]["provenance"]["origin"], *(h["provenance"]["origin"] for h in d.get("history", [])))'; }
o=$(origin_of s01) || fail "magcalctl history s01 --json failed"
[[ "$o" == "learned sweep"* ]] || fail "History of s01: origins \"$o\" (current learned, then the sweep's)"
"${BUSCTL[@]}" call "$NAME" "$MPATH/sensors/s01" "$SIFACE" History | grep -q '\\"origin\\": *\\"learned\\"' ||
    fail "Sensor1.History does not show origin learned: $("${BUSCTL[@]}" call "$NAME" "$MPATH/sensors/s01" "$SIFACE" History | head -c 600)"
log "History of s01: origins $o"

# Then learn = "suggest" (SIGHUP) and Rollback: the sweep's calibration is in force again, off by DB.
sed -i 's/^learn = "apply"$/learn = "suggest"/' "$CONF/magcald.conf"
kill -HUP "$MAGCALD_PID"
wait_for 10 "the reload" grep -q 'configuration reloaded' "$LOG"
"${BUSCTL[@]}" call "$NAME" "$MPATH/sensors/s01" "$SIFACE" Rollback u 1 || fail "Rollback 1 of s01 failed"
t_rb=$(now)
[ "$(vec s01 Bias)" = "${BIAS0[s01]}" ] || fail "after Rollback 1 s01's Bias is $(vec s01 Bias), not the sweep's ${BIAS0[s01]}"
[[ "$(origin_of s01)" == "sweep learned"* ]] || fail "History after Rollback: origins $(origin_of s01)"
log "Rollback 1: the sweep's bias in force again at t ≈ $t_rb s"
t_drift2="" lb=""
while :; do
    t=$(now)
    awk -v t="$t" -v r="$t_rb" 'BEGIN { exit !(t < r + 120) }' || fail "learn = suggest: no LearnedBias within 120 s of the rollback (Health $(health s01), Drift $(vec s01 Drift))"
    h=$(health s01)
    [ -z "$t_drift2" ] && [ "$h" = drifting ] && t_drift2=$t
    lb=$(vec s01 LearnedBias)
    [[ "$lb" != *nan* ]] && break
    [ "$(vec s01 Bias)" = "${BIAS0[s01]}" ] || fail "learn = suggest changed s01's Bias by itself: $(vec s01 Bias)"
    others_unchanged
    sleep 0.2
done
[ "$(health s01)" = drifting ] || fail "LearnedBias $lb offered while Health is $(health s01), not drifting"
[ "$(vec s01 Bias)" = "${BIAS0[s01]}" ] || fail "learn = suggest changed s01's Bias by itself: $(vec s01 Bias)"
err2=$(dist "$lb" "$TRUTH")
log "learn = suggest: drifting ${t_drift2:+$(awk -v t="$t_drift2" -v r="$t_rb" 'BEGIN { printf "%.1f", t - r }') s }after the rollback, LearnedBias $lb at $(awk -v t="$t" -v r="$t_rb" 'BEGIN { printf "%.1f", t - r }') s, $err2 µT from the truth"
awk -v e="$err2" 'BEGIN { exit !(e <= 0.6) }' || fail "LearnedBias is $err2 µT from the truth $TRUTH (at most 0.6)"
ctl accept-learned s01 >"$WORK/accept.out" 2>&1 || fail "magcalctl accept-learned s01 failed: $(cat "$WORK/accept.out")"
b=$(vec s01 Bias)
err3=$(dist "$b" "$TRUTH")
awk -v e="$err3" 'BEGIN { exit !(e <= 0.6) }' || fail "after accept-learned s01's Bias $b is $err3 µT from the truth (at most 0.6)"
[[ "$(origin_of s01)" == "learned sweep learned"* ]] || fail "History after accept-learned: origins $(origin_of s01)"
others_unchanged
log "magcalctl accept-learned s01: Bias $b in force, $err3 µT from the truth; History origins $(origin_of s01)"
log "PASS (event at $AT s: drifting after $delay s, learned and applied after $(awk -v t="$t_applied" -v a="$AT" 'BEGIN { printf "%.1f", t - a }') s, $err µT off)"
