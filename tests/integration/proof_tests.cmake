# Proof tests of the real magcald: faults, watchdog, SIGHUP, D-Bus bad input and authorization,
# SIGKILL during storage, load. Each runs the real binary on a private dbus-daemon with the emulated paper
# platform, through the shared harness tests/integration/daemon_harness.sh (sourced by proof/harness.sh).
foreach(_c load_client dbus_abuse rollback_client)
  add_executable(proof_${_c} ${CMAKE_CURRENT_LIST_DIR}/proof/proof_${_c}.cpp)
  target_link_libraries(proof_${_c} PRIVATE PkgConfig::SYSTEMD magcal_warnings magcal_sanitizers)
endforeach()
add_executable(proof_store_tool ${CMAKE_CURRENT_LIST_DIR}/proof/proof_store_tool.cpp)
target_link_libraries(proof_store_tool PRIVATE magcald_core magcal_warnings)

set(_proof_env ${MAGCAL_DAEMON_TEST_ENV}
  "LOAD_CLIENT=$<TARGET_FILE:proof_load_client>"
  "ABUSE_CLIENT=$<TARGET_FILE:proof_dbus_abuse>"
  "STORE_TOOL=$<TARGET_FILE:proof_store_tool>"
  "ROLLBACK_CLIENT=$<TARGET_FILE:proof_rollback_client>")
# name:timeout_s
foreach(_case faults:150 watchdog:90 sighup:120 dbus_input:150 kill_daemon:1500 load:200 storage:90 hostile:150)
  string(REPLACE ":" ";" _p ${_case})
  list(GET _p 0 _t)
  list(GET _p 1 _timeout)
  add_test(NAME proof.${_t} COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/proof/proof_${_t}.sh)
  set_tests_properties(proof.${_t} PROPERTIES ENVIRONMENT "${_proof_env}" TIMEOUT ${_timeout}
                       LABELS "integration;proof")
endforeach()
# Only the proofs whose verdicts are about time run alone: load (no missed acquisition deadline, latency)
# and watchdog (no ping gap above WATCHDOG_USEC). The others judge files, states and error names, and
# each has its own bus, emulated world and temporary folder, so they run beside the rest; kill_daemon,
# the longest (200 start-kill rounds), starts first (COST, seconds measured).
set_tests_properties(proof.load proof.watchdog PROPERTIES RUN_SERIAL TRUE)
set_tests_properties(proof.kill_daemon PROPERTIES COST 130)   # 187 s before the per-round swap moved into proof_store_tool
