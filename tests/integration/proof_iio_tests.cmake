# Hostile IIO trees and quiet claims through the real magcald (RELIABILITY.md, second hostile round, rows
# 6-8, 14, 15): private buses, fake sysfs trees in the test's own temp dir.
foreach(_case iio_tree:120 claims_timeout:90)
  string(REPLACE ":" ";" _p ${_case})
  list(GET _p 0 _t)
  list(GET _p 1 _timeout)
  add_test(NAME proof.${_t} COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/proof/proof_${_t}.sh)
  set_tests_properties(proof.${_t} PROPERTIES ENVIRONMENT "${MAGCAL_DAEMON_TEST_ENV}" TIMEOUT ${_timeout}
                       SKIP_RETURN_CODE 77 LABELS "integration;proof")   # no timing verdict: beside the others
endforeach()
