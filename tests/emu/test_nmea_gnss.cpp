// [platform.gnss]: keys, and the NMEA sentences of the platform's course, speed and position.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "emulation/emulation_config.hpp"
#include "emulation/nmea_gnss.hpp"
#include "emulation/platform.hpp"

namespace magcal::emu {
namespace {

std::string drive_east(const std::string& gnss) {
    return R"(
[platform]
trajectory = "drive"
attitude_deg = [0, 0, 90]
location = { lat = 51.08, lon = -114.13, alt_m = 1100, date = "2026-12-12" }
field_ned_uT = [16.5, 4.0, 52.9]
)" + gnss + R"(
[[bus]]
number = 1
)";
}

// Known answers: the textbook sentences' checksums (*47, *6A).
TEST(NmeaGnss, Checksums) {
    EXPECT_EQ(nmea_sentence("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
              "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n");
    EXPECT_EQ(nmea_sentence("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"),
              "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A\r\n");
}

// Known answers (computed apart, WGS84 radii at 51.08°, 1100 m): 10 s east at 12 m/s from
// (51.08, −114.13) is 120 m east = lon −114.128287890 = 114°07.69727' W; 12 m/s = 23.33 kn = 43.20 km/h;
// 2026-12-22 07:14:37.25 UTC = 1797923677.25.
TEST(NmeaGnss, SentencesOfADrivingPlatform) {
    auto c = parse_emulation(drive_east("[platform.gnss]\nnmea_log = \"/dev/null\"\ncourse_noise_deg = 0\n"), "g.toml");
    ASSERT_TRUE(c.ok()) << c.error().message;
    ASSERT_TRUE(c->gnss);
    EXPECT_EQ(c->gnss->rate_hz, 5.0);
    const Platform p(c.value());
    const GnssFix f = gnss_fix(p, 10.0, 1797923677.25, 50);
    EXPECT_NEAR(f.lat_deg, 51.08, 1e-12);
    EXPECT_NEAR(f.lon_deg, -114.12828788999391, 1e-10);
    EXPECT_NEAR(f.course_deg, 90.0, 1e-9);
    EXPECT_EQ(nmea_rmc(f), "$GPRMC,071437.25,A,5104.80000,N,11407.69727,W,23.33,90.00,221226,,,A*44\r\n");
    EXPECT_EQ(nmea_gga(f), "$GPGGA,071437.25,5104.80000,N,11407.69727,W,1,10,0.8,1100.0,M,0.0,M,,*70\r\n");
    EXPECT_EQ(nmea_vtg(f), "$GPVTG,90.00,T,,M,23.33,N,43.20,K,A*00\r\n");
}

// Known answers: the default course noise 0.3° is white: over 4000 fixes its mean is within 0.03° of 0
// and its σ within 0.02° of 0.3; the same index gives the same noise.
TEST(NmeaGnss, CourseNoise) {
    auto c = parse_emulation(drive_east("[platform.gnss]\nnmea_udp = \"127.0.0.1:10110\"\n"), "g.toml");
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_EQ(c->gnss->course_noise_deg, 0.3);
    EXPECT_EQ(c->gnss->nmea_udp, "127.0.0.1:10110");
    const Platform p(c.value());
    double sum = 0, sum2 = 0;
    const int n = 4000;
    for (int k = 0; k < n; ++k) {
        const double e = std::remainder(gnss_fix(p, 1.0, 0, k).course_deg - 90.0, 360.0);
        sum += e;
        sum2 += e * e;
    }
    const double mean = sum / n;
    EXPECT_NEAR(mean, 0.0, 0.03);
    EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), 0.3, 0.02);
    EXPECT_EQ(gnss_fix(p, 1.0, 0, 7).course_deg, gnss_fix(p, 1.0, 0, 7).course_deg);
}

// Known answer: a still platform sends speed 0 and no course.
TEST(NmeaGnss, StillPlatformSendsNoCourse) {
    std::string toml = drive_east("[platform.gnss]\nnmea_log = \"/dev/null\"\n");
    toml.replace(toml.find("\"drive\""), 7, "\"still\"");
    auto c = parse_emulation(toml, "g.toml");
    ASSERT_TRUE(c.ok()) << c.error().message;
    const Platform p(c.value());
    const GnssFix f = gnss_fix(p, 3.0, 1797923677.0, 0);
    EXPECT_EQ(nmea_vtg(f).substr(0, 24), "$GPVTG,,T,,M,0.00,N,0.00");
}

TEST(NmeaGnss, BadKeysNameFileLineAndKey) {
    const std::pair<std::string, std::string> cases[] = {
        {drive_east("[platform.gnss]\nnmea_udp = \"localhost\"\n"),
         "g.toml:8: platform.gnss.nmea_udp: expected \"HOST:PORT\" with a port in 1..65535"},
        {drive_east("[platform.gnss]\nnmea_udp = \"h:70000\"\n"),
         "g.toml:8: platform.gnss.nmea_udp: expected \"HOST:PORT\" with a port in 1..65535"},
        {drive_east("[platform.gnss]\nrate_hz = 5\n"), "g.toml:7: platform.gnss: expected nmea_udp = \"HOST:PORT\" and/or nmea_log"},
        {drive_east("[platform.gnss]\nnmea_log = \"/x\"\nrate_hz = 0\n"), "g.toml:9: platform.gnss.rate_hz: expected a rate in (0, 50] Hz"},
        {drive_east("[platform.gnss]\nnmea_log = \"/x\"\ncourse_noise = 1\n"), "g.toml:9: platform.gnss.course_noise: unknown key"},
        {"[platform.gnss]\nnmea_log = \"/x\"\n[[bus]]\nnumber = 1\n", "g.toml:1: platform.gnss: needs platform.location"},
    };
    for (const auto& [toml, message] : cases) {
        const auto r = parse_emulation(toml, "g.toml");
        ASSERT_FALSE(r.ok()) << message;
        EXPECT_EQ(r.error().message.substr(0, message.size()), message) << r.error().message;
    }
}

}  // namespace
}  // namespace magcal::emu
