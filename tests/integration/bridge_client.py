#!/usr/bin/env python3
"""Test clients of magcald-bridge (plain sockets, nothing of ours): they read what the bridge sends and
print one JSON summary line. Every NMEA line is checked independently of the bridge's code: "$", talker,
fields, "*hh" equal to the XOR of the characters between "$" and "*", CR LF.

  bridge_client.py nmea-tcp PORT SECONDS        read a TCP stream
  bridge_client.py nmea-udp PORT SECONDS        bind 127.0.0.1:PORT, read datagrams
  bridge_client.py signalk-udp PORT SECONDS     bind 127.0.0.1:PORT, read Signal K deltas
  bridge_client.py signalk-tcp PORT SECONDS     read Signal K deltas, one per CR LF line
  bridge_client.py fault PORT SECONDS           100 connections, never-reading clients and a garbage
                                                sender at once, while one good client reads
  bridge_client.py slow PORT SECONDS            16 never-reading clients from 127.0.0.1 and 4 reading 1 byte/s
                                                from 127.0.0.3 (1 KiB receive buffers), while a good client
                                                reads from 127.0.0.2
  bridge_client.py garbage PORT SECONDS         8 clients (127.0.0.4-11) sending garbage as fast as the
                                                bridge takes it, while a good client reads from 127.0.0.2
  bridge_client.py hold PORT SECONDS            12 connections (127.0.0.20-31) held open and read
"""
import json
import re
import select
import socket
import statistics
import sys
import time

SENTENCE = re.compile(r"^\$([A-Z0-9]{2})(HDG|HDT|HDM),([^*]*)\*([0-9A-F]{2})\r\n$")


def check_line(line, out):
    m = SENTENCE.match(line)
    if not m:
        out["bad"].append(line)
        return
    body = line[1:line.index("*")]
    x = 0
    for c in body:
        x ^= ord(c)
    if "%02X" % x != m.group(4):
        out["bad"].append(line)
        return
    talker, kind, fields = m.group(1), m.group(2), m.group(3).split(",")
    out["talkers"].add(talker)
    out["count"][kind] = out["count"].get(kind, 0) + 1
    out["t"].setdefault(kind, []).append(time.monotonic())
    h = fields[0]
    if not re.fullmatch(r"\d{1,3}\.\d", h) or float(h) >= 360.0:
        out["bad"].append(line)
        return
    out["values"].setdefault(kind, []).append(float(h))
    if kind == "HDG":
        if fields[1:3] != ["", ""] or len(fields) != 5:
            out["bad"].append(line)
        elif fields[3]:
            if not re.fullmatch(r"\d{1,3}\.\d", fields[3]) or float(fields[3]) > 180 or fields[4] not in ("E", "W"):
                out["bad"].append(line)   # e.g. "-922337203685477580.-8,E" (a declination of 1e300)
                return
            v = float(fields[3]) * (1 if fields[4] == "E" else -1)
            out["values"].setdefault("variation", []).append(v)
    elif kind == "HDT" and fields[1:] != ["T"]:
        out["bad"].append(line)
    elif kind == "HDM" and fields[1:] != ["M"]:
        out["bad"].append(line)


def summary(out, seconds):
    rates = {k: (len(t) - 1) / (t[-1] - t[0]) if len(t) > 2 and t[-1] > t[0] else 0.0 for k, t in out["t"].items()}
    return {
        "count": out["count"],
        "rate_hz": rates,
        "median": {k: statistics.median(v) for k, v in out["values"].items() if v},
        "talkers": sorted(out["talkers"]),
        "bad": out["bad"][:5],
        "bad_count": len(out["bad"]),
        "first_s": out.get("first_s"),
        "first_at": out.get("first_at"),
        "seconds": seconds,
    }


def new_out():
    return {"bad": [], "talkers": set(), "count": {}, "t": {}, "values": {}}


def nmea_tcp(port, seconds):
    out = new_out()
    t0 = time.monotonic()
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    s.settimeout(0.2)
    buf = b""
    while time.monotonic() - t0 < seconds:
        try:
            data = s.recv(65536)
        except socket.timeout:
            continue
        if not data:
            break
        if out.get("first_s") is None:
            out["first_s"] = time.monotonic() - t0
            out["first_at"] = time.time()   # wall clock, to compare with the shell's `date +%s.%N`
        buf += data
        while b"\n" in buf:
            line, buf = buf.split(b"\n", 1)
            check_line(line.decode("ascii", "replace") + "\n", out)
    s.close()
    return summary(out, seconds)


def bound_udp(port):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.bind(("127.0.0.1", port))
    s.settimeout(0.2)
    return s


def nmea_udp(port, seconds):
    out = new_out()
    s = bound_udp(port)
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        try:
            data = s.recv(65536)
        except socket.timeout:
            continue
        if out.get("first_s") is None:
            out["first_s"] = time.monotonic() - t0
        text = data.decode("ascii", "replace")
        if not text.endswith("\r\n") or text.count("\n") != 1:   # one sentence per datagram
            out["bad"].append(text)
            continue
        check_line(text, out)
    return summary(out, seconds)


def udp_messages(port, seconds):
    s = bound_udp(port)
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        try:
            yield s.recv(65536)
        except socket.timeout:
            continue


def tcp_lines(port, seconds):
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    s.settimeout(0.2)
    t0, buf = time.monotonic(), b""
    while time.monotonic() - t0 < seconds:
        try:
            data = s.recv(65536)
        except socket.timeout:
            continue
        if not data:
            break
        buf += data
        while b"\r\n" in buf:
            line, buf = buf.split(b"\r\n", 1)
            yield line


def signalk_udp(port, seconds):
    return signalk(udp_messages(port, seconds))


def signalk_tcp(port, seconds):
    return signalk(tcp_lines(port, seconds))


def signalk(messages):
    values, sources, times, bad, notes = {}, {}, [], [], []
    for data in messages:
        times.append(time.monotonic())
        try:
            d = json.loads(data)
            for u in d["updates"]:
                src = u.get("$source") or u["source"]["label"]
                if not re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z", u["timestamp"]):
                    bad.append(u["timestamp"])
                for v in u["values"]:
                    if v["path"].startswith("notifications."):   # {"state", "method", "message"}
                        n = v["value"]
                        notes.append({"path": v["path"], "state": n["state"], "method": n["method"], "message": n["message"]})
                        continue
                    values.setdefault(src + " " + v["path"], []).append(float(v["value"]))
                sources[src] = sources.get(src, 0) + 1
        except (ValueError, KeyError, TypeError) as e:
            bad.append("%s: %r" % (e, data[:200]))
    rate = (len(times) - 1) / (times[-1] - times[0]) if len(times) > 2 else 0.0
    return {"deltas": len(times), "rate_hz": rate, "sources": sources,
            "median": {k: statistics.median(v) for k, v in values.items()}, "bad": bad[:5], "bad_count": len(bad),
            "counts": {k: len(v) for k, v in values.items()}, "notifications": notes[:3] + notes[-3:],
            "notification_states": [n["state"] for n in notes]}


def fault(port, seconds):
    """One good reader; meanwhile 100 connections at once (most refused: max 16), 8 clients that never
    read (tiny receive buffers, so the bridge sees them stall quickly) and one that sends garbage."""
    good = new_out()
    g = socket.create_connection(("127.0.0.1", port), timeout=5)
    g.settimeout(0.05)
    stalled = []
    for _ in range(8):
        c = socket.socket()
        c.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1024)
        c.connect(("127.0.0.1", port))
        stalled.append(c)
    garbage = socket.create_connection(("127.0.0.1", port), timeout=5)
    garbage.setblocking(False)
    flood = []
    for _ in range(100):
        try:
            flood.append(socket.create_connection(("127.0.0.1", port), timeout=2))
        except OSError:
            pass
    t0 = time.monotonic()
    buf = b""
    junk = bytes(range(256)) * 16
    settled = False
    while time.monotonic() - t0 < seconds:
        if not settled and time.monotonic() - t0 > 1.0:
            good, settled = new_out(), True   # count from here: the backlog of the connecting phase is read
        try:
            garbage.send(junk)
        except (BlockingIOError, OSError):
            pass
        try:
            data = g.recv(65536)
            if not data:
                break
            buf += data
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                check_line(line.decode("ascii", "replace") + "\n", good)
        except socket.timeout:
            pass
    # how many flood connections the bridge kept (it closes those beyond max_clients at once)
    open_flood = 0
    for c in flood:
        c.settimeout(0.01)
        try:
            open_flood += 1 if c.recv(1, socket.MSG_PEEK) else 0
        except socket.timeout:
            open_flood += 1
        except OSError:
            pass
    stalled_open = 0
    for c in stalled:
        try:
            c.setblocking(False)
            c.send(b"")
            err = c.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR)
            stalled_open += 0 if err else 1
        except OSError:
            pass
    out = summary(good, seconds)
    out["flood_connected"] = len(flood)
    out["flood_still_open"] = open_flood
    for c in flood + stalled + [g, garbage]:
        c.close()
    return out


def client_from(addr, port, rcvbuf=0):
    c = socket.socket()
    if rcvbuf:
        c.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    c.bind((addr, 0))
    c.connect(("127.0.0.1", port))
    return c


def read_good(g, good, buf):
    try:
        data = g.recv(65536)
    except (socket.timeout, BlockingIOError):
        return buf, True
    if not data:
        return buf, False
    buf += data
    while b"\n" in buf:
        line, buf = buf.split(b"\n", 1)
        check_line(line.decode("ascii", "replace") + "\n", good)
    return buf, True


def slow(port, seconds):
    """16 never-reading clients from one address (the per-peer limit serves 4), 4 clients reading 1 byte/s
    from another; a good reader from a third address is counted throughout."""
    good = new_out()
    g = client_from("127.0.0.2", port)
    g.settimeout(0.02)
    stuck = [client_from("127.0.0.1", port, 1024) for _ in range(16)]
    trickle = [client_from("127.0.0.3", port, 1024) for _ in range(4)]
    for c in trickle:
        c.setblocking(False)
    t0, last, buf, alive = time.monotonic(), 0.0, b"", True
    while time.monotonic() - t0 < seconds and alive:
        now = time.monotonic()
        if now - last >= 1.0:
            last = now
            for c in trickle:
                try:
                    c.recv(1)
                except OSError:
                    pass
        buf, alive = read_good(g, good, buf)
    out = summary(good, seconds)
    for c in stuck + trickle + [g]:
        c.close()
    return out


def garbage(port, seconds):
    """8 clients sending garbage as fast as the bridge takes it (one per address: the per-peer limit is not
    what stops them); returns the bytes each got rid of and what the good reader received."""
    good = new_out()
    g = client_from("127.0.0.2", port)
    g.settimeout(0.005)
    senders = [client_from("127.0.0.%d" % (4 + i), port) for i in range(8)]
    for c in senders:
        c.setblocking(False)
    sent = [0] * len(senders)
    junk = bytes(range(256)) * 256
    t0, buf, alive = time.monotonic(), b"", True
    while time.monotonic() - t0 < seconds and alive:
        for i, c in enumerate(senders):
            try:
                sent[i] += c.send(junk)
            except (BlockingIOError, OSError):
                pass
        buf, alive = read_good(g, good, buf)
    out = summary(good, seconds)
    out["garbage_sent"] = sent
    for c in senders + [g]:
        c.close()
    return out


def hold(port, seconds):
    conns = []
    for i in range(12):
        try:
            conns.append(client_from("127.0.0.%d" % (20 + i), port))
        except OSError:
            pass
    t0, closed = time.monotonic(), set()
    while time.monotonic() - t0 < seconds:
        r, _, _ = select.select([c for c in conns if c not in closed], [], [], 0.2)
        for c in r:
            try:
                if not c.recv(65536):
                    closed.add(c)
            except OSError:
                closed.add(c)
    for c in conns:
        c.close()
    return {"connected": len(conns), "closed_by_bridge": len(closed)}


def main():
    mode, port, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    fn = {"nmea-tcp": nmea_tcp, "nmea-udp": nmea_udp, "signalk-udp": signalk_udp, "signalk-tcp": signalk_tcp,
          "fault": fault, "slow": slow, "garbage": garbage, "hold": hold}[mode]
    print(json.dumps(fn(port, seconds), sort_keys=True))


if __name__ == "__main__":
    main()
