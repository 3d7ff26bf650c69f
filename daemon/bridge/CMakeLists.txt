# magcald-bridge: a D-Bus client of magcald that serves its headings as NMEA 0183 and Signal K.
# The only magcald program with network access; magcald itself keeps PrivateNetwork=yes.
file(GLOB _bridge_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM _bridge_src ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(magcald_bridge STATIC ${_bridge_src})
target_include_directories(magcald_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Not magcald_core: the bridge shares only the config reader (magcald_config_text) and the header-only limits
# table (daemon/core/limits.hpp, as "core/limits.hpp") with magcald.
target_include_directories(magcald_bridge PUBLIC ${PROJECT_SOURCE_DIR}/daemon)
target_link_libraries(magcald_bridge PUBLIC magcald_config_text magcald_log magcald_client magcal_nav magcal_model SDBusCpp::sdbus-c++ spdlog::spdlog
                                            PkgConfig::SYSTEMD magcal_sanitizers
                                     PRIVATE magcal_warnings)
target_compile_definitions(magcald_bridge PRIVATE MAGCALD_VERSION="${PROJECT_VERSION}")

add_executable(magcald-bridge main.cpp)
target_link_libraries(magcald-bridge PRIVATE magcald_bridge CLI11::CLI11 magcal_warnings magcal_sanitizers)
target_compile_definitions(magcald-bridge PRIVATE MAGCALD_VERSION="${PROJECT_VERSION}")
install(TARGETS magcald-bridge RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
