#!/usr/bin/env python3
"""Heading error of the demo's level turn: uncalibrated against calibrated, checked with the emulation's truth.

Inputs (all written by scripts/demo.sh):
  --watch FILE        `magcalctl watch --json` lines: per sensor the latest raw field (µT, sensor frame), its
                      timestamp (µs of CLOCK_MONOTONIC) and the daemon's heading; the array heading
  --truth FILE        the emulation truth log (emulation/truth_log.hpp: t_s, roll_deg, pitch_deg, yaw_deg, ...)
  --epoch-ns N        CLOCK_MONOTONIC (ns) at platform time 0, to put samples on the truth log's clock
  --declination D     degrees east; the truth yaw is relative to true north, magnetic headings to magnetic north
  --sensors-dir DIR   magcald's sensors.d (name and mounting of each sensor)
  --from-t T          only samples at platform time >= T + 0.5 s (the level turn)

"Before" is the level heading atan2(-y, x) of each sensor's raw vector turned into the platform frame by its
configured mounting (no calibration); "after" is the heading magcald itself reports for the sensor and for the
array. Errors are heading minus (truth yaw - declination), wrapped to (-180, 180]. Exit 1 if nothing matched.
Python 3 standard library only.
"""
import argparse
import bisect
import csv
import glob
import json
import math
import os
import re
import sys


def wrap(a):
    """a wrapped to (-180, 180]."""
    a = math.fmod(a, 360.0)
    if a <= -180.0:
        a += 360.0
    elif a > 180.0:
        a -= 360.0
    return a


def rpy_matrix(roll, pitch, yaw):
    """R = Rz(yaw)·Ry(pitch)·Rx(roll), degrees (config/README.md: mounting_rpy_deg)."""
    r, p, y = (math.radians(v) for v in (roll, pitch, yaw))
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


NUMBER = r"[-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?"


def read_mountings(directory):
    """name -> 3x3 sensor->platform rotation, from sensors.d/*.conf (name, mounting or mounting_rpy_deg)."""
    out = {}
    for path in sorted(glob.glob(os.path.join(directory, "*.conf"))):
        text = "\n".join(line.split("#", 1)[0] for line in open(path, encoding="utf-8"))
        m = re.search(r'^\s*name\s*=\s*"([^"]+)"', text, re.M)
        name = m.group(1) if m else os.path.basename(path)[:-5]
        mount = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        m = re.search(r"^\s*mounting_rpy_deg\s*=\s*\[([^\]]*)\]", text, re.M)
        if m:
            mount = rpy_matrix(*[float(v) for v in re.findall(NUMBER, m.group(1))])
        m = re.search(r"^\s*mounting\s*=\s*\[(.*)\]\s*$", text, re.M)
        if m:
            v = [float(x) for x in re.findall(NUMBER, m.group(1))]
            mount = [v[0:3], v[3:6], v[6:9]]
        out[name] = mount
    return out


def read_truth(path):
    """(times, unwrapped yaw degrees) of the truth log."""
    t, yaw = [], []
    with open(path, newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            ti, yi = float(row["t_s"]), float(row["yaw_deg"])
            if t and ti <= t[-1]:
                continue   # several processes may append; keep a strictly increasing clock
            if yaw:
                yi = yaw[-1] + wrap(yi - yaw[-1])
            t.append(ti)
            yaw.append(yi)
    return t, yaw


def truth_at(t, times, yaw):
    if not times or t < times[0] or t > times[-1]:
        return None
    i = bisect.bisect_left(times, t)
    if times[i] == t or i == 0:
        return yaw[i]
    f = (t - times[i - 1]) / (times[i] - times[i - 1])
    return yaw[i - 1] + f * (yaw[i] - yaw[i - 1])


def level_heading(v):
    return math.degrees(math.atan2(-v[1], v[0])) % 360.0


def stats(errors):
    if not errors:
        return None
    n = len(errors)
    mags = sorted(abs(e) for e in errors)
    return (math.sqrt(sum(e * e for e in errors) / n), mags[n // 2], mags[-1], n)


def fmt(s):
    if s is None:
        return "%8s %8s %8s" % ("-", "-", "-")
    return "%8.2f %8.2f %8.2f" % s[:3]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--watch", required=True)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--epoch-ns", type=int, required=True)
    ap.add_argument("--declination", type=float, default=0.0)
    ap.add_argument("--sensors-dir", required=True)
    ap.add_argument("--from-t", type=float, default=0.0)
    a = ap.parse_args()

    mountings = read_mountings(a.sensors_dir)
    times, yaw = read_truth(a.truth)
    before, after = {}, {}
    array_before, array_after = [], []
    seen = set()
    with open(a.watch, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            j = json.loads(line)
            platform_sum = [0.0, 0.0, 0.0]
            newest_t = None
            for s in j.get("sensors", []):
                t = s["time_us"] * 1e-6 - a.epoch_ns * 1e-9
                key = (s["name"], s["time_us"])
                if key in seen or t < a.from_t + 0.5:
                    continue
                seen.add(key)
                ref = truth_at(t, times, yaw)
                if ref is None:
                    continue
                ref_magnetic = ref - a.declination
                newest_t = t if newest_t is None else max(newest_t, t)
                raw = s.get("raw_uT")
                m = mountings.get(s["name"])
                if m and raw and None not in raw:
                    p = [sum(m[r][c] * raw[c] for c in range(3)) for r in range(3)]
                    platform_sum = [platform_sum[k] + p[k] for k in range(3)]
                    before.setdefault(s["name"], []).append(wrap(level_heading(p) - ref_magnetic))
                if s.get("heading_deg") is not None:
                    after.setdefault(s["name"], []).append(wrap(s["heading_deg"] - ref_magnetic))
            if newest_t is None:
                continue
            ref_magnetic = truth_at(newest_t, times, yaw) - a.declination
            if any(platform_sum):
                array_before.append(wrap(level_heading(platform_sum) - ref_magnetic))
            if j.get("heading_deg") is not None:
                array_after.append(wrap(j["heading_deg"] - ref_magnetic))

    if not before and not after:
        print("demo_headings: no sample of the watch output falls within the truth log's level turn", file=sys.stderr)
        return 1
    print("heading error against the truth, degrees (RMS, median and max of |error|), level turn:")
    print("%-10s %-26s   %-26s" % ("", "before calibration (raw)", "after calibration (magcald)"))
    print("%-10s %8s %8s %8s   %8s %8s %8s  %s" % ("sensor", "rms", "median", "max", "rms", "median", "max", "samples"))
    for name in sorted(set(before) | set(after)):
        b, c = stats(before.get(name, [])), stats(after.get(name, []))
        print("%-10s %s   %s  %d" % (name, fmt(b), fmt(c), (c or b)[3]))
    b, c = stats(array_before), stats(array_after)
    print("%-10s %s   %s  %d" % ("array", fmt(b), fmt(c), (c or b or (0, 0, 0, 0))[3]))
    print("(array before: heading of the sum of the raw platform-frame vectors; after: magcald's Heading.")
    print(" Sample times are the acquisition cycles they were read in: within one 20 ms period of the read.)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
