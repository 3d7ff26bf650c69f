#!/bin/bash
# Sourced by the demo and the integration tests: a private dbus-daemon (never the machine's system bus).
#   launch_private_bus CONF_FILE SOCKET TYPE BODY
# writes CONF_FILE (bus TYPE session|system, listening on SOCKET, EXTERNAL auth, then BODY: limits,
# policies, includes), starts dbus-daemon on it in the background (pid in BUS_PID, log next to the
# config as dbus.log) and waits for the socket, which every uid may then connect to. Returns 1 with a
# message on stderr when the bus does not come up.
# OPEN_BUS_POLICY: a policy under which every uid may connect, own and call anything (the authorization
# under test is then the daemon's own).
OPEN_BUS_POLICY='  <policy context="default">
    <allow user="*"/>
    <allow own="*"/>
    <allow send_type="method_call"/>
    <allow send_destination="*" eavesdrop="true"/>
    <allow eavesdrop="true"/>
  </policy>'

# SYSTEM_BUS_POLICY: the system bus's default rules (as /usr/share/dbus-1/system.conf): every uid may
# connect and send signals (also unicast, to any connection), nobody may own a name or call a method
# unless a policy file (the shipped dbus/org.magcald.Magcald1.conf, included after it) allows it.
SYSTEM_BUS_POLICY='  <policy context="default">
    <allow user="*"/>
    <deny own="*"/>
    <deny send_type="method_call"/>
    <allow send_type="signal"/>
    <allow send_requested_reply="true" send_type="method_return"/>
    <allow send_requested_reply="true" send_type="error"/>
    <allow receive_type="method_call"/>
    <allow receive_type="method_return"/>
    <allow receive_type="error"/>
    <allow receive_type="signal"/>
    <allow send_destination="org.freedesktop.DBus" send_interface="org.freedesktop.DBus"/>
    <allow send_destination="org.freedesktop.DBus" send_interface="org.freedesktop.DBus.Introspectable"/>
  </policy>'

launch_private_bus() {
    local conf=$1 socket=$2 type=$3 body=$4
    local log
    log="$(dirname "$conf")/dbus.log"
    cat >"$conf" <<EOF
<!DOCTYPE busconfig PUBLIC "-//freedesktop//DTD D-Bus Bus Configuration 1.0//EN"
 "http://www.freedesktop.org/standards/dbus/1.0/busconfig.dtd">
<busconfig>
  <type>$type</type>
  <listen>unix:path=$socket</listen>
  <auth>EXTERNAL</auth>
$body
</busconfig>
EOF
    dbus-daemon --config-file="$conf" --nofork --nopidfile >"$log" 2>&1 &
    BUS_PID=$!
    local _
    for _ in $(seq 100); do
        [ -S "$socket" ] && break
        sleep 0.05
    done
    if [ ! -S "$socket" ]; then
        echo "private dbus-daemon did not start: $(cat "$log")" >&2
        return 1
    fi
    chmod 777 "$socket"
}
