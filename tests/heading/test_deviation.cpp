// Known answers for the deviation card: Smith's A–E recovered from a synthetic deviation curve to 0.05°,
// the 15° table of a known curve, and the deviation a known hard iron causes on a level compass.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "heading/deviation.hpp"

namespace magcal {
namespace {

TEST(Deviation, SmithCoefficientsRecoveredToFiveHundredths) {
    // δ(ψ) = 1.2 + 3.5 sinψ − 2.0 cosψ + 0.8 sin2ψ − 0.4 cos2ψ plus 0.2° noise, every 1°, two turns.
    // Known answer: each coefficient within 0.05°.
    const SmithCoefficients truth{{1.2, 3.5, -2.0, 0.8, -0.4}};
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g(0.0, 0.2);
    std::vector<double> psi, dev;
    for (int d = 0; d < 720; ++d) {
        psi.push_back(d % 360);
        dev.push_back(truth.evaluate(d) + g(rng));
    }
    const auto c = fit_smith(psi, dev);
    ASSERT_TRUE(c.valid());
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(c.abcde[size_t(i)], truth.abcde[size_t(i)], 0.05) << "ABCDE"[i];
}

TEST(Deviation, TableEvery15DegreesBeforeAndAfter) {
    // Compass reads ψ + δ(ψ) before, ψ + 0.1° after. Known answers: bins at 0, 15, …, 345; bin 90° holds
    // δ(90°) within 0.02°; after-table 0.1° everywhere; Smith A after = 0.1; max before = max |δ| within
    // 0.1° (bin means over ±7.5° shave the peak by ~1%).
    const SmithCoefficients truth{{0.0, 5.0, 2.0, 0.0, 0.0}};
    DeviationAccumulator acc;
    for (double d = 0; d < 360; d += 0.25) acc.add(d, d + truth.evaluate(d), d + 0.1);
    const auto t = acc.table();
    EXPECT_DOUBLE_EQ(t.heading_deg[6], 90.0);
    EXPECT_NEAR(t.before_deg[6], truth.evaluate(90), 0.02);
    for (double v : t.after_deg) EXPECT_NEAR(v, 0.1, 1e-9);
    EXPECT_NEAR(t.after_coefficients.abcde[0], 0.1, 1e-9);
    EXPECT_NEAR(t.before_coefficients.abcde[1], 5.0, 1e-6);
    EXPECT_NEAR(t.max_before_deg, std::hypot(5.0, 2.0), 0.1);
}

TEST(Deviation, PredictedDeviationOfAHardIron) {
    // A fore-aft hard iron b_x = 2 µT on H = 20 µT: the raw compass deviates by asin(b/H)·sinψ-like,
    // so Smith B ≈ −(b/H) rad = −5.7° (heading atan2(−y, x) with x = H cosψ + b). Known answer within 0.1°.
    Calibration fitted;
    fitted.bias_uT = Vec3(2.0, 0.0, 0.0);
    const auto t = predicted_deviation(fitted, Calibration::identity(), 20.0, 40.0, Mat3::Identity());
    EXPECT_NEAR(t.before_coefficients.abcde[1], -2.0 / 20.0 * 180 / M_PI, 0.1);
    EXPECT_FALSE(t.after_coefficients.valid());
}

}  // namespace
}  // namespace magcal
