# libFuzzer targets (clang only, -DMAGCAL_FUZZ=ON). scripts/fuzz.sh configures a separate clang build dir
# with CMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link,address,undefined so lib/ and daemon/core are instrumented
# too; each target here links the libFuzzer driver (-fsanitize=fuzzer). Seed corpora: corpus/<target>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "MAGCAL_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++): fuzz targets skipped")
  return()
endif()
if(NOT CMAKE_CXX_FLAGS MATCHES "fuzzer-no-link")
  message(STATUS "fuzz: CMAKE_CXX_FLAGS lacks -fsanitize=fuzzer-no-link; only the targets' own files get coverage")
endif()

# magcal_fuzz(NAME DEPS...): tests/fuzz/fuzz_NAME.cpp -> fuzz_NAME
function(magcal_fuzz name)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN} magcal_warnings)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_property(GLOBAL APPEND PROPERTY MAGCAL_FUZZ_TARGETS fuzz_${name})
endfunction()

magcal_fuzz(csv_samples magcal_common)
magcal_fuzz(emulation_config magcal_emu)
magcal_fuzz(config magcald_core)
magcal_fuzz(calibration_file magcald_core)
magcal_fuzz(dbus_args magcald_dbus magcald_core)
get_property(_fuzz_targets GLOBAL PROPERTY MAGCAL_FUZZ_TARGETS)
add_custom_target(fuzz_all DEPENDS ${_fuzz_targets})
