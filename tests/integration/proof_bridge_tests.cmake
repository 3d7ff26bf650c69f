# proof.bridge_hostile: magcald-bridge against a hostile local user and a careless operator, on a private
# bus with the system bus's default policy plus the shipped dbus/org.magcald.Magcald1.conf: forged unicast
# signals (proof_bridge_forge, run as uid 65534), clients that never read, read 1 byte/s or send garbage,
# one address holding many connections, and a bridge short of file descriptors.
add_executable(proof_bridge_forge ${CMAKE_CURRENT_LIST_DIR}/proof/proof_bridge_forge.cpp)
target_link_libraries(proof_bridge_forge PRIVATE PkgConfig::SYSTEMD magcal_warnings magcal_sanitizers)
add_test(NAME proof.bridge_hostile COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/proof/proof_bridge_hostile.sh)
set_tests_properties(proof.bridge_hostile PROPERTIES
  ENVIRONMENT "${MAGCAL_DAEMON_TEST_ENV};BRIDGE=$<TARGET_FILE:magcald-bridge>;FORGE=$<TARGET_FILE:proof_bridge_forge>"
  TIMEOUT 150 SKIP_RETURN_CODE 77 LABELS "integration;proof;bridge" RUN_SERIAL TRUE COST 100)   # rates and CPU: alone
