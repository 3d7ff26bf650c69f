# Shipped data: the geomagnetic models (lib/geo finds them at run time, see lib/geo/model_locator.hpp).
# Installed under ${MAGCAL_DATA_INSTALL_DIR}/magnetic; the build tree gets a copy in
# ${PROJECT_BINARY_DIR}/data/magnetic so an uninstalled build finds them too.
set(_magnetic_files
  wmm2025.wmm wmm2025.wmm.cof igrf14.wmm igrf14.wmm.cof
  WMM.COF igrf14coeffs.txt WMM2025_TEST_VALUES.txt README.md NOTICE)

set(_copies)
foreach(_f ${_magnetic_files})
  set(_src ${CMAKE_CURRENT_SOURCE_DIR}/magnetic/${_f})
  set(_dst ${PROJECT_BINARY_DIR}/data/magnetic/${_f})
  add_custom_command(OUTPUT ${_dst} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_src} ${_dst}
                     DEPENDS ${_src} COMMENT "Copying magnetic model file ${_f}" VERBATIM)
  list(APPEND _copies ${_dst})
endforeach()
add_custom_target(magcal_magnetic_data ALL DEPENDS ${_copies})
add_dependencies(magcal_geo magcal_magnetic_data)

install(DIRECTORY magnetic/ DESTINATION ${MAGCAL_DATA_INSTALL_DIR}/magnetic
        FILE_PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
