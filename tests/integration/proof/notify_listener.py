#!/usr/bin/env python3
"""A fake systemd notify socket: binds an AF_UNIX datagram socket at PATH and appends one line per
received datagram field to LOG: "<wall-clock seconds (time.time)> <FIELD>", e.g. "1234.567 WATCHDOG=1".
Runs until SIGTERM or for at most --max-seconds (bounded)."""
import os, signal, socket, sys, time

path, log = sys.argv[1], sys.argv[2]
max_s = float(sys.argv[3]) if len(sys.argv) > 3 else 120.0
try:
    os.unlink(path)
except FileNotFoundError:
    pass
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
s.bind(path)
os.chmod(path, 0o777)
s.settimeout(0.2)
signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
end = time.monotonic() + max_s
with open(log, "a", buffering=1) as out:
    while time.monotonic() < end:
        try:
            data = s.recv(65536)
        except socket.timeout:
            continue
        now = time.time()
        for field in data.decode(errors="replace").split("\n"):
            if field:
                out.write(f"{now:.3f} {field}\n")
