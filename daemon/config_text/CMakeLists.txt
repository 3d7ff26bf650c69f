# magcald_config_text: strict TOML reading and the file:line: key: messages of every magcald config file,
# shared by magcald_core (magcald.conf, sensors.d) and magcald-bridge (bridge.conf), which need nothing
# else of each other. No knowledge of either program's keys.
add_library(magcald_config_text STATIC toml_reader.cpp config_message.cpp)
target_include_directories(magcald_config_text PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(magcald_config_text PUBLIC tomlplusplus::tomlplusplus fmt::fmt magcal_sanitizers PRIVATE magcal_warnings)
