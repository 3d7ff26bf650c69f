# magcalctl: command-line client. Every cmd_*.cpp is one subcommand (commands.hpp lists them); the
# helpers without CLI11 (calibration_json.cpp, ...) stay in small TUs so incremental builds are cheap.
# The subcommands are the library magcalctl_commands, so tests link the real code; the executable is
# main.cpp on top of it.
file(GLOB _magcalctl_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM _magcalctl_src ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(magcalctl_commands STATIC ${_magcalctl_src})
target_include_directories(magcalctl_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The daemon's limits table (daemon/core/limits.hpp, header only): magcalctl reads calibration files by it.
target_include_directories(magcalctl_commands PRIVATE ${PROJECT_SOURCE_DIR}/daemon)
# Online subcommands (cmd_online_*.cpp) talk D-Bus through the generated proxies (magcald_client).
target_link_libraries(magcalctl_commands
  PUBLIC magcal_fit magcal_heading magcal_geo magcal_report magcal_model magcal_common magcald_client
         CLI11::CLI11 nlohmann_json::nlohmann_json SDBusCpp::sdbus-c++ magcal_sanitizers
  PRIVATE magcal_warnings)

add_executable(magcalctl main.cpp)
target_link_libraries(magcalctl PRIVATE magcalctl_commands magcal_warnings)
install(TARGETS magcalctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES completion/magcalctl DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
