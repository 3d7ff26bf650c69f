# lib/: the heart of magcald. No D-Bus, no systemd, no files it was not handed.
# Layering (each arrow one way): common <- model <- fit, geo <- heading; common <- io;
# report uses model + fit; nav (NMEA 0183 / Signal K formatting) uses only common (angles). io never includes fit; fit never includes io.
# The emulated hardware is not here: it is test and demo infrastructure (../emulation/, on top of io, model, geo).
add_subdirectory(common)
add_subdirectory(model)
add_subdirectory(fit)
add_subdirectory(geo)
add_subdirectory(heading)
add_subdirectory(io)
add_subdirectory(report)
add_subdirectory(nav)
