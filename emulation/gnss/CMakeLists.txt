# magcald-emu-gnss: the emulated platform's GNSS receiver, NMEA over UDP and/or into a log file
# ([platform.gnss], config/emulation.md). A sidecar, not part of the preload: the preload lives inside
# magcald, which must not open sockets it was not configured for. Shipped in magcald-emulation.
add_executable(magcald-emu-gnss main.cpp)
target_link_libraries(magcald-emu-gnss PRIVATE magcal_emu CLI11::CLI11 magcal_warnings)
if(MAGCAL_INSTALL_EMULATION)
  install(TARGETS magcald-emu-gnss RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/magcald-emulation)
endif()
