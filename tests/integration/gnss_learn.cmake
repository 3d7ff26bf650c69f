# Learning the heading calibration from the GNSS course, with no sweep, through the real magcald, a real
# gpsd (Debian's), magcald-bridge and the emulation's driving platform and GNSS sidecar
# (gnss_learn_test.sh). Long by contract (7 minutes of driving, about 8.5 minutes in all): the highest COST,
# so ctest starts it first and the short tests run beside it.
add_test(NAME gnss.learn_from_driving COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/gnss_learn_test.sh)
set_tests_properties(gnss.learn_from_driving PROPERTIES
  ENVIRONMENT "${MAGCAL_DAEMON_TEST_ENV};BRIDGE=$<TARGET_FILE:magcald-bridge>;EMU_GNSS=$<TARGET_FILE:magcald-emu-gnss>"
  TIMEOUT 720 COST 600 SKIP_RETURN_CODE 77 LABELS "integration;bridge;gnss")
