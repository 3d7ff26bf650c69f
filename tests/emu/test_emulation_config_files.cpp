// The shipped emulation files parse and describe what their comments say.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "emulation/emulation_config.hpp"
#include "emulation/platform.hpp"

namespace magcal::emu {
namespace {

std::string read_text(const std::string& relative) {
    std::ifstream in(std::string(MAGCAL_SOURCE_DIR) + "/" + relative);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

EmulationConfig load(const std::string& relative) {
    const auto r = parse_emulation(read_text(relative), relative);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return r.ok() ? *r : EmulationConfig{};
}

// Known answers: twelve HMC5843 on bus 1, six behind mux 0x70 (channels 0–5) with x axes on the
// horizontal circle, six behind 0x71 (channels 0–5) with x axes on the vertical x–z circle; s00 carries
// Table 3 as printed; the others milder symmetric distortions; noise 0.37–0.39 µT; Calgary.
TEST(EmulationConfigFiles, PaperPlatformHasTwelveSensorsOnTwoCircles) {
    const EmulationConfig c = load("config/emulation/paper-platform.toml");
    ASSERT_EQ(c.buses.size(), 1u);
    EXPECT_EQ(c.buses[0].number, 1);
    EXPECT_EQ(c.buses[0].muxes, (std::vector<std::uint8_t>{0x70, 0x71}));
    const auto& s = c.buses[0].sensors;
    ASSERT_EQ(s.size(), 12u);
    for (std::size_t i = 0; i < 12; ++i) {
        EXPECT_EQ(s[i].chip, "hmc5843");
        EXPECT_EQ(*s[i].mux, i < 6 ? 0x70 : 0x71);
        EXPECT_EQ(s[i].channel, static_cast<int>(i % 6));
        EXPECT_EQ(s[i].address, 0x1e);
        EXPECT_GE(s[i].noise_uT, 0.37);
        EXPECT_LE(s[i].noise_uT, 0.39);
        const Vec3 x = s[i].mounting * Vec3::UnitX();
        if (i < 6) {   // azimuth 60°·i in the horizontal plane
            const double az = 60.0 * static_cast<double>(i) * std::numbers::pi / 180.0;
            EXPECT_NEAR((x - Vec3(std::cos(az), std::sin(az), 0)).norm(), 0.0, 1e-9) << s[i].name;
        } else {       // on the vertical x–z circle, 30° + 60°·(i−6)
            EXPECT_NEAR(x.y(), 0.0, 1e-9) << s[i].name;
            EXPECT_NEAR((s[i].mounting * Vec3::UnitY() - Vec3::UnitY()).norm(), 0.0, 1e-9) << s[i].name;
        }
        if (i > 0) {
            EXPECT_NEAR((s[i].A - s[i].A.transpose()).norm(), 0.0, 1e-12) << s[i].name;
            EXPECT_LT((s[i].A - Mat3::Identity()).cwiseAbs().maxCoeff(), 0.035) << s[i].name;
            EXPECT_LT(s[i].b_uT.cwiseAbs().maxCoeff(), 6.01) << s[i].name;
        }
    }
    EXPECT_EQ(s[0].name, "s00");
    EXPECT_DOUBLE_EQ(s[0].A(0, 1), 0.0199);
    EXPECT_DOUBLE_EQ(s[0].A(1, 0), -0.0199);
    EXPECT_EQ(s[0].b_uT, Vec3(4.29, 44.15, -27.86));
    ASSERT_TRUE(c.location);
    EXPECT_DOUBLE_EQ(c.location->lat_deg, 51.08);
    EXPECT_DOUBLE_EQ(c.location->lon_deg, -114.13);
    EXPECT_EQ(c.location->date, "2026-12-12");
    // The fallback field matches WMM2025 there: F = 55.12 µT, inclination 72.82°, declination 13.30°.
    EXPECT_NEAR(c.field_ned_uT.norm(), 55.12, 0.02);
    EXPECT_NEAR(std::atan2(c.field_ned_uT.z(), c.field_ned_uT.head<2>().norm()) * 180 / std::numbers::pi, 72.82, 0.05);
    EXPECT_NEAR(std::atan2(c.field_ned_uT.y(), c.field_ned_uT.x()) * 180 / std::numbers::pi, 13.30, 0.05);
    ASSERT_EQ(c.phases.size(), 1u);
    EXPECT_EQ(c.phases[0].kind, Phase::Kind::sweep);
}

// Known answer: single.toml is an ideal still level sensor directly on bus 1: it reads field_ned
// (16.4, 4.1, 52.9) µT exactly, at every time and sample.
TEST(EmulationConfigFiles, SingleIsAnIdealStillSensor) {
    const Platform p(load("config/emulation/single.toml"));
    ASSERT_EQ(p.sensor_count(), 1u);
    EXPECT_EQ(p.find_sensor(1, std::nullopt, 0, 0x1e), std::optional<std::size_t>(0));
    EXPECT_NEAR((p.raw_field_uT(0, 12.5, 99) - Vec3(16.4, 4.1, 52.9)).norm(), 0.0, 1e-12);
}

// Known answer: on the paper platform all sensors see the same field magnitude (55.12 µT) and the
// platform-frame field agrees between sensors: mounting·h_i is the same vector for every i.
TEST(EmulationConfigFiles, PaperPlatformSensorsAgreeInPlatformFrame) {
    const Platform p(load("config/emulation/paper-platform.toml"));
    ASSERT_EQ(p.sensor_count(), 12u);
    for (double t : {0.0, 7.5, 61.0}) {
        const Vec3 platform = p.true_field_platform_uT(t);
        for (std::size_t i = 0; i < p.sensor_count(); ++i) {
            const Vec3 h = p.true_field_sensor_uT(i, t);
            EXPECT_NEAR(h.norm(), 55.12, 0.02);
            EXPECT_NEAR((p.sensor(i).mounting * h - platform).norm(), 0.0, 1e-9);
        }
    }
}

// Known answers for the VM's file (magcald-stub-feeder): an HMC5883L behind mux 0x70 ch 0 at 0x1e, a
// QMC5883L at 0x0d and an HMC5843 at 0x1f (the addresses of `modprobe i2c-stub chip_addr=...` in
// tests/vm/guest.sh), each with hard iron; a 120-s sweep then a 60-s level turn, repeating every 180 s.
TEST(EmulationConfigFiles, I2cStubFileHasTheVmsThreeChips) {
    const EmulationConfig c = load("config/emulation/i2c-stub.toml");
    ASSERT_EQ(c.buses.size(), 1u);
    EXPECT_EQ(c.buses[0].muxes, (std::vector<std::uint8_t>{0x70}));
    const auto& s = c.buses[0].sensors;
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s[0].chip, "hmc5883l");
    EXPECT_EQ(s[0].address, 0x1e);
    EXPECT_EQ(*s[0].mux, 0x70);
    EXPECT_EQ(s[1].chip, "qmc5883l");
    EXPECT_EQ(s[1].address, 0x0d);
    EXPECT_FALSE(s[1].mux.has_value());
    EXPECT_EQ(s[2].chip, "hmc5843");
    EXPECT_EQ(s[2].address, 0x1f);
    for (const auto& e : s) {
        EXPECT_GT(e.b_uT.norm(), 5.0) << e.name;
        EXPECT_NEAR(e.noise_uT, 0.3, 1e-12) << e.name;
    }
    ASSERT_EQ(c.phases.size(), 2u);
    EXPECT_EQ(c.phases[0].kind, Phase::Kind::sweep);
    EXPECT_EQ(c.phases[0].seconds, 120.0);
    EXPECT_EQ(c.phases[1].kind, Phase::Kind::yaw);
    EXPECT_EQ(c.phases[1].seconds * c.phases[1].rate_dps, 360.0);   // one whole turn: back where the sweep starts
}

}  // namespace
}  // namespace magcal::emu
