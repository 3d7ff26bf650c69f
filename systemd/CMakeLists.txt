# systemd/: the unit, the sysusers.d user, the udev rule. Installed where Debian 12 looks for them
# (paths from systemd.pc / udev.pc; override the cache variables for other layouts).
pkg_get_variable(_unitdir systemd systemdsystemunitdir)
pkg_get_variable(_sysusersdir systemd sysusersdir)
pkg_get_variable(_udevdir udev udevdir)
if(NOT _unitdir)
  set(_unitdir /lib/systemd/system)
endif()
if(NOT _sysusersdir)
  set(_sysusersdir /usr/lib/sysusers.d)
endif()
if(NOT _udevdir)
  set(_udevdir /lib/udev)
endif()
set(MAGCALD_SYSTEMD_UNIT_DIR "${_unitdir}" CACHE PATH "systemd system unit directory")
set(MAGCALD_SYSUSERS_DIR "${_sysusersdir}" CACHE PATH "sysusers.d directory")
set(MAGCALD_UDEV_RULES_DIR "${_udevdir}/rules.d" CACHE PATH "udev rules directory")

# The installed unit runs the installed binary: ExecStart is filled in at install time, so
# `cmake --install BUILD --prefix /usr` gives ExecStart=/usr/sbin/magcald whatever the configure-time prefix.
install(CODE "
  set(MAGCALD_EXEC_PATH \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SBINDIR}/magcald\")
  configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/magcald.service.in\" \"${CMAKE_CURRENT_BINARY_DIR}/install/magcald.service\" @ONLY)
")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/install/magcald.service DESTINATION ${MAGCALD_SYSTEMD_UNIT_DIR})
# magcald-bridge.service likewise runs the installed bridge with the installed /etc/magcald/bridge.conf.
set(MAGCALD_BRIDGE_CONF "/etc/magcald/bridge.conf" CACHE FILEPATH "the bridge's configuration file (the unit's --config)")
install(CODE "
  set(MAGCALD_BRIDGE_EXEC_PATH \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SBINDIR}/magcald-bridge\")
  set(MAGCALD_BRIDGE_CONF \"${MAGCALD_BRIDGE_CONF}\")
  configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/magcald-bridge.service.in\" \"${CMAKE_CURRENT_BINARY_DIR}/install/magcald-bridge.service\" @ONLY)
")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/install/magcald-bridge.service DESTINATION ${MAGCALD_SYSTEMD_UNIT_DIR})
cmake_path(GET MAGCALD_BRIDGE_CONF PARENT_PATH _bridge_conf_dir)
cmake_path(GET MAGCALD_BRIDGE_CONF FILENAME _bridge_conf_name)
install(FILES ${PROJECT_SOURCE_DIR}/config/bridge.conf DESTINATION ${_bridge_conf_dir} RENAME ${_bridge_conf_name})
# /etc/magcald/magcald.conf: every key commented out with its built-in default (the daemon also starts
# without it); sensors.d/ with an example that is not read (not *.conf). Conffiles in the package.
install(FILES ${PROJECT_SOURCE_DIR}/config/etc/magcald.conf DESTINATION /etc/magcald)
install(FILES ${PROJECT_SOURCE_DIR}/config/etc/sensors.d/00-example.conf.example DESTINATION /etc/magcald/sensors.d)
install(FILES magcald.sysusers.conf DESTINATION ${MAGCALD_SYSUSERS_DIR} RENAME magcald.conf)
install(FILES 60-magcald-i2c.rules DESTINATION ${MAGCALD_UDEV_RULES_DIR})

# systemd-analyze verify needs an ExecStart that exists: a copy of the unit running the build tree's binary,
# checked by the systemd.verify_unit test (tests/integration/daemon_tests.cmake; tests are registered there
# because this directory is added before include(CTest)).
set(MAGCALD_EXEC_PATH "$<TARGET_FILE:magcald>")
configure_file(magcald.service.in ${CMAKE_CURRENT_BINARY_DIR}/verify/magcald.service.in @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/verify/magcald.service
     INPUT ${CMAKE_CURRENT_BINARY_DIR}/verify/magcald.service.in)
set(MAGCALD_VERIFY_UNIT ${CMAKE_CURRENT_BINARY_DIR}/verify/magcald.service CACHE INTERNAL "unit copy for systemd-analyze verify")

set(MAGCALD_BRIDGE_EXEC_PATH "$<TARGET_FILE:magcald-bridge>")
configure_file(magcald-bridge.service.in ${CMAKE_CURRENT_BINARY_DIR}/verify/magcald-bridge.service.in @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/verify/magcald-bridge.service
     INPUT ${CMAKE_CURRENT_BINARY_DIR}/verify/magcald-bridge.service.in)
set(MAGCALD_BRIDGE_VERIFY_UNIT ${CMAKE_CURRENT_BINARY_DIR}/verify/magcald-bridge.service CACHE INTERNAL "bridge unit copy for systemd-analyze verify")
