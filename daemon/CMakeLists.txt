# daemon/: wires lib/ to the world (config files, D-Bus, systemd, storage).
#   daemon/config_text/ magcald_config_text: strict TOML reading and file:line: key: messages (magcald and the bridge)
#   daemon/log/       magcald_log: the log calls (spdlog's default logger, its templates compiled once)
#   daemon/core/      magcald_core static library: config, store, acquisition, calibration session (no sdbus here)
#   daemon/dbus/      sdbus-c++ adaptors generated from ../dbus/*.xml
#   daemon/magcald/   the daemon's main
#   daemon/magcalctl/ the command-line client
#   daemon/bridge/    magcald-bridge: headings as NMEA 0183 and Signal K for navigation software
foreach(_d config_text log core dbus magcald magcalctl bridge)
  add_subdirectory(${_d})
endforeach()
