# Integration tests run the real binaries. Each tests/integration/*.cmake registers its own tests
# (ctl_*.cmake: magcalctl; daemon_*.cmake: magcald; ...), so adding a group touches no shared file.
# The programs the integration tests drive (scripts/install-deps.sh installs them): a missing one fails
# the configure step rather than silently dropping the tests that need it.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(BUSCTL_EXECUTABLE busctl REQUIRED)
find_program(DBUS_DAEMON_EXECUTABLE dbus-daemon REQUIRED)
find_program(DBUS_SEND_EXECUTABLE dbus-send REQUIRED)
find_program(SETPRIV_EXECUTABLE setpriv REQUIRED)
find_program(SYSTEMD_ANALYZE_EXECUTABLE systemd-analyze REQUIRED)
find_program(SYSTEMD_SYSUSERS_EXECUTABLE systemd-sysusers REQUIRED)
find_program(I2CDETECT_EXECUTABLE i2cdetect PATHS /usr/sbin /sbin REQUIRED)

# What every test of the real daemon gets: the binaries, the emulation (the paper platform unless the
# test makes its own), the source tree, the truth checker (daemon_tests.cmake builds it).
set(MAGCAL_DAEMON_TEST_ENV
  "MAGCALD=$<TARGET_FILE:magcald>"
  "MAGCALCTL=$<TARGET_FILE:magcalctl>"
  "EMU_PRELOAD=$<TARGET_FILE:magcal_emu_preload>"
  "EMULATION=${PROJECT_SOURCE_DIR}/config/emulation/paper-platform.toml"
  "SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "TRUTH_CHECK=$<TARGET_FILE:daemon_truth_check>")

file(GLOB _integration_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(_part ${_integration_parts})
  include(${_part})
endforeach()
