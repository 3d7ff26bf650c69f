# magcald-bridge (daemon/bridge), included after daemon_tests.cmake (daemon_truth_check): config checks, and the real bridge between the real magcald (private
# bus, emulated still platform: bridge_harness.sh) and real navigation software: plain socket clients,
# gpsd/gpspipe (Debian) and Signal K server (npm; scripts/install-nav-clients.sh). In CI (CI=true) a
# missing gpsd or signalk-server fails its test; elsewhere it is skipped.
set(MAGCALD_SIGNALK_PREFIX "/opt/magcald-test/signalk" CACHE PATH "where scripts/install-nav-clients.sh put signalk-server")
add_test(NAME bridge.config COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/bridge_test_config.sh)
set_tests_properties(bridge.config PROPERTIES ENVIRONMENT "BRIDGE=$<TARGET_FILE:magcald-bridge>;SOURCE_DIR=${PROJECT_SOURCE_DIR}"
                     TIMEOUT 60 LABELS "integration;bridge")
set(_bridge_env ${MAGCAL_DAEMON_TEST_ENV}
  "BRIDGE=$<TARGET_FILE:magcald-bridge>"
  "SIGNALK_PREFIX=${MAGCALD_SIGNALK_PREFIX}")
foreach(_t stream gpsd signalk fault course gate)
  add_test(NAME bridge.${_t} COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/bridge_test_${_t}.sh)
  set_tests_properties(bridge.${_t} PROPERTIES ENVIRONMENT "${_bridge_env}" TIMEOUT 120 SKIP_RETURN_CODE 77
                       LABELS "integration;bridge")
endforeach()
set_tests_properties(bridge.signalk PROPERTIES COST 110)   # COST: see daemon_tests.cmake
set_tests_properties(bridge.stream PROPERTIES COST 75)
set_tests_properties(bridge.gpsd bridge.fault PROPERTIES COST 50)
set_tests_properties(bridge.course PROPERTIES COST 30)   # gpsd and the bridge's [gnss] (about 20 s)
add_test(NAME systemd.verify_bridge_unit
         COMMAND sh -c "out=$(\"$1\" verify --man=no \"$2\" 2>&1); rc=$?; if [ -n \"$out\" ] || [ $rc -ne 0 ]; then printf '%s\\n' \"$out\"; exit 1; fi; echo 'systemd-analyze verify: silent, rc 0'"
                 verify ${SYSTEMD_ANALYZE_EXECUTABLE} ${MAGCALD_BRIDGE_VERIFY_UNIT})
set_tests_properties(systemd.verify_bridge_unit PROPERTIES LABELS "integration;systemd;bridge")
add_test(NAME systemd.bridge_install_layout COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/bridge_test_install.sh ${PROJECT_BINARY_DIR})
set_tests_properties(systemd.bridge_install_layout PROPERTIES LABELS "integration;systemd;bridge")
# The bridge harness itself: every process a bridge test starts is stopped on every way out of it.
add_test(NAME bridge.harness_cleanup COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/harness_test_cleanup.sh)
set_tests_properties(bridge.harness_cleanup PROPERTIES ENVIRONMENT "${_bridge_env}" TIMEOUT 180 SKIP_RETURN_CODE 77
                     LABELS "integration;bridge")
