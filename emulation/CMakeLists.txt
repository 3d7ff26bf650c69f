# emulation/: emulated chips, switch, platform and simulator for tests and the demo; never linked by
# the daemon. Included as "emulation/NAME.hpp" (hence the project root as include directory).
magcal_module(magcal_emu DEPS magcal_model magcal_io magcal_geo tomlplusplus::tomlplusplus Threads::Threads)
target_include_directories(magcal_emu PUBLIC ${PROJECT_SOURCE_DIR})
# The LD_PRELOAD interposer that answers /dev/i2c-N from these models.
add_subdirectory(preload)
# The epoch of an emulated world from its state file (scripts/demo.sh).
add_subdirectory(clock)
# The chips played into the kernel's i2c-stub (the VM test).
add_subdirectory(feeder)
# The emulated GNSS receiver: NMEA of the platform's course, speed and position (the GNSS tests).
add_subdirectory(gnss)
