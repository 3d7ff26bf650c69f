# Sensor I/O through the real Linux code path (owner "hw"): the LD_PRELOAD emulation answering the
# stock i2c-tools (one process per command, state shared between them) and LinuxI2cBus itself.
set(_hw_work ${CMAKE_CURRENT_BINARY_DIR}/i2c_tools_work)

set(_single ${PROJECT_SOURCE_DIR}/config/emulation/single.toml)
set(_paper ${PROJECT_SOURCE_DIR}/config/emulation/paper-platform.toml)
foreach(_case detect get_after_set nack_eremoteio no_emulation transfer_burst truth_log qmc5883l)
  set(_emulation ${_paper})
  if(_case STREQUAL "transfer_burst" OR _case STREQUAL "truth_log")
    set(_emulation ${_single})
  elseif(_case STREQUAL "qmc5883l")
    set(_emulation ${PROJECT_SOURCE_DIR}/tests/data/emulation/qmc-single.toml)
  endif()
  add_test(NAME i2c_tools.${_case}
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/i2c_tools_test.sh ${_case}
                   $<TARGET_FILE:magcal_emu_preload> ${_emulation} ${_hw_work})
  set_tests_properties(i2c_tools.${_case} PROPERTIES TIMEOUT 60 LABELS "integration;hw")
endforeach()

# A C program built with _FORTIFY_SOURCE=2: open() becomes __open_2 (checked with nm first).
add_executable(i2c_fortify_open ${CMAKE_CURRENT_LIST_DIR}/i2c_fortify_open.c)
target_compile_options(i2c_fortify_open PRIVATE -O2 -U_FORTIFY_SOURCE -D_FORTIFY_SOURCE=2)
add_dependencies(i2c_fortify_open magcal_emu_preload)
add_test(NAME i2c_tools.fortify_open
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/i2c_tools_test.sh fortify_open
                 $<TARGET_FILE:magcal_emu_preload> ${PROJECT_SOURCE_DIR}/config/emulation/paper-platform.toml ${_hw_work}
                 $<TARGET_FILE:i2c_fortify_open>)
set_tests_properties(i2c_tools.fortify_open PROPERTIES TIMEOUT 60 LABELS "integration;hw")

add_executable(i2c_linux_bus_preload ${CMAKE_CURRENT_LIST_DIR}/i2c_linux_bus_preload.cpp)
target_link_libraries(i2c_linux_bus_preload PRIVATE magcal_io magcal_emu GTest::gtest_main magcal_warnings)
add_dependencies(i2c_linux_bus_preload magcal_emu_preload)
file(MAKE_DIRECTORY ${_hw_work})
set(_paper_tests LinuxI2cBusReadsAllTwelveSensors SelfTestThroughTheKernelInterface)
set(_faults_tests ExactCountsAndEveryFaultByKind PlainReadWriteAndSmbusThroughLibi2c)
foreach(_suite Paper Faults)
  if(_suite STREQUAL "Paper")
    set(_emulation ${PROJECT_SOURCE_DIR}/config/emulation/paper-platform.toml)
    set(_tests ${_paper_tests})
  else()
    set(_emulation ${PROJECT_SOURCE_DIR}/tests/data/emulation/faults.toml)
    set(_tests ${_faults_tests})
  endif()
  foreach(_t IN LISTS _tests)
    # Each test is its own process: a fresh emulated world (the test deletes its state file first).
    add_test(NAME i2c_tools.linux_bus.${_suite}.${_t}
             COMMAND i2c_linux_bus_preload --gtest_filter=${_suite}.${_t})
    set_tests_properties(i2c_tools.linux_bus.${_suite}.${_t} PROPERTIES
      ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:magcal_emu_preload>;MAGCALD_EMULATION=${_emulation};MAGCALD_EMULATION_STATE=${_hw_work}/state-${_suite}-${_t}"
      FAIL_REGULAR_EXPRESSION "0 tests from 0 test suites ran"
      TIMEOUT 60 LABELS "integration;hw")
  endforeach()
endforeach()

# LinuxI2cBus on an SMBus-only adapter (the kernel's i2c-stub, PC SMBus controllers): tests/data/emulation/smbus.toml.
add_executable(i2c_smbus_preload ${CMAKE_CURRENT_LIST_DIR}/i2c_smbus_preload.cpp)
target_link_libraries(i2c_smbus_preload PRIVATE magcal_io magcal_emu GTest::gtest_main magcal_warnings ${CMAKE_DL_LIBS})
add_dependencies(i2c_smbus_preload magcal_emu_preload)
foreach(_t AdapterWithoutI2cOpensOnTheSmbusPath HmcBehindAMuxAndQmcReadExactlyOneBlockPerSample)
  add_test(NAME i2c_tools.smbus.${_t} COMMAND i2c_smbus_preload --gtest_filter=Smbus.${_t})
  set_tests_properties(i2c_tools.smbus.${_t} PROPERTIES
    ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:magcal_emu_preload>;MAGCALD_EMULATION=${PROJECT_SOURCE_DIR}/tests/data/emulation/smbus.toml;MAGCALD_EMULATION_STATE=${_hw_work}/state-smbus-${_t}"
    FAIL_REGULAR_EXPRESSION "0 tests from 0 test suites ran"
    TIMEOUT 60 LABELS "integration;hw")
endforeach()
