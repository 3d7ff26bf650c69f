# daemon/dbus: sdbus-c++ glue. The XML in ../../dbus/ is the source of truth: adaptor and proxy headers are
# generated from it at build time with sdbus-c++-xml2cpp.
#   magcald_dbus        adaptor classes (server side) on top of magcald_core's Service
#   magcald_client  generated proxy headers (client side, used by magcalctl)
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${_gen})   # WORKING_DIRECTORY must exist before the command runs
set(_gen_headers)
foreach(_iface Manager1 Sensor1)
  string(TOLOWER ${_iface} _lower)
  set(_xml ${PROJECT_SOURCE_DIR}/dbus/org.magcald.${_iface}.xml)
  # Relative output names keep the generated include guards short.
  add_custom_command(
    OUTPUT ${_gen}/${_lower}-adaptor.h ${_gen}/${_lower}-proxy.h
    COMMAND SDBusCpp::sdbus-c++-xml2cpp ${_xml} --adaptor=${_lower}-adaptor.h --proxy=${_lower}-proxy.h
    WORKING_DIRECTORY ${_gen}
    DEPENDS ${_xml}
    COMMENT "sdbus-c++-xml2cpp org.magcald.${_iface}.xml"
    VERBATIM)
  list(APPEND _gen_headers ${_gen}/${_lower}-adaptor.h ${_gen}/${_lower}-proxy.h)
endforeach()
# The properties that emit PropertiesChanged, read from the same XML (the adaptors' trackers check
# their snapshots against it).
set(_xmls ${PROJECT_SOURCE_DIR}/dbus/org.magcald.Manager1.xml ${PROJECT_SOURCE_DIR}/dbus/org.magcald.Sensor1.xml)
add_custom_command(
  OUTPUT ${_gen}/emitting-properties.h
  COMMAND ${CMAKE_COMMAND} -DOUT=${_gen}/emitting-properties.h "-DXML_FILES=${_xmls}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/emitting_properties.cmake
  DEPENDS ${_xmls} ${CMAKE_CURRENT_SOURCE_DIR}/emitting_properties.cmake
  COMMENT "emitting properties from dbus/*.xml"
  VERBATIM)
list(APPEND _gen_headers ${_gen}/emitting-properties.h)
add_custom_target(magcald_dbus_codegen DEPENDS ${_gen_headers})

add_library(magcald_client INTERFACE)
target_include_directories(magcald_client INTERFACE ${_gen} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(magcald_client INTERFACE SDBusCpp::sdbus-c++)
add_dependencies(magcald_client magcald_dbus_codegen)

file(GLOB _dbus_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(magcald_dbus STATIC ${_dbus_src} ${_gen_headers})
target_include_directories(magcald_dbus PUBLIC ${_gen} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(magcald_dbus PUBLIC magcald_core SDBusCpp::sdbus-c++ spdlog::spdlog magcal_sanitizers
                                   PRIVATE magcal_warnings PkgConfig::SYSTEMD)   # sd-bus: the Samples signal
