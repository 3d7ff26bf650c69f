#!/usr/bin/env python3
"""An emulated world derived from the paper platform (config/emulation/paper-platform.toml), on stdout.

The tests' worlds share its location, field, buses, muxes, chips and mountings, and differ in the
platform's motion, the sensors kept and their distortion and noise:
  paper_world.py SOURCE_TOML [--platform 'KEY = VALUE']... [--section 'TOML']... [--sensors N|NAME,NAME...]
                 [--A identity|paper] [--b zero|paper] [--noise UT|paper] [--sensor-line NAME='KEY = VALUE']...
  --platform     a [platform] key (trajectory, attitude_deg, ...); the paper's seed unless one is given
  --section      TOML after [platform]'s keys ([[platform.event]], [platform.load], a key such as truth_log)
  --sensors      the first N sensors (in bus order, default all) or those named
  --A, --b       soft and hard iron: none (A = I, b = 0) or the paper's; --noise: µT or the paper's
  --sensor-line  a line more in that sensor's table (e.g. interference_uT_per_A)
"""
import argparse
import sys
import tomllib

ap = argparse.ArgumentParser()
ap.add_argument("source")
ap.add_argument("--platform", action="append", default=[])
ap.add_argument("--section", action="append", default=[])
ap.add_argument("--sensors", default="")
ap.add_argument("--A", choices=("identity", "paper"), default="paper")
ap.add_argument("--b", choices=("zero", "paper"), default="paper")
ap.add_argument("--noise", default="paper")
ap.add_argument("--sensor-line", action="append", default=[])
a = ap.parse_args()

src = tomllib.load(open(a.source, "rb"))
p = src["platform"]
loc = p["location"]
print("[platform]")
for line in a.platform:
    print(line)
if not any(line.split("=")[0].strip() == "seed" for line in a.platform):
    print("seed = %d" % p["seed"])
print('location = { lat = %r, lon = %r, alt_m = %r, date = "%s" }' % (loc["lat"], loc["lon"], loc["alt_m"], loc["date"]))
print("field_ned_uT = %r" % p["field_ned_uT"])
for section in a.section:
    print(section)

extra = {}
for item in a.sensor_line:
    name, line = item.split("=", 1)
    extra.setdefault(name, []).append(line)
if a.sensors.isdigit():
    left, names = int(a.sensors), None
else:
    left, names = sys.maxsize, set(a.sensors.split(",")) if a.sensors else None
for bus in src["bus"]:
    sensors = [s for s in bus["sensor"] if names is None or s["name"] in names][:left]
    left -= len(sensors)
    if not sensors:
        continue
    print("\n[[bus]]\nnumber = %d\nmuxes = [%s]" % (bus["number"], ", ".join("0x%02x" % m for m in bus.get("muxes", []))))
    for s in sensors:
        print('\n[[bus.sensor]]\nname = "%s"\nchip = "%s"\nmux = 0x%02x\nchannel = %d' % (s["name"], s["chip"], s["mux"], s["channel"]))
        print("mounting_rpy_deg = %r" % s["mounting_rpy_deg"])
        print("A = %r" % ([[1, 0, 0], [0, 1, 0], [0, 0, 1]] if a.A == "identity" else s["A"]))
        print("b_uT = %r" % ([0, 0, 0] if a.b == "zero" else s["b_uT"]))
        print("noise_uT = %r" % (s["noise_uT"] if a.noise == "paper" else float(a.noise)))
        for line in extra.get(s["name"], []):
            print(line)
