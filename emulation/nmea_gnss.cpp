#include "emulation/nmea_gnss.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <numbers>

#include "emulation/simulator.hpp"

namespace magcal::emu {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kKnotsPerMps = 3600.0 / 1852.0;
constexpr std::uint64_t kCourseNoiseStream = 0x636f75727365;   // "course"

// ddmm.mmmmm,N / dddmm.mmmmm,E
std::string nmea_angle(double deg, bool latitude) {
    const char hemi = latitude ? (deg < 0 ? 'S' : 'N') : (deg < 0 ? 'W' : 'E');
    const double a = std::abs(deg);
    int whole = static_cast<int>(a);
    double minutes = (a - whole) * 60.0;
    if (minutes >= 59.999995) {   // would print as 60.00000
        ++whole;
        minutes = 0.0;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, latitude ? "%02d%08.5f,%c" : "%03d%08.5f,%c", whole, minutes, hemi);
    return buf;
}

struct Utc {
    char hms[48];    // hhmmss.ss (room for any int, so no truncation warning)
    char dmy[48];    // ddmmyy
};
Utc utc_of(double unix_s) {
    Utc u{};
    const double whole = std::floor(unix_s);
    const std::time_t t = static_cast<std::time_t>(whole);
    std::tm tm{};
    gmtime_r(&t, &tm);
    const int centis = std::min(99, static_cast<int>(std::lround((unix_s - whole) * 100.0)));
    std::snprintf(u.hms, sizeof u.hms, "%02d%02d%02d.%02d", tm.tm_hour, tm.tm_min, tm.tm_sec, centis);
    std::snprintf(u.dmy, sizeof u.dmy, "%02d%02d%02d", tm.tm_mday, tm.tm_mon + 1, tm.tm_year % 100);
    return u;
}

std::string course_text(const GnssFix& f) {
    if (f.speed_mps < kMinCourseSpeedMps) return "";
    char buf[16];
    std::snprintf(buf, sizeof buf, "%.2f", f.course_deg);
    return buf;
}

}  // namespace

GnssFix gnss_fix(const Platform& platform, double t_s, double utc_unix_s, std::uint64_t index) {
    const EmulationConfig& c = platform.config();
    const EmulationLocation loc = c.location.value_or(EmulationLocation{});
    const Motion m = platform.motion(t_s);
    // WGS84 meridian (M) and prime-vertical (N) radii at the start latitude: a local tangent plane,
    // good to centimetres over the tens of kilometres a test drives.
    constexpr double a = 6378137.0, e2 = 6.69437999014e-3;
    const double s = std::sin(loc.lat_deg * kDeg);
    const double w = 1.0 - e2 * s * s;
    const double radius_m = a * (1.0 - e2) / (w * std::sqrt(w)) + loc.alt_m;
    const double radius_n = a / std::sqrt(w) + loc.alt_m;
    GnssFix f;
    f.utc_unix_s = utc_unix_s;
    f.lat_deg = loc.lat_deg + m.north_m / radius_m / kDeg;
    f.lon_deg = std::remainder(loc.lon_deg + m.east_m / (radius_n * std::cos(loc.lat_deg * kDeg)) / kDeg, 360.0);
    f.alt_m = loc.alt_m;
    f.speed_mps = m.speed_mps;
    const double sigma = c.gnss ? c.gnss->course_noise_deg : 0.0;
    double course = m.course_deg + (sigma > 0 ? sigma * normal_from_key(c.seed, kCourseNoiseStream, index) : 0.0);
    course = std::fmod(course, 360.0);
    f.course_deg = course < 0 ? course + 360.0 : course;
    return f;
}

std::string nmea_sentence(const std::string& body) {
    unsigned sum = 0;
    for (unsigned char ch : body) sum ^= ch;
    char tail[8];
    std::snprintf(tail, sizeof tail, "*%02X\r\n", sum & 0xff);
    return "$" + body + tail;
}

std::string nmea_rmc(const GnssFix& f) {
    const Utc u = utc_of(f.utc_unix_s);
    char speed[16];
    std::snprintf(speed, sizeof speed, "%.2f", f.speed_mps * kKnotsPerMps);
    return nmea_sentence(std::string("GPRMC,") + u.hms + ",A," + nmea_angle(f.lat_deg, true) + "," +
                         nmea_angle(f.lon_deg, false) + "," + speed + "," + course_text(f) + "," + u.dmy + ",,,A");
}

std::string nmea_gga(const GnssFix& f) {
    const Utc u = utc_of(f.utc_unix_s);
    char alt[24];
    std::snprintf(alt, sizeof alt, "%.1f", f.alt_m);
    // Fix quality 1 (GPS), 10 satellites, HDOP 0.8; the altitude given is above the ellipsoid, so the
    // geoid separation is sent as 0.
    return nmea_sentence(std::string("GPGGA,") + u.hms + "," + nmea_angle(f.lat_deg, true) + "," +
                         nmea_angle(f.lon_deg, false) + ",1,10,0.8," + alt + ",M,0.0,M,,");
}

std::string nmea_vtg(const GnssFix& f) {
    char speeds[48];
    std::snprintf(speeds, sizeof speeds, "%.2f,N,%.2f,K", f.speed_mps * kKnotsPerMps, f.speed_mps * 3.6);
    return nmea_sentence("GPVTG," + course_text(f) + ",T,,M," + speeds + ",A");
}

}  // namespace magcal::emu
