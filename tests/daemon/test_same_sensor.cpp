// same_reading / same_sensor: one comparison of sensor settings for the acquisition (restart a worker?)
// and the reload (report a changed sensor?); the mounting counts only for the second.
#include <gtest/gtest.h>

#include "config.hpp"

using magcald::SensorConfig;

TEST(SameSensor, MountingCountsForTheReloadNotForTheRead) {
    SensorConfig a;
    a.name = "s00";
    a.device = "/dev/i2c-1";
    SensorConfig b = a;
    EXPECT_TRUE(magcald::same_reading(a, b));
    EXPECT_TRUE(magcald::same_sensor(a, b));
    b.mounting = magcal::Mat3::Identity() * -1.0;   // 180° about every axis pair: another mounting
    EXPECT_TRUE(magcald::same_reading(a, b));
    EXPECT_FALSE(magcald::same_sensor(a, b));
    b = a;
    b.mounting(0, 0) += 1e-14;                        // below isApprox(1e-12): the same mounting
    EXPECT_TRUE(magcald::same_sensor(a, b));
    b = a;
    b.name = "other";                                 // the name is the caller's key, not a setting
    EXPECT_TRUE(magcald::same_sensor(a, b));
}

TEST(SameSensor, EveryReadSettingCounts) {
    SensorConfig a;
    auto differs = [&](auto change) {
        SensorConfig b = a;
        change(b);
        return !magcald::same_reading(a, b) && !magcald::same_sensor(a, b);
    };
    EXPECT_TRUE(differs([](SensorConfig& b) { b.gain = 3; }));
    EXPECT_TRUE(differs([](SensorConfig& b) { b.rate_hz = 20; }));
    EXPECT_TRUE(differs([](SensorConfig& b) { b.mux = magcald::MuxConfig{0x70, 2}; }));
    EXPECT_TRUE(differs([](SensorConfig& b) { b.address = 0x0d; }));
    EXPECT_TRUE(differs([](SensorConfig& b) { b.enabled = false; }));
    EXPECT_TRUE(differs([](SensorConfig& b) { b.always_on = true; }));
    EXPECT_TRUE(differs([](SensorConfig& b) { b.backend = magcald::SensorBackend::iio; }));
    EXPECT_TRUE(differs([](SensorConfig& b) { b.iio_scale = 0.1; }));
    EXPECT_TRUE(differs([](SensorConfig& b) { b.oversampling = 64; }));
}
