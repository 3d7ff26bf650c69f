# The LD_PRELOAD library that makes /dev/i2c-N answer from the emulated hardware (hardware.md §5.1):
#   LD_PRELOAD=$<TARGET_FILE:magcal_emu_preload> MAGCALD_EMULATION=config/emulation/paper-platform.toml i2cdetect -y 1
# Only the interposed libc entry points are exported; the static lib/ code inside stays hidden so it
# cannot clash with a program that links the same code (the daemon).
add_library(magcal_emu_preload SHARED i2c_dev_preload.cpp smbus_translate.cpp)
set_target_properties(magcal_emu_preload PROPERTIES OUTPUT_NAME magcald-emu-preload
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(magcal_emu_preload PRIVATE magcal_emu magcal_io ${CMAKE_DL_LIBS} magcal_warnings)
target_link_options(magcal_emu_preload PRIVATE -Wl,--exclude-libs,ALL -Wl,-z,defs)
# Not part of a default install: a production system must not carry a library that fakes its sensors.
if(MAGCAL_INSTALL_EMULATION)
  install(TARGETS magcal_emu_preload LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/magcald)
  install(FILES ${PROJECT_SOURCE_DIR}/config/emulation/paper-platform.toml ${PROJECT_SOURCE_DIR}/config/emulation/single.toml
          ${PROJECT_SOURCE_DIR}/config/emulation/i2c-stub.toml
          DESTINATION ${CMAKE_INSTALL_DATADIR}/magcald-emulation)
endif()
