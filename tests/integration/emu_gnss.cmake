# [platform.gnss] through a real gpsd (Debian's gpsd and gpspipe): the emulated GNSS receiver's NMEA
# over UDP on loopback, read back as gpsd TPV reports (emu_gnss_test.sh). scripts/install-deps.sh
# installs them; missing, the configure step fails (as for the other programs the tests drive).
find_program(GPSD_EXECUTABLE gpsd PATHS /usr/sbin /sbin REQUIRED)
find_program(GPSPIPE_EXECUTABLE gpspipe REQUIRED)
add_test(NAME emu_gnss.gpsd_reads_course_and_speed
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/emu_gnss_test.sh $<TARGET_FILE:magcald-emu-gnss> ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(emu_gnss.gpsd_reads_course_and_speed PROPERTIES TIMEOUT 60 LABELS "integration;emu")
