#!/usr/bin/env python3
# daemon.consistency's verdict on its trace (daemon_test_consistency.sh; consistency_verdict_test.sh checks
# a window with no read). Usage: consistency_verdict.py TRACE AT UNTIL WORLD_TOML. TRACE: one read a line,
# "t_before t_after health heading [angle length]" (platform s). Exit 1 with FAIL lines when an answer differs.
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
