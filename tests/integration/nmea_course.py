#!/usr/bin/env python3
"""Sends RMC and GGA sentences (correct checksums) to a UDP port at RATE Hz, like a GNSS receiver that
gpsd reads with `gpsd -N udp://HOST:PORT`. A phase is COURSE_DEG:SPEED_MPS:SECONDS; the phases run in
order. RMC gives the course to 0.1° and the speed in knots to 0.01 kn (0.005 m/s): the known answer.
  nmea_course.py PORT RATE_HZ PHASE... (e.g. 200.0:2.0:3 123.4:12.0:4)"""
import datetime
import socket
import sys
import time


def sentence(body):
    c = 0
    for ch in body.encode():
        c ^= ch
    return "$%s*%02X\r\n" % (body, c)


def position(lat, lon):
    la, lo = abs(lat), abs(lon)
    return "%02d%07.4f,%s,%03d%07.4f,%s" % (int(la), (la - int(la)) * 60, "N" if lat >= 0 else "S",
                                           int(lo), (lo - int(lo)) * 60, "E" if lon >= 0 else "W")


def main():
    port, rate = int(sys.argv[1]), float(sys.argv[2])
    phases = [tuple(float(x) for x in p.split(":")) for p in sys.argv[3:]]
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    lat, lon = 52.5186, 13.4083
    for course, speed, seconds in phases:
        for _ in range(int(seconds * rate)):
            now = datetime.datetime.now(datetime.timezone.utc)
            hms = now.strftime("%H%M%S.") + "%02d" % (now.microsecond // 10000)
            pos = position(lat, lon)
            knots = speed / 0.514444
            rmc = sentence("GPRMC,%s,A,%s,%.2f,%.1f,%s,,,A" % (hms, pos, knots, course, now.strftime("%d%m%y")))
            gga = sentence("GPGGA,%s,%s,1,09,0.9,40.0,M,40.0,M,," % (hms, pos))
            s.sendto(gga.encode(), ("127.0.0.1", port))
            s.sendto(rmc.encode(), ("127.0.0.1", port))
            time.sleep(1.0 / rate)


if __name__ == "__main__":
    main()
