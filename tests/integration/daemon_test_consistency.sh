#!/bin/bash
# Run-time consistency through the real daemon: six undistorted HMC5843s of the paper platform (still,
# level, yaw 100°, noise 0.05 µT), identity calibrations imported (no sweep), a stream claim held by
# `magcalctl watch`, and a local disturbance of s03 of 25 µT on its y axis from platform time 10 s to 22 s
# ([[platform.event]] with until_s). Known answers:
#   - s03's Health is "ok" before the disturbance, "inconsistent" from within 3 s of its start until its end,
#     and "ok" again within 8 s of its end (the check clears after 3 s of agreement); the five others stay "ok"
#   - its Disagreement during it is the angle and length difference of f + R_s03·(0, 25, 0) against f, the
#     field in the platform frame (within 0.3° and 0.3 µT)
#   - the array Heading moves at most 0.5° from its median before the disturbance, throughout
#   - `magcalctl status --json` says "health": "inconsistent" for s03 then, and the human table too
# Platform time is measured from just before magcald starts (it creates the world), so the test's clock is
# ahead of it by the daemon's start-up (< 1 s); each read is bracketed by the times before and after it.
source "$(dirname "$0")/daemon_harness.sh"
: "${MAGCALCTL:?}"
ctl() { "$MAGCALCTL" --bus "$BUS_ADDR" "$@"; }
AT=10
UNTIL=22

start_bus
use_world --platform 'trajectory = "still"' --platform 'attitude_deg = [0, 0, 100]' --platform 'seed = 7' \
    --section "$(printf '\n[[platform.event]]\nat_s = %s\nuntil_s = %s\nsensor = "s03"\nb_uT = [0, 25, 0]' "$AT" "$UNTIL")" \
    --sensors 6 --A identity --b zero --noise 0.05
no_stuck_detector

T0=$EPOCHREALTIME
start_magcald
import_identity
watch_stream 60
now() { awk -v a="$EPOCHREALTIME" -v b="$T0" 'BEGIN { printf "%.2f", a - b }'; }   # no fork of python: the polls stay fast
all_ok() { for s in $(sensor_names); do [ "$(sprop "$s" Health)" = 's "ok"' ] || return 1; done; }
wait_for 8 "every sensor's Health to be ok" all_ok
log "all six ok at platform t ≈ $(now) s"

# Poll s03's Health, Disagreement and the array Heading until 8 s after the disturbance ends.
: >"$WORK/trace.txt"
status_seen=""
while :; do
    # Each read is stamped with the times just before and just after it: platform time lies between the
    # two (late by the daemon's start-up at most).
    t_before=$(now)
    h=$(sprop s03 Health | awk '{print $2}' | tr -d '"')
    t_after=$(now)
    printf '%s %s %s %s %s\n' "$t_before" "$t_after" "$h" "$(mprop Heading | awk '{print $2}')" \
        "$(sprop s03 Disagreement | awk '{print $3, $4}')" >>"$WORK/trace.txt"
    awk -v t="$t_after" -v u="$UNTIL" 'BEGIN { exit !(t < u + 8.5) }' || break
    if [ -z "$status_seen" ] && awk -v t="$t_after" -v a="$AT" 'BEGIN { exit !(t > a + 5) }'; then
        ctl status --json >"$WORK/status.json" || fail "magcalctl status --json failed"
        ctl status >"$WORK/status.txt" || fail "magcalctl status failed"
        for s in s00 s01 s02 s04 s05; do
            [ "$(sprop "$s" Health)" = 's "ok"' ] || fail "$s is $(sprop "$s" Health) while only s03 is disturbed"
        done
        status_seen=1
    fi
    sleep 0.2
done
all_ok || fail "not every sensor is ok 8.5 s after the disturbance ended"

python3 - "$WORK/trace.txt" "$AT" "$UNTIL" "$EMULATION" <<'EOP' || fail "the consistency check's answers differ (trace in $WORK/trace.txt)"
import math, statistics, sys, tomllib
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
at, until = float(sys.argv[2]), float(sys.argv[3])
world = tomllib.load(open(sys.argv[4], "rb"))
bad = []
def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok: bad.append(what)
t0 = [float(r[0]) for r in rows]   # just before the read of Health
t = [float(r[1]) for r in rows]    # just after it
health = [r[2] for r in rows]
heading = [float(r[3]) for r in rows]
print("%d reads of Health, %.2f s apart on average" % (len(rows), (t[-1] - t[0]) / max(1, len(rows) - 1)))
first_in = next((i for i, h in enumerate(health) if h == "inconsistent"), None)
check(first_in is not None and t[first_in] >= at + 0.9 and t0[first_in] <= at + 3,
      "s03 inconsistent from the read in [%s, %s] s (disturbance from %g s; trip 1 s)" %
      (first_in is not None and t0[first_in], first_in is not None and t[first_in], at))
# A window with no read in it (a loaded machine: start-up took the time before the disturbance) is a
# failure that names the window, not an empty median.
def window(what, lo, hi, values):
    got = list(values)
    if not got:
        check(False, "no read in %s (platform t in [%g, %g) s; reads from %.2f s to %.2f s)" % (what, lo, hi, t0[0], t[-1]))
    return got
before = window("the window before the disturbance", 0, at, (i for i, ti in enumerate(t) if ti < at))
if before:
    check(all(health[i] == "ok" for i in before), "s03 ok before the disturbance (%d reads)" % len(before))
if first_in is not None:
    during = [h for i, h in enumerate(health) if i >= first_in and t[i] < until]
    check(during and all(h == "inconsistent" for h in during), "s03 inconsistent until the disturbance ends (%d reads)" % len(during))
back = next((i for i, h in enumerate(health) if t0[i] >= until and h == "ok"), None)
check(back is not None and t0[back] <= until + 8,
      "s03 ok again by the read at %s s (%.1f s after the end; at most 8)" % (back is not None and t[back], (t[back] if back is not None else 99) - until))
never_early = all(h != "ok" for i, h in enumerate(health) if first_in is not None and i > first_in and t[i] < until + 2.9)
check(never_early, "s03 not ok before 3 s of agreement after the end (2.9 s: cycles of 20 ms)")
if before:
    ref = statistics.median(heading[i] for i in before)
    dev = max(abs((h - ref + 180) % 360 - 180) if math.isfinite(h) else math.inf for h in heading)
    check(dev <= 0.5, "array heading within %.3f° of %.3f° throughout (at most 0.5°)" % (dev, ref))
# The expected disagreement: f in the platform frame (level, yaw 100°) against f + Rz(180°)·(0, 25, 0).
n, e, d = world["platform"]["field_ned_uT"]
y = math.radians(100)
f = (math.cos(y) * n + math.sin(y) * e, -math.sin(y) * n + math.cos(y) * e, d)
v = (f[0], f[1] - 25, f[2])
norm = lambda a: math.sqrt(sum(x * x for x in a))
angle = math.degrees(math.acos(sum(a * b for a, b in zip(f, v)) / (norm(f) * norm(v))))
length = norm(v) - norm(f)
mid = window("the middle of the disturbance (Disagreement)", at + 2, until - 1,
             ((float(r[4]), float(r[5])) for r, ti in zip(rows, t0) if at + 2 <= ti < until - 1 and len(r) >= 6))
if mid:
    a_med = statistics.median(m[0] for m in mid)
    l_med = statistics.median(m[1] for m in mid)
    check(abs(a_med - angle) <= 0.3 and abs(l_med - length) <= 0.3,
          "Disagreement [%.2f°, %.2f µT] == [%.2f°, %.2f µT] (0.3)" % (a_med, l_med, angle, length))
sys.exit(1 if bad else 0)
EOP
grep -A3 '"name": "s03"' "$WORK/status.json" | grep -q '"health": "inconsistent"' ||
    fail "status --json during the disturbance: $(cat "$WORK/status.json")"
grep -E '^s03 ' "$WORK/status.txt" | grep -q inconsistent || fail "status table during the disturbance: $(cat "$WORK/status.txt")"
log "status: $(grep -E '^s03 ' "$WORK/status.txt")"
kill "$WATCH" 2>/dev/null || true
wait "$WATCH" 2>/dev/null || true
log "PASS"
