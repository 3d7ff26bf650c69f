// Temperature compensation of the bias (lib/model/temperature_compensation.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "model/temperature_compensation.hpp"

using namespace magcal;

namespace {
const Mat3 kTcA = (Mat3() << 1.05, 0.02, -0.01, 0.02, 0.97, 0.03, -0.01, 0.03, 1.02).finished();
const Vec3 kTcB25{12.0, -30.0, 8.0};               // b at 25 °C
const Vec3 kTempco{0.1, 0.1, 0.1};               // µT/°C, |c|·5 °C = 0.87 µT
Vec3 true_bias(double t) { return kTcB25 + kTempco * (t - 25.0); }
}  // namespace

TEST(TemperatureCompensation, TenthMicroteslaPerDegreeFromCalibrationsAt15And40) {
    // Two calibrations, at 15 and 40 °C, each with a bias error of σ = 0.05 µT per axis (a good sweep's). Known
    // answers: c within 3σ_c of 0.1 µT/°C (σ_c = 0.05/√(2·12.5²) = 0.00283); the field at 10 °C, corrected with
    // b(10 °C), within 0.4 µT of the truth; with the 15 °C calibration alone 0.87 µT off, with the 40 °C one
    // 5.2 µT off; the same through calibration_at_temperature anchored at the newest (40 °C) calibration.
    std::mt19937 rng(11);
    std::normal_distribution<double> g(0.0, 0.05);
    std::vector<TemperaturePoint> pts;
    for (const double t : {15.0, 40.0}) pts.push_back({t, true_bias(t) + Vec3(g(rng), g(rng), g(rng)), 0.05});
    const TemperatureFit fit = fit_temperature_coefficients(pts);
    ASSERT_TRUE(fit.determined) << fit.message;
    EXPECT_NEAR(fit.t0_c, 27.5, 1e-12);
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(fit.coefficient_sigma(a), 0.05 / std::sqrt(2 * 12.5 * 12.5), 1e-12);
        EXPECT_NEAR(fit.coefficient_uT_per_c(a), 0.1, 3 * fit.coefficient_sigma(a));
    }
    Calibration c15, c40;
    c15.correction = c40.correction = kTcA.inverse();
    c15.bias_uT = pts[0].bias_uT;
    c40.bias_uT = pts[1].bias_uT;
    const Vec3 h(16.5, 4.0, 52.9);
    const Vec3 raw = kTcA * h + true_bias(10.0);
    Calibration at10 = c40;
    at10.bias_uT = fit.bias_at(10.0);
    EXPECT_LT((at10.apply(raw) - h).norm(), 0.4);
    EXPECT_NEAR((c15.apply(raw) - h).norm(), 0.1 * 5 * std::sqrt(3.0), 0.2);
    EXPECT_NEAR((c40.apply(raw) - h).norm(), 0.1 * 30 * std::sqrt(3.0), 0.3);
    EXPECT_LT((calibration_at_temperature(c40, 40.0, fit.coefficient_uT_per_c, 10.0).apply(raw) - h).norm(), 0.4);
}

TEST(TemperatureCompensation, ThreePointsGiveAnUncertaintyFromTheScatter) {
    // Known answer: exact points on b = b25 + c(T − 25) at 0, 20, 45 °C: c exactly (1e-12), T₀ = 21.67 °C,
    // b(T₀) on the line, σ_c = 0 (no scatter); with one point off by 0.3 µT on x, σ_c,x > 0 and y, z stay 0.
    std::vector<TemperaturePoint> pts;
    for (const double t : {0.0, 20.0, 45.0}) pts.push_back({t, true_bias(t), 0.0});
    TemperatureFit fit = fit_temperature_coefficients(pts);
    ASSERT_TRUE(fit.determined);
    EXPECT_LT((fit.coefficient_uT_per_c - kTempco).norm(), 1e-12);
    EXPECT_NEAR(fit.t0_c, 65.0 / 3.0, 1e-12);
    EXPECT_LT((fit.bias_t0_uT - true_bias(fit.t0_c)).norm(), 1e-12);
    EXPECT_LT(fit.coefficient_sigma.norm(), 1e-9);
    pts[1].bias_uT.x() += 0.3;
    fit = fit_temperature_coefficients(pts);
    EXPECT_GT(fit.coefficient_sigma.x(), 1e-3);
    EXPECT_LT(fit.coefficient_sigma.y(), 1e-9);
}

TEST(TemperatureCompensation, RefusesLessThanTenDegreesOrOnePoint) {
    // Known answers: 9.9 °C apart → undetermined (the message says 10 degC); one calibration → undetermined;
    // a NaN temperature (chip without a thermometer) is not a point; calibration_at_temperature with NaN
    // leaves the bias alone.
    std::vector<TemperaturePoint> pts{{20.0, true_bias(20.0), 0.05}, {29.9, true_bias(29.9), 0.05}};
    TemperatureFit fit = fit_temperature_coefficients(pts);
    EXPECT_FALSE(fit.determined);
    EXPECT_NE(fit.message.find("10 degC"), std::string::npos) << fit.message;
    pts[1] = {std::nan(""), true_bias(40.0), 0.05};
    EXPECT_FALSE(fit_temperature_coefficients(pts).determined);
    EXPECT_EQ(fit_temperature_coefficients(pts).points, 1);
    Calibration c;
    c.bias_uT = kTcB25;
    EXPECT_EQ(calibration_at_temperature(c, 25.0, kTempco, std::nan("")).bias_uT, kTcB25);
    EXPECT_LT((calibration_at_temperature(c, 25.0, kTempco, 35.0).bias_uT - true_bias(35.0)).norm(), 1e-12);
}
