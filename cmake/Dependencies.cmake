# Every dependency is a Debian 12 package (scripts/install-deps.sh); see docs/toolchain.md.
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(spdlog 1.10 REQUIRED)
find_package(sdbus-c++ 1.2 REQUIRED)
find_package(sdbus-c++-tools 1.2 REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd>=252)

# Debian's GeographicLib ships no CMake target: make the upstream name from pkg-config.
find_package(GeographicLib 2.1 CONFIG QUIET)
if(NOT TARGET GeographicLib::GeographicLib)
  pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib>=2.1)
  add_library(GeographicLib::GeographicLib ALIAS PkgConfig::GEOGRAPHICLIB)
endif()

# libi2c has neither a .pc file nor a CMake config.
find_path(I2C_INCLUDE_DIR NAMES i2c/smbus.h REQUIRED)
find_library(I2C_LIBRARY NAMES i2c REQUIRED)
add_library(I2C::i2c UNKNOWN IMPORTED)
set_target_properties(I2C::i2c PROPERTIES IMPORTED_LOCATION "${I2C_LIBRARY}"
                                          INTERFACE_INCLUDE_DIRECTORIES "${I2C_INCLUDE_DIR}")
