#!/usr/bin/env python3
"""Writes a fault variant of the paper platform's emulation file and the matching sensors.d changes.

usage: make_fault_emulation.py PAPER.toml OUT.toml SENSORS_D_DIR

Faults (emulated seconds since the world started):
  s01  random NACKs, probability 0.1 per transaction, all the time
  s03  disconnects at 6 s, reconnects at 14 s
  s05  stuck (data registers frozen) from 6 s on, forever
  s07  overflow (-4096 on every axis) from 6 s on, forever
  s10, s11  moved to a second bus /dev/i2c-2 (its own mux 0x70, ch 0/1); both chips stop answering at
            6 s and come back at 14 s: a whole bus failing
  s12  a sensor on /dev/i2c-3, which does not exist at all (never comes up; retried forever)
"""
import re, sys

paper, out, sensors_d = sys.argv[1:4]
text = open(paper).read()
head, *blocks = re.split(r'(?m)^\[\[bus\.sensor\]\]', text)
bus1_head = head
faults = {
    "s01": "faults = { nack_probability = 0.1 }",
    "s03": "faults = { disconnect_after_s = 6, reconnect_after_s = 14 }",
    "s05": "faults = { stuck_after_s = 6 }",
    "s07": "faults = { overflow_after_s = 6 }",
    "s10": "faults = { disconnect_after_s = 6, reconnect_after_s = 14 }",
    "s11": "faults = { disconnect_after_s = 6, reconnect_after_s = 14 }",
}
bus1, bus2 = [], []
for b in blocks:
    name = re.search(r'name = "(\w+)"', b).group(1)
    b = b.rstrip("\n") + "\n"
    if name in faults:
        b += faults[name] + "\n"
    if name in ("s10", "s11"):
        b = re.sub(r'mux = 0x71', 'mux = 0x70', b)
        b = re.sub(r'channel = \d', 'channel = %d' % (0 if name == "s10" else 1), b)
        bus2.append(b)
    else:
        bus1.append(b)
res = bus1_head + "".join("[[bus.sensor]]" + b + "\n" for b in bus1)
res += "[[bus]]\nnumber = 2\nmuxes = [0x70]\n\n" + "".join("[[bus.sensor]]" + b + "\n" for b in bus2)
open(out, "w").write(res)

def edit(name, fn):
    p = f"{sensors_d}/{name}.conf"
    s = open(p).read()
    open(p, "w").write(fn(s))
for n, ch in (("s10", 0), ("s11", 1)):
    edit(n, lambda s, ch=ch: re.sub(r'mux = \{[^}]*\}', f'mux = {{ address = 0x70, channel = {ch} }}',
                                    s.replace('"/dev/i2c-1"', '"/dev/i2c-2"')))
s00 = open(f"{sensors_d}/s00.conf").read()
open(f"{sensors_d}/s12.conf", "w").write(s00.replace('"s00"', '"s12"').replace('"/dev/i2c-1"', '"/dev/i2c-3"'))
