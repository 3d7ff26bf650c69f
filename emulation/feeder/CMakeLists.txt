# magcald-stub-feeder: the emulated chips played into the kernel's i2c-stub (emulation/stub_feeder.hpp),
# for the VM test (scripts/test-vm.sh). Shipped in magcald-emulation, never in magcald.
add_executable(magcald-stub-feeder main.cpp linux_stub.cpp)
target_link_libraries(magcald-stub-feeder PRIVATE magcal_emu magcal_io I2C::i2c CLI11::CLI11 magcal_warnings)
if(MAGCAL_INSTALL_EMULATION)
  install(TARGETS magcald-stub-feeder RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/magcald-emulation)
endif()
