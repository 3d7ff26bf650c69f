// The emulated platform: true field per sensor, raw = A·h + b + ε, deterministic noise, sensor lookup.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "emulation/platform.hpp"

namespace magcal::emu {
namespace {

EmulationConfig one_bus(std::vector<EmulatedSensor> sensors, std::vector<Phase> phases = {}) {
    EmulationConfig c;
    c.phases = std::move(phases);
    c.field_ned_uT = Vec3(15.85, 3.75, 52.66);
    EmulatedBus bus;
    bus.number = 1;
    bus.muxes = {0x70, 0x71};
    bus.sensors = std::move(sensors);
    c.buses.push_back(bus);
    return c;
}

EmulatedSensor at(std::optional<std::uint8_t> mux, int channel, const char* name) {
    EmulatedSensor s;
    s.name = name;
    s.mux = mux;
    s.channel = channel;
    return s;
}

// Known answer: A = I, b = 0, σ = 0, mounting = I, still level (x north): the sensor sees field_ned.
TEST(PlatformModel, IdealLevelSensorSeesNedField) {
    const Platform p(one_bus({at(std::nullopt, 0, "s")}, {Phase{Phase::Kind::still, 0, 0, Vec3::Zero()}}));
    ASSERT_EQ(p.sensor_count(), 1u);
    for (double t : {0.0, 1.5, 1000.0}) {
        EXPECT_NEAR((p.true_field_sensor_uT(0, t) - p.field_ned_uT()).norm(), 0.0, 1e-12);
        EXPECT_NEAR((p.raw_field_uT(0, t, 17) - p.field_ned_uT()).norm(), 0.0, 1e-12);
    }
}

// Known answers: a sensor mounted turned 90° about z (its x along platform y) sees (E, −N, D); with
// the platform yawed to 90° (nose east) a plain sensor sees (E, −N, D) as well.
TEST(PlatformModel, MountingAndAttitudeTurnTheField) {
    EmulatedSensor turned = at(0x70, 1, "turned");
    turned.mounting = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();
    const Platform level(one_bus({at(0x70, 0, "plain"), turned}, {Phase{Phase::Kind::still, 0, 0, Vec3::Zero()}}));
    const Vec3 expected(3.75, -15.85, 52.66);
    EXPECT_NEAR((level.true_field_sensor_uT(1, 3.0) - expected).norm(), 0.0, 1e-12);
    const Platform east(one_bus({at(0x70, 0, "plain")}, {Phase{Phase::Kind::still, 0, 0, Vec3(0, 0, 90)}}));
    EXPECT_NEAR((east.true_field_sensor_uT(0, 3.0) - expected).norm(), 0.0, 1e-12);
    EXPECT_NEAR((east.true_field_platform_uT(3.0) - expected).norm(), 0.0, 1e-12);
}

// Known answer: raw = A·h + b + ε exactly, with ε = noise_uT(i, k); the noise has σ = 0.39 µT per axis
// (20 000 indices: within 3%), zero mean, and differs between sensors.
TEST(PlatformModel, RawIsDistortedTruthPlusNoise) {
    EmulatedSensor s = at(0x70, 0, "screw");
    s.A << 1.0321, 0.0199, -0.0241, -0.0199, 1.0114, -0.0083, -0.0241, -0.0083, 1.0035;
    s.b_uT = Vec3(4.29, 44.15, -27.86);
    s.noise_uT = 0.39;
    EmulatedSensor other = s;
    other.channel = 1;
    const Platform p(one_bus({s, other}, {Phase{Phase::Kind::sweep, 0, 60, Vec3::Zero()}}));
    const double t = 12.34;
    const Vec3 h = p.true_field_sensor_uT(0, t);
    EXPECT_NEAR((p.raw_field_uT(0, t, 5) - (s.A * h + s.b_uT + p.noise_uT(0, 5))).norm(), 0.0, 1e-12);
    Vec3 sum = Vec3::Zero(), sq = Vec3::Zero();
    const int n = 20000;
    for (int k = 0; k < n; ++k) {
        const Vec3 e = p.noise_uT(0, static_cast<std::uint64_t>(k));
        sum += e;
        sq += e.cwiseProduct(e);
    }
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(std::sqrt(sq[a] / n), 0.39, 0.012);
        EXPECT_NEAR(sum[a] / n, 0.0, 0.015);
    }
    EXPECT_NE(p.noise_uT(0, 5), p.noise_uT(1, 5));
    EXPECT_NE(p.noise_uT(0, 5), p.noise_uT(0, 6));
}

// Known answer: two platforms from the same file (as two processes would build) give bit-identical
// values for the same (t, sample index), also when queried from several threads at once.
TEST(PlatformModel, SameConfigSameValuesEverywhere) {
    EmulatedSensor s = at(0x71, 3, "s");
    s.noise_uT = 0.38;
    const auto config = one_bus({s}, {Phase{Phase::Kind::sweep, 0, 60, Vec3::Zero()}});
    const Platform a(config), b(config);
    std::vector<Vec3> from_threads(4);
    std::vector<std::thread> threads;
    for (int k = 0; k < 4; ++k)
        threads.emplace_back([&, k] { from_threads[k] = a.raw_field_uT(0, 77.7, 1234); });
    for (auto& th : threads) th.join();
    for (const Vec3& v : from_threads) EXPECT_EQ(v, b.raw_field_uT(0, 77.7, 1234));
    EXPECT_EQ(a.attitude(3600.25).coeffs(), b.attitude(3600.25).coeffs());
}

// Known answers: lookup by (bus, mux, channel, address); a chip directly on the bus ignores the
// channel; wrong bus, mux, channel or address finds nothing.
TEST(PlatformModel, FindSensorByAddressPath) {
    EmulationConfig c = one_bus({at(0x70, 0, "a"), at(0x70, 5, "b"), at(0x71, 0, "c")});
    EmulatedBus direct;
    direct.number = 3;
    direct.sensors = {at(std::nullopt, 0, "d")};
    c.buses.push_back(direct);
    const Platform p(c);
    EXPECT_EQ(p.find_sensor(1, 0x70, 5, 0x1e), std::optional<std::size_t>(1));
    EXPECT_EQ(p.find_sensor(1, 0x71, 0), std::optional<std::size_t>(2));
    EXPECT_EQ(p.find_sensor(3, std::nullopt, 7), std::optional<std::size_t>(3));
    EXPECT_EQ(p.sensor_bus(3), 3);
    EXPECT_EQ(p.sensor(3).name, "d");
    EXPECT_FALSE(p.find_sensor(2, 0x70, 0));
    EXPECT_FALSE(p.find_sensor(1, 0x70, 1));
    EXPECT_FALSE(p.find_sensor(1, 0x72, 0));
    EXPECT_FALSE(p.find_sensor(1, 0x70, 0, 0x1f));
    EXPECT_FALSE(p.find_sensor(1, std::nullopt, 0));
}

}  // namespace
}  // namespace magcal::emu
