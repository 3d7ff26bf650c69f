#!/bin/bash
# The test subject of harness_test_cleanup.sh: a bridge test's processes (private dbus-daemon, magcald,
# magcald-bridge, gpsd; in mode "fail" also signalk-server and a process that ignores SIGTERM), all up,
# then one way out (MODE, $1):
#   fail     a failed check (fail)          errexit  a command failing under set -e
#   term     SIGTERM while it waits         hup      SIGHUP while it waits
#   pass     the script's normal end
# Once everything runs it writes its $WORK (in every command line it started) to $CLEANUP_PROBE and
# waits for $CLEANUP_PROBE.go.
MODE=${1:?mode}
: "${CLEANUP_PROBE:?}"
source "$(dirname "$0")/bridge_harness.sh"
require_program gpsd gpsd

start_world
cat >"$BRIDGE_CONF" <<EOT
[dbus]
bus = "$BUS_ADDR"
[nmea]
sentences = ["HDG"]
[nmea.tcp]
listen = "127.0.0.1:$(free_port tcp)"
EOT
start_bridge
start_gpsd
if [ "$MODE" = fail ]; then
    : "${SIGNALK_PREFIX:=/opt/magcald-test/signalk}"
    SK_BIN="$SIGNALK_PREFIX/node_modules/signalk-server/bin/signalk-server"
    require_program node node
    require_program signalk-server "$SK_BIN"
    mkdir -p "$WORK/signalk"
    HTTP=$(free_port tcp)
    printf '{ "mdns": false, "ssl": false, "port": %d, "pipedProviders": [] }\n' "$HTTP" >"$WORK/signalk/settings.json"
    echo '{}' >"$WORK/signalk/package.json"
    PORT=$HTTP node "$SK_BIN" -c "$WORK/signalk" >"$WORK/signalk.log" 2>&1 &
    EXTRA_PIDS+=($!)
    wait_for 40 "signalk-server on $HTTP" python3 -c 'import sys, urllib.request; urllib.request.urlopen(sys.argv[1], timeout=2)' \
        "http://127.0.0.1:$HTTP/signalk"
    # only SIGKILL stops it: the cleanup must not wait for it forever
    bash -c 'trap "" TERM; while :; do sleep 0.2; done' "$WORK/stubborn" &
fi
echo "$WORK" >"$CLEANUP_PROBE"
log "all up ($MODE)"
wait_for 30 "the test's go ($CLEANUP_PROBE.go: it has counted our processes)" test -e "$CLEANUP_PROBE.go"
case "$MODE" in
    fail) fail "forced failure (harness cleanup test)" ;;
    errexit) false ;;
    term | hup) wait_for 60 "a signal" false ;;
    pass) ;;
    *) fail "unknown mode $MODE" ;;
esac
log "PASS"
