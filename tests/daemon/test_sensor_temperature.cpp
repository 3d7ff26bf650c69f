// The temperature side of a sensor in the daemon (daemon/core/sensor_temperature.hpp) and the provenance
// key that stores it. Known answers:
//   - smoothing: a constant 21.5 °C reads 21.5 exactly; a step 15 → 40 °C at 50 Hz reads
//     40 − 25·e^(−t/2 s) (within 0.01 °C) after 2 s and 10 s; NaN readings leave it as it was (NaN at first)
//   - the sweep's mean of 15, 16, NaN, 17 °C is 16 °C; a new sweep forgets it
//   - calibrations at 15 °C (b = (1, −2, 3)) and 40 °C (b + 25·(0.1, −0.05, 0.2)) give c = (0.1, −0.05, 0.2)
//     µT/°C; a record of another chip position (at 0 °C) and an import (no temperature) are left out;
//     b(10 °C) with the 40 °C calibration in force = b40 + c·(−30) = (0.5, −1.75, 2.0) µT; with an import in
//     force (no temperature) or none, NaN×3
//   - 15 and 24 °C (9 °C apart) determine nothing: NaN×3 (and b(T) is the calibration's own bias)
//   - learned in use at 10 °C with that model in force (40 °C calibration, b = (1, 2, 3), c = 0.1 per axis) and
//     a drift of (0.5, 0, 0): bias b + c·(10 − 40) + drift = (−1.5, −1, 0) µT, made at 10 °C, origin learned;
//     without a thermometer (NaN) b + drift = (1.5, 2, 3) µT at NaN
//   - the store writes temperature_c, reads it back bit-exact, reads a file without it as NaN, and refuses
//     300 °C as corrupt naming the key
#include <gtest/gtest.h>

#include <cmath>

#include "core/calibration_controller.hpp"
#include "core/sensor_temperature.hpp"
#include "core/store.hpp"

using namespace magcald;
using magcal::Vec3;

namespace {

const SensorIdentity kId{"t00", "/dev/i2c-1", "hmc5983", 0x70, 0, 0x1e, 1};

CalibrationRecord record_at(double t_c, const Vec3& bias, const SensorIdentity& id = kId) {
    CalibrationRecord r;
    r.calibration.bias_uT = bias;
    r.calibration.field_norm_uT = 56.3;
    r.calibration.sigma_uT = 0.1;
    r.provenance.time_utc = "2026-12-22T10:00:00Z";
    r.provenance.sensor = id;
    r.provenance.temperature_c = t_c;
    return r;
}

}  // namespace

TEST(SensorTemperature, SmoothsAStepWithATwoSecondTimeConstant) {
    SensorTemperature t;
    EXPECT_TRUE(std::isnan(t.now_c()));
    t.add(std::nan(""), 1'000'000'000);
    EXPECT_TRUE(std::isnan(t.now_c()));
    std::int64_t ns = 1'000'000'000;
    for (int k = 0; k < 100; ++k) t.add(21.5, ns += 20'000'000);
    EXPECT_EQ(t.now_c(), 21.5);
    SensorTemperature s;
    ns = 1'000'000'000;
    s.add(15.0, ns);
    for (int k = 1; k <= 100; ++k) s.add(40.0, ns += 20'000'000);   // 2 s
    EXPECT_NEAR(s.now_c(), 40.0 - 25.0 * std::exp(-1.0), 0.01);
    s.add(std::nan(""), ns + 10'000'000);   // no reading: unchanged
    EXPECT_NEAR(s.now_c(), 40.0 - 25.0 * std::exp(-1.0), 0.01);
    for (int k = 1; k <= 400; ++k) s.add(40.0, ns += 20'000'000);   // 10 s in all
    EXPECT_NEAR(s.now_c(), 40.0 - 25.0 * std::exp(-5.0), 0.01);
}

TEST(SensorTemperature, SweepMeanSkipsNaNAndRestartsWithTheNextSweep) {
    SensorTemperature t;
    EXPECT_TRUE(std::isnan(t.sweep_mean_c()));
    for (double c : {15.0, 16.0, std::nan(""), 17.0}) t.add_sweep(c);
    EXPECT_DOUBLE_EQ(t.sweep_mean_c(), 16.0);
    t.start_sweep();
    EXPECT_TRUE(std::isnan(t.sweep_mean_c()));
}

TEST(SensorTemperature, FitsTheCoefficientsFromTwoCalibrations25DegreesApart) {
    const Vec3 b15(1, -2, 3), c(0.1, -0.05, 0.2);
    const Vec3 b40 = b15 + 25.0 * c;
    SensorFile f;
    f.sensor = "t00";
    f.current = record_at(40, b40);
    SensorIdentity elsewhere = kId;
    elsewhere.mux_channel = 1;
    CalibrationRecord imported = record_at(std::nan(""), Vec3(9, 9, 9));
    imported.provenance.origin = "import";
    f.history = {imported, record_at(15, b15), record_at(0, Vec3(50, 50, 50), elsewhere)};
    EXPECT_EQ(temperature_points(f, kId).size(), 2u);
    SensorTemperature t;
    t.refit(f, kId);
    ASSERT_TRUE(t.fit().determined) << t.fit().message;
    EXPECT_TRUE(t.coefficients().isApprox(c, 1e-12)) << t.coefficients().transpose();
    const Vec3 at10 = temperature_bias(*f.current, t.coefficients(), 10.0);
    EXPECT_TRUE(at10.isApprox(Vec3(0.5, -1.75, 2.0), 1e-12)) << at10.transpose();
    // An import in force (no temperature) cannot be moved: nothing is shown as applied.
    SensorFile with_import = f;
    with_import.current = imported;
    with_import.history = {record_at(40, b40), record_at(15, b15)};
    t.refit(with_import, kId);
    EXPECT_TRUE(t.coefficients().array().isNaN().all());
    // No calibration in force: nothing is applied.
    f.current.reset();
    t.refit(f, kId);
    EXPECT_FALSE(t.coefficients().allFinite());
}

TEST(SensorTemperature, NineDegreesApartDetermineNothing) {
    SensorFile f;
    f.current = record_at(24, Vec3(2, 2, 2));
    f.history = {record_at(15, Vec3(1, 1, 1))};
    SensorTemperature t;
    t.refit(f, kId);
    EXPECT_FALSE(t.fit().determined);
    EXPECT_TRUE(t.coefficients().array().isNaN().all());
    EXPECT_EQ(temperature_bias(*f.current, t.coefficients(), 10.0), Vec3(2, 2, 2));
    // A known c with an unknown temperature (a chip without a thermometer) leaves the bias too.
    EXPECT_EQ(temperature_bias(*f.current, Vec3(0.1, 0.1, 0.1), std::nan("")), Vec3(2, 2, 2));
}

TEST(SensorTemperature, LearnedInUseIsOnTopOfTheBiasAtTheTemperatureNow) {
    const CalibrationRecord in_force = record_at(40, Vec3(1, 2, 3));
    magcal::LearnedHardIron l;
    l.drift_uT = Vec3(0.5, 0, 0);
    const CalibrationRecord rec = learned_record_at(in_force, Vec3(0.1, 0.1, 0.1), 10.0, l);
    EXPECT_TRUE(rec.calibration.bias_uT.isApprox(Vec3(-1.5, -1, 0), 1e-12)) << rec.calibration.bias_uT.transpose();
    EXPECT_EQ(rec.provenance.temperature_c, 10.0);
    EXPECT_EQ(rec.provenance.origin, "learned");
    const CalibrationRecord cold = learned_record_at(in_force, Vec3(0.1, 0.1, 0.1), std::nan(""), l);
    EXPECT_EQ(cold.calibration.bias_uT, Vec3(1.5, 2, 3));
    EXPECT_TRUE(std::isnan(cold.provenance.temperature_c));
}

TEST(SensorTemperature, StoreKeepsTheTemperatureAndReadsOldFiles) {
    SensorFile f;
    f.sensor = "t00";
    f.current = record_at(38.0078125, Vec3(1, 2, 3));
    f.history = {record_at(std::nan(""), Vec3(1, 2, 3))};
    const std::string text = serialize_calibration_file(f);
    auto back = parse_calibration_file(text);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->current->provenance.temperature_c, 38.0078125);
    EXPECT_TRUE(std::isnan(back->history[0].provenance.temperature_c));   // written without the key
    const std::size_t key = text.find("\"temperature_c\"");
    ASSERT_NE(key, std::string::npos);
    EXPECT_EQ(text.find("\"temperature_c\"", key + 1), std::string::npos);   // once: NaN is not written
    std::string hot = text;
    hot.replace(hot.find("38.0078125"), 10, "300");
    auto bad = parse_calibration_file(hot);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("temperature_c"), std::string::npos) << bad.error().message;
}
