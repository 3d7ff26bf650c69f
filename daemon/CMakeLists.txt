# daemon/: wires lib/ to the world (config files, D-Bus, systemd, storage).
#   daemon/core/      magcald_core static library: config, store, acquisition, calibration session (no sdbus here)
#   daemon/dbus/      sdbus-c++ adaptors generated from ../dbus/*.xml
#   daemon/magcald/   the daemon's main
#   daemon/magcalctl/ the command-line client
#   daemon/bridge/    magcald-bridge: headings as NMEA 0183 and Signal K for navigation software
foreach(_d core dbus magcald magcalctl bridge)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()
if(NOT TARGET magcald_core)
  add_library(magcald_core INTERFACE)
endif()
