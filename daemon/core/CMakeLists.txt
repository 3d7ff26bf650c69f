# magcald_core: the daemon's logic without D-Bus or the main loop (config, store, acquisition,
# calibration sweeps, the Service the D-Bus adaptors sit on). Emulated hardware reaches the daemon only
# through the LD_PRELOAD library and /dev/i2c-N, so this links magcal_io, never magcal_emu.
file(GLOB _core_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(magcald_core STATIC ${_core_src})
target_include_directories(magcald_core PUBLIC ${PROJECT_SOURCE_DIR}/daemon ${PROJECT_SOURCE_DIR}/daemon/core)
target_link_libraries(magcald_core
  PUBLIC magcald_config_text magcald_log magcal_fit magcal_heading magcal_geo magcal_io magcal_model magcal_common
         tomlplusplus::tomlplusplus spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads
         magcal_sanitizers
  PRIVATE magcal_warnings)
target_compile_definitions(magcald_core PRIVATE MAGCALD_VERSION="${PROJECT_VERSION}")
