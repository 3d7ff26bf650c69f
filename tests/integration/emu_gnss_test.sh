#!/usr/bin/env bash
# [platform.gnss] read by a real gpsd: magcald-emu-gnss sends the NMEA of a driving platform (a straight
# leg at course 123°, 15 m/s) over UDP to `gpsd -N -n udp://127.0.0.1:PORT` (own ports on loopback,
# own temp dir, no system D-Bus); gpspipe -w reads its TPV reports.
# Known answers: every TPV with a fix has track within 1.5° of 123 (course noise 0.3°: 5σ), speed within
# 0.05 m/s of 15, lat/lon near the start (51.08, −114.13) and moving south-east; the log's sentences
# are RMC, GGA, VTG with correct checksums.
# Usage: emu_gnss_test.sh GNSS_BINARY WORK_PARENT
set -euo pipefail
gnss_bin=$1
work=$(mktemp -d "$2/emu-gnss.XXXXXX")
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; echo "--- gpsd log:" >&2; cat "$work/gpsd.log" >&2 || true; exit 1; }

read -r udp_port tcp_port < <(python3 -c '
import socket
u = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); u.bind(("127.0.0.1", 0))
t = socket.socket(); t.bind(("127.0.0.1", 0))
print(u.getsockname()[1], t.getsockname()[1])')

cat >"$work/drive.toml" <<TOML
[platform]
trajectory = "drive"
attitude_deg = [0, 0, 123]
speed_mps = 15
leg_s = 600                 # the first leg lasts >= 300 s: the course stays 123° during the test
location = { lat = 51.08, lon = -114.13, alt_m = 1100, date = "2026-12-12" }
field_ned_uT = [16.5, 4.0, 52.9]
[platform.gnss]
nmea_udp = "127.0.0.1:$udp_port"
nmea_log = "$work/nmea.log"
rate_hz = 5
[[bus]]
number = 1
[[bus.sensor]]
name = "a"
TOML

export DBUS_SYSTEM_BUS_ADDRESS="unix:path=$work/no-system-bus"
gpsd -N -n -S "$tcp_port" "udp://127.0.0.1:$udp_port" >"$work/gpsd.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do
    python3 -c "import socket; socket.create_connection(('127.0.0.1', $tcp_port), 0.2)" 2>/dev/null && break
    sleep 0.1
done
MAGCALD_EMULATION_STATE="$work/state" "$gnss_bin" --emulation "$work/drive.toml" --fixes 40 &
pids+=($!)
timeout 15 gpspipe -w -n 25 "127.0.0.1:$tcp_port" >"$work/pipe.json" || true

python3 - "$work/pipe.json" "$work/nmea.log" <<'PY' || fail "see above"
import json, sys
tpv = []
for line in open(sys.argv[1]):
    try:
        m = json.loads(line)
    except ValueError:
        continue
    if m.get("class") == "TPV" and m.get("mode", 0) >= 2 and "track" in m:
        tpv.append(m)
if len(tpv) < 5:
    sys.exit(f"only {len(tpv)} TPV reports with a fix and a track")
for m in tpv:
    if abs((m["track"] - 123.0 + 180) % 360 - 180) > 1.5:
        sys.exit(f"track {m['track']} not within 1.5 deg of 123")
    if abs(m["speed"] - 15.0) > 0.05:
        sys.exit(f"speed {m['speed']} not within 0.05 m/s of 15")
    if abs(m["lat"] - 51.08) > 0.01 or abs(m["lon"] + 114.13) > 0.01:
        sys.exit(f"position {m['lat']}, {m['lon']} not near the start")
if not (tpv[-1]["lat"] < tpv[0]["lat"] and tpv[-1]["lon"] > tpv[0]["lon"]):
    sys.exit("the position does not move south-east")
kinds = []
for line in open(sys.argv[2], newline=""):
    assert line.endswith("\r\n"), repr(line)
    body, cs = line[1:-2].split("*")
    x = 0
    for ch in body:
        x ^= ord(ch)
    if f"{x:02X}" != cs:
        sys.exit(f"bad checksum: {line!r}")
    kinds.append(body.split(",")[0])
if kinds[:3] != ["GPRMC", "GPGGA", "GPVTG"] or len(kinds) % 3:
    sys.exit(f"sentences {kinds[:6]}")
print(f"ok: {len(tpv)} TPV, track {min(m['track'] for m in tpv):.2f}..{max(m['track'] for m in tpv):.2f}, "
      f"speed {tpv[0]['speed']}, {len(kinds)} sentences logged")
PY
rm -rf "$work"
