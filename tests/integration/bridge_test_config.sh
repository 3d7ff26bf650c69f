#!/bin/bash
# magcald-bridge refuses a bad config, naming file, line and key ("FILE:LINE: KEY: ..."), both with
# --check-config and at start (exit 1, nothing bound); the shipped config/bridge.conf is valid; a good
# minimal one passes --check-config with exit 0. What the start would refuse is refused by --check-config
# too: ports not in digits ("+47247", " 47247"), one port on two TCP servers, multicast and non-local
# listen addresses.
set -euo pipefail
: "${BRIDGE:?}" "${SOURCE_DIR:?}"
WORK=$(mktemp -d /tmp/magcald-bridge-config.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$BRIDGE" --config "$SOURCE_DIR/config/bridge.conf" --check-config || fail "the shipped config/bridge.conf is invalid"

# expect_refused NAME 'EXPECTED LINE' <<TOML: both --check-config and a start must fail with that message
expect_refused() {
    local name=$1 want=$2 f="$WORK/$1.conf" out rc
    cat >"$f"
    rc=0; out=$("$BRIDGE" --config "$f" --check-config 2>&1) || rc=$?
    [ $rc -eq 1 ] || fail "$name: --check-config exited $rc: $out"
    grep -qF -- "$f:$want" <<<"$out" || fail "$name: expected '$f:$want' in: $out"
    rc=0; out=$(timeout 5 "$BRIDGE" --config "$f" 2>&1) || rc=$?
    [ $rc -eq 1 ] || fail "$name: start exited $rc (expected 1): $out"
    grep -qF -- "$f:$want" <<<"$out" || fail "$name: start did not name the problem: $out"
    echo "refused $name: $(grep -F -- "$f:$want" <<<"$out" | head -1)"
}

expect_refused rate '5: nmea.rate_hz: expected a number from 1 to 50 (got 80)' <<'EOT'
[dbus]
bus = "session"

[nmea]
rate_hz = 80
[nmea.tcp]
EOT
expect_refused talker '2: nmea.talker: expected two upper-case letters or digits' <<'EOT'
[nmea]
talker = "h*"
[nmea.tcp]
EOT
expect_refused sentence '3: nmea.sentences: expected an array of "HDG", "HDT", "HDM" (got "RMC")' <<'EOT'
[nmea]
sentences = ["HDT",
  "RMC"]
[nmea.tcp]
EOT
expect_refused unknown '3: nmea.tcp.port: unknown key; expected one of listen, max_clients, max_clients_per_peer, client_buffer_bytes, max_backlog_s' <<'EOT'
[nmea]
[nmea.tcp]
port = 10110
EOT
expect_refused clients '3: nmea.tcp.max_clients: expected an integer from 1 to 16 (got 100)' <<'EOT'
[nmea.tcp]
listen = "127.0.0.1:10110"
max_clients = 100
EOT
expect_refused listen '2: nmea.tcp.listen: expected "HOST:PORT" with a port from 1 to 65535 (got "127.0.0.1:99999")' <<'EOT'
[nmea.tcp]
listen = "127.0.0.1:99999"
EOT
# What the start would refuse (or took wrongly: "+47247" and " 47247" were listened on as 47247)
expect_refused plusport '2: nmea.tcp.listen: expected "HOST:PORT" with a port from 1 to 65535 (got "127.0.0.1:+47247")' <<'EOT'
[nmea.tcp]
listen = "127.0.0.1:+47247"
EOT
expect_refused spaceport '2: nmea.tcp.listen: expected "HOST:PORT" with a port from 1 to 65535 (got "127.0.0.1: 47247")' <<'EOT'
[nmea.tcp]
listen = "127.0.0.1: 47247"
EOT
expect_refused sameport '4: signalk.tcp.listen: port 47247 is nmea.tcp.listen'"'"'s already (line 2: "127.0.0.1:47247")' <<'EOT'
[nmea.tcp]
listen = "127.0.0.1:47247"
[signalk.tcp]
listen = "127.0.0.1:47247"
EOT
expect_refused multicast '2: nmea.tcp.listen: cannot listen on "239.1.2.3:47247": a multicast or broadcast address' <<'EOT'
[nmea.tcp]
listen = "239.1.2.3:47247"
EOT
expect_refused nonlocal '2: signalk.tcp.listen: cannot listen on "192.0.2.1:47247": not an address of this host' <<'EOT'
[signalk.tcp]
listen = "192.0.2.1:47247"
EOT
expect_refused backlog '3: nmea.tcp.max_backlog_s: expected a number from 0.5 to 60 (got 0)' <<'EOT'
[nmea.tcp]
listen = "127.0.0.1:47247"
max_backlog_s = 0
EOT
expect_refused sendto '1: signalk.udp.send_to: missing; expected "HOST:PORT"' <<'EOT'
[signalk.udp]
EOT
expect_refused bus '2: dbus.bus: expected "system", "session" or a D-Bus address' <<'EOT'
[dbus]
bus = "sytem"
[nmea.tcp]
EOT
expect_refused syntax '2: syntax error' <<'EOT'
[nmea]
rate_hz = = 3
EOT
expect_refused nooutput '1: no output' <<'EOT'
[nmea]
rate_hz = 5
EOT

cat >"$WORK/good.conf" <<'EOT'
[nmea.udp]
send_to = "127.0.0.1:10110"
[signalk.udp]
send_to = "[::1]:4123"
EOT
"$BRIDGE" --config "$WORK/good.conf" --check-config || fail "a valid config was refused"
rc=0; out=$("$BRIDGE" --config "$WORK/missing.conf" --check-config 2>&1) || rc=$?
[ $rc -eq 1 ] && grep -qF "$WORK/missing.conf" <<<"$out" || fail "a missing file: exit $rc, $out"
echo "PASS"
