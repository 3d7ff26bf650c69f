cmake_minimum_required(VERSION 3.25)
project(magcald VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)   # the emulation preload library links lib/ code
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(MAGCAL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MAGCAL_TSAN "Build with ThreadSanitizer" OFF)
option(MAGCAL_BENCHMARKS "Build the Google Benchmark programs" ON)
option(MAGCAL_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(MAGCAL_INSTALL_EMULATION "Also install the emulation preload library and emulated platforms (demos, tests; the magcald-emulation package)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(GNUInstallDirs)
include(cmake/Dependencies.cmake)
include(cmake/Warnings.cmake)

# Where the installed data (magnetic models) live; the build tree copy is the fallback.
set(MAGCAL_DATA_INSTALL_DIR "${CMAKE_INSTALL_FULL_DATADIR}/magcald")
set(MAGCAL_SOURCE_DATA_DIR "${CMAKE_SOURCE_DIR}/data")

add_subdirectory(lib)
add_subdirectory(emulation)
add_subdirectory(daemon)
foreach(_d data systemd dbus)
  add_subdirectory(${_d})
endforeach()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(MAGCAL_BENCHMARKS)
  add_subdirectory(bench)
endif()
