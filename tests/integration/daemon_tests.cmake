# Integration tests of the magcald daemon (included by tests/integration/CMakeLists.txt): the real binary
# on a private dbus-daemon (never the machine's bus) with emulated hardware (LD_PRELOAD library +
# MAGCALD_EMULATION=config/emulation/paper-platform.toml). Clients: busctl, dbus-send, setpriv.
add_executable(daemon_truth_check ${CMAKE_CURRENT_LIST_DIR}/daemon_truth_check.cpp)
target_link_libraries(daemon_truth_check PRIVATE magcal_emu nlohmann_json::nlohmann_json magcal_warnings)
add_executable(daemon_notify_listen ${CMAKE_CURRENT_LIST_DIR}/daemon_notify_listen.cpp)
target_link_libraries(daemon_notify_listen PRIVATE magcal_warnings)

# Bus-free unit tests of daemon/dbus (authorization decision, change tracker, argument checks, error names).
add_executable(daemon_dbus_units ${CMAKE_CURRENT_LIST_DIR}/daemon_dbus_units.cpp)
target_link_libraries(daemon_dbus_units PRIVATE magcald_dbus GTest::gtest_main magcal_warnings)
target_compile_definitions(daemon_dbus_units PRIVATE MAGCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(daemon_dbus_units DISCOVERY_TIMEOUT 60 TEST_PREFIX "daemon.unit.")

set(_env ${MAGCAL_DAEMON_TEST_ENV} "NOTIFY_LISTEN=$<TARGET_FILE:daemon_notify_listen>")
foreach(_t properties access hiddenproc secondinstance defaults smbus sweep fault badconfig stream policy notify transfer qmc iio consistency mounting drift interference)
  add_test(NAME daemon.${_t} COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/daemon_test_${_t}.sh)
  set_tests_properties(daemon.${_t} PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 170 SKIP_RETURN_CODE 77 LABELS "integration;daemon")
endforeach()
# Modes level and heading on an emulated vehicle that only yaws: level, 3° roll given with SetAttitude, 3° roll
# not given; mode heading from three held headings.
foreach(_s level roll_given roll_assumed heading)
  add_test(NAME daemon.level_${_s} COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/daemon_test_level.sh ${_s})
  set_tests_properties(daemon.level_${_s} PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 200 SKIP_RETURN_CODE 77 LABELS "integration;daemon")
endforeach()
# COST (seconds measured in a -j4 run): ctest starts the costliest first, so the long waits on emulated
# time overlap the hundreds of short tests instead of trailing after them (a fresh build folder has no
# CTestCostData.txt to learn it from).
# (2026-12-22: the level tests at 30 °/s with 5-s still periods, the sweeps at 120 °/s.)
foreach(_s level roll_given roll_assumed heading)
  set_tests_properties(daemon.level_${_s} PROPERTIES COST 70)
endforeach()
set_tests_properties(daemon.transfer PROPERTIES COST 52)
set_tests_properties(daemon.sweep PROPERTIES COST 47)
set_tests_properties(daemon.qmc PROPERTIES COST 38)
set_tests_properties(daemon.properties PROPERTIES COST 35)
set_tests_properties(daemon.consistency PROPERTIES COST 40)   # 31 s of emulated time: a 12-s disturbance and 8 s after it
set_tests_properties(daemon.mounting PROPERTIES COST 38)      # daemon.qmc's 4-sensor sweep, one mounting typed 90° off
# daemon.drift: a sweep, a 10-µT step at 40 s, learned (apply), rolled back, learned again (suggest): 101-108 s.
# Its own bounds add up to 40 + 300 + 120 s, so its TIMEOUT lets it fail with its own message.
set_tests_properties(daemon.drift PROPERTIES COST 110 TIMEOUT 480)
set_tests_properties(daemon.interference PROPERTIES COST 22)   # 19-22 s: 1.5-s load steps until the fit ends (11-12 s), a restart

# systemd/: the unit passes `systemd-analyze verify` silently (it exits 0 even on unknown keys, so any
# output is a failure; toolchain.md §4), and the sysusers.d file creates the magcald user.
add_test(NAME systemd.verify_unit
         COMMAND sh -c "out=$(\"$1\" verify --man=no \"$2\" 2>&1); rc=$?; if [ -n \"$out\" ] || [ $rc -ne 0 ]; then printf '%s\\n' \"$out\"; exit 1; fi; echo 'systemd-analyze verify: silent, rc 0'"
                 verify ${SYSTEMD_ANALYZE_EXECUTABLE} ${MAGCALD_VERIFY_UNIT})
set_tests_properties(systemd.verify_unit PROPERTIES LABELS "integration;systemd")
add_test(NAME systemd.install_layout COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/daemon_test_install.sh ${PROJECT_BINARY_DIR})
set_tests_properties(systemd.install_layout PROPERTIES LABELS "integration;systemd")
add_test(NAME systemd.sysusers_dry_run
         COMMAND sh -c "root=$(mktemp -d) && out=$(\"$1\" --dry-run --root=\"$root\" \"$2\" 2>&1); rc=$?; rm -rf \"$root\"; printf '%s\\n' \"$out\"; [ $rc -eq 0 ] && printf '%s' \"$out\" | grep -q \"Creating user 'magcald'\" && printf '%s' \"$out\" | grep -q \"Creating group 'magcal'\" && printf '%s' \"$out\" | grep -q \"Creating user 'magcald-bridge'\""
                 sysusers ${SYSTEMD_SYSUSERS_EXECUTABLE} ${PROJECT_SOURCE_DIR}/systemd/magcald.sysusers.conf)
set_tests_properties(systemd.sysusers_dry_run PROPERTIES LABELS "integration;systemd")

# Temperature compensation: sweeps at 15 and 40 °C, then the field at 10 °C against the truth (two sweeps of
# ~31 s and the still phase: ~80 s of emulated time).
add_test(NAME daemon.temperature COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/daemon_test_temperature.sh)
set_tests_properties(daemon.temperature PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 200 SKIP_RETURN_CODE 77 LABELS "integration;daemon"
                     COST 85)

# daemon.consistency's verdict when no read lands in a window (a loaded machine): a named failure.
add_test(NAME daemon.consistency_empty_window COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/consistency_verdict_test.sh)
set_tests_properties(daemon.consistency_empty_window PROPERTIES ENVIRONMENT "SOURCE_DIR=${PROJECT_SOURCE_DIR}" TIMEOUT 30
                     LABELS "integration;daemon")
