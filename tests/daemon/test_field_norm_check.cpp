// FieldNormCheck: a units error (the hmc5843 driver's 100× small scale) is warned about after one 5-s
// window; a properly scaled sensor with the paper's screw (|b| = 52 µT against Hm = 55 µT) is not.
#include <gtest/gtest.h>

#include <cmath>

#include "core/field_norm_check.hpp"

using magcald::FieldNormCheck;

namespace {
constexpr double kHm = 55.12;
constexpr std::int64_t kStep = 100'000'000;   // 10 Hz
}  // namespace

TEST(FieldNormCheck, AHundredTimesSmallIsWarnedAboutAfterOneWindow) {
    FieldNormCheck c;
    std::int64_t t = 0;
    bool changed = false;
    for (int k = 0; k < 51; ++k, t += kStep) changed = c.add(0.38 + 0.01 * (k % 3), t, kHm) || changed;
    EXPECT_TRUE(changed);
    ASSERT_FALSE(c.warning().empty());
    EXPECT_NE(c.warning().find("below the reference field 55.1 µT"), std::string::npos) << c.warning();
    // Scaled right again (iio_scale set, a reload): the warning clears after the next window.
    changed = false;
    for (int k = 0; k < 51; ++k, t += kStep) changed = c.add(kHm, t, kHm) || changed;
    EXPECT_TRUE(changed);
    EXPECT_TRUE(c.warning().empty());
}

TEST(FieldNormCheck, TooLargeIsWarnedAboutToo) {
    FieldNormCheck c;
    for (int k = 0; k < 51; ++k) c.add(5512.0, k * kStep, kHm);   // gauss taken as µT ×100
    EXPECT_NE(c.warning().find("above the reference field"), std::string::npos) << c.warning();
}

TEST(FieldNormCheck, HardIronAsLargeAsTheFieldDoesNotWarnWhileTurning) {
    // |A·h + b| with |b| = 52 µT (s00's screw) swings from ~3 to ~107 µT over a turn; a window of a turn
    // holds both ends, so neither max < Hm/2 nor min > 2·Hm.
    FieldNormCheck c;
    for (int k = 0; k < 600; ++k) {
        const double a = 2 * M_PI * k / 60.0;   // one turn in 6 s
        const double x = kHm * std::cos(a) + 52.0, y = kHm * std::sin(a);
        EXPECT_FALSE(c.add(std::hypot(x, y), k * kStep, kHm));
    }
    EXPECT_TRUE(c.warning().empty());
    // A short glitch (a magnet passing) inside a window changes nothing either.
    for (int k = 600; k < 700; ++k) c.add(k % 50 == 0 ? 0.1 : kHm, k * kStep, kHm);
    EXPECT_TRUE(c.warning().empty());
}

TEST(FieldNormCheck, NothingIsCheckedWithoutAReferenceField) {
    FieldNormCheck c;
    for (int k = 0; k < 100; ++k) EXPECT_FALSE(c.add(0.38, k * kStep, std::nan("")));
    EXPECT_TRUE(c.warning().empty());
}
