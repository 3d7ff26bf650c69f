# magcald: the daemon executable (CLI, logging, the single poll() loop, systemd notification).
add_executable(magcald main.cpp event_loop.cpp)
target_link_libraries(magcald PRIVATE magcald_dbus magcald_core PkgConfig::SYSTEMD CLI11::CLI11 spdlog::spdlog
                                      magcal_warnings magcal_sanitizers)
target_compile_definitions(magcald PRIVATE MAGCALD_VERSION="${PROJECT_VERSION}")
install(TARGETS magcald RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
