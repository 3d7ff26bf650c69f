# Integration tests run the real binaries. Each tests/integration/*.cmake registers its own tests
# (ctl_*.cmake: magcalctl; daemon_*.cmake: magcald; ...), so adding a group touches no shared file.
file(GLOB _integration_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(_part ${_integration_parts})
  include(${_part})
endforeach()
