# magcald-emu-clock: the emulated world's epoch from its state file, for scripts that compare the
# daemon's timestamps with the truth log (scripts/demo.sh). Test and demo infrastructure, not shipped.
add_executable(magcald-emu-clock main.cpp)
target_link_libraries(magcald-emu-clock PRIVATE magcal_emu magcal_warnings)
