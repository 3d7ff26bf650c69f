magcal_module(magcal_emu DEPS magcal_model magcal_io magcal_geo tomlplusplus::tomlplusplus Threads::Threads)
# The LD_PRELOAD interposer that answers /dev/i2c-N from these models.
add_subdirectory(preload)
