# tests/ mirrors lib/ (one GoogleTest program per module) plus integration tests of the binaries.
find_package(GTest 1.12 REQUIRED)
include(GoogleTest)

set(MAGCAL_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)

# Each test program compiles as a few unity files of up to 8 sources: GoogleTest, GoogleMock and Eigen
# are parsed once a batch instead of once a file (the test programs are ~100 of the build's ~220
# compiles and the heaviest ones). Test programs only: nothing that ships, the demo or the package
# builds, so their ccache sharing across folders (by relative paths) is untouched; unity files name
# their sources by absolute path. Off for editing one test at a time: -DMAGCAL_UNITY_TESTS=OFF.
option(MAGCAL_UNITY_TESTS "Build each test program as unity batches" ON)

# magcal_test(MODULE DEPS...): builds tests/MODULE/*.cpp into test_MODULE and registers each TEST.
function(magcal_test module)
  cmake_parse_arguments(T "" "" "DEPS" ${ARGN})
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT _src)
    return()
  endif()
  add_executable(test_${module} ${_src})
  set_target_properties(test_${module} PROPERTIES UNITY_BUILD ${MAGCAL_UNITY_TESTS} UNITY_BUILD_BATCH_SIZE 8)
  if(MAGCAL_UNITY_TESTS)
    # A unity file #includes the test sources, so g++ takes each for a header and warns that a TEST_F
    # fixture in its anonymous namespace gives the test class internal linkage: true, and meant.
    target_compile_options(test_${module} PRIVATE -Wno-subobject-linkage)
  endif()
  target_include_directories(test_${module} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${module} PRIVATE ${T_DEPS} GTest::gtest_main GTest::gmock magcal_warnings)
  target_compile_definitions(test_${module} PRIVATE
    MAGCAL_TEST_DATA_DIR="${MAGCAL_TEST_DATA_DIR}"
    MAGCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MAGCAL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 TEST_PREFIX "${module}.")
endfunction()

magcal_test(common  DEPS magcal_common)
magcal_test(model   DEPS magcal_model)
magcal_test(fit     DEPS magcal_fit magcal_emu)
magcal_test(geo     DEPS magcal_geo magcalctl_commands)
magcal_test(heading DEPS magcal_heading magcal_fit magcal_emu)
magcal_test(io      DEPS magcal_io magcal_emu)
magcal_test(emu     DEPS magcal_emu magcal_io)
magcal_test(report  DEPS magcal_report magcal_emu)
magcal_test(daemon  DEPS magcald_core magcal_emu)
magcal_test(nav     DEPS magcal_nav nlohmann_json::nlohmann_json)
magcal_test(bridge  DEPS magcald_bridge)

# Integration tests (shell or C++ driving the real binaries) register themselves here.
add_subdirectory(integration)

# libFuzzer targets (clang build dir, scripts/fuzz.sh).
if(MAGCAL_FUZZ)
  add_subdirectory(fuzz)
endif()
