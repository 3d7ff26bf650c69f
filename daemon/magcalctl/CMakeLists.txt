# magcalctl: command-line client. Every cmd_*.cpp is one subcommand (commands.hpp lists them); the
# helpers without CLI11 (calibration_json.cpp, ...) stay in small TUs so incremental builds are cheap.
file(GLOB _magcalctl_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(magcalctl ${_magcalctl_src})
target_include_directories(magcalctl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(magcalctl PRIVATE magcal_fit magcal_heading magcal_geo magcal_report magcal_model magcal_common
                                        CLI11::CLI11 nlohmann_json::nlohmann_json magcal_warnings magcal_sanitizers)
# Online subcommands (cmd_online_*.cpp) talk D-Bus: sdbus-c++, and the daemon's client code if it exists.
file(GLOB _magcalctl_online CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_online_*.cpp)
if(_magcalctl_online)
  target_link_libraries(magcalctl PRIVATE SDBusCpp::sdbus-c++)
endif()
if(TARGET magcald_client)
  target_link_libraries(magcalctl PRIVATE magcald_client)
endif()
install(TARGETS magcalctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES completion/magcalctl DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
