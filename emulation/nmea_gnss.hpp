#pragma once
// GNSS fixes of the emulated platform as NMEA 0183 sentences ([platform.gnss], config/emulation.md):
// the true course over ground (plus white noise of course_noise_deg), the true speed, and a position
// integrated from platform.location (north/east metres of Platform::motion on the WGS84 ellipsoid's
// local radii at the start). RMC, GGA and VTG, talker GP, each "$...*hh\r\n" with its checksum.
// Formatting only: magcald-emu-gnss (emulation/gnss/) sends them; lib/ and the daemon never do.
#include <cstdint>
#include <string>

#include "emulation/platform.hpp"

namespace magcal::emu {

struct GnssFix {
    double utc_unix_s = 0;                 // the fix's UTC time, seconds since 1970
    double lat_deg = 0, lon_deg = 0, alt_m = 0;
    double speed_mps = 0;
    double course_deg = 0;                 // [0, 360); not sent below kMinCourseSpeedMps
};
inline constexpr double kMinCourseSpeedMps = 0.05;

// Fix number `index` of the platform at platform time t_s (the noise of course is counter-based on
// (seed, index), so every run gives the same fixes). The platform's config must have a location.
GnssFix gnss_fix(const Platform& platform, double t_s, double utc_unix_s, std::uint64_t index);

// "GPRMC,..." -> "$GPRMC,...*hh\r\n".
std::string nmea_sentence(const std::string& body);
// The RMC, GGA and VTG sentences of one fix, in that order.
std::string nmea_rmc(const GnssFix& f);
std::string nmea_gga(const GnssFix& f);
std::string nmea_vtg(const GnssFix& f);

}  // namespace magcal::emu
