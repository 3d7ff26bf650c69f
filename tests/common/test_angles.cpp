// common/angles.hpp: the one wrap of degrees into a turn, known answers at the edges.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/angles.hpp"

using magcal::wrap_180;
using magcal::wrap_360;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

TEST(Angles, Wrap360IntoZeroTo360) {
    EXPECT_EQ(wrap_360(0.0), 0.0);
    EXPECT_EQ(wrap_360(-0.0), 0.0);
    EXPECT_FALSE(std::signbit(wrap_360(-0.0)));   // never "-0" in a sentence or a delta
    EXPECT_EQ(wrap_360(360.0), 0.0);
    EXPECT_EQ(wrap_360(-360.0), 0.0);
    EXPECT_EQ(wrap_360(-180.0), 180.0);
    EXPECT_EQ(wrap_360(540.5), 180.5);
    EXPECT_EQ(wrap_360(-90.0), 270.0);
    EXPECT_EQ(wrap_360(359.5), 359.5);
    EXPECT_EQ(wrap_360(-1e-15), 0.0);             // −1e-15 + 360 rounds to 360: not a heading
    EXPECT_LT(wrap_360(-1e-13), 360.0);
    EXPECT_EQ(wrap_360(7200.25), 0.25);
    EXPECT_TRUE(std::isnan(wrap_360(kNaN)));
    EXPECT_TRUE(std::isnan(wrap_360(kInf)));
    EXPECT_TRUE(std::isnan(wrap_360(-kInf)));
}

TEST(Angles, Wrap180IntoMinus180To180) {
    EXPECT_EQ(wrap_180(0.0), 0.0);
    EXPECT_FALSE(std::signbit(wrap_180(-0.0)));
    EXPECT_EQ(wrap_180(180.0), 180.0);
    EXPECT_EQ(wrap_180(-180.0), 180.0);            // the half-open end: (−180, 180]
    EXPECT_EQ(wrap_180(360.0), 0.0);
    EXPECT_EQ(wrap_180(540.5), -179.5);
    EXPECT_EQ(wrap_180(190.0), -170.0);
    EXPECT_EQ(wrap_180(-190.0), 170.0);
    EXPECT_EQ(wrap_180(-10.0), -10.0);
    EXPECT_EQ(wrap_180(350.0 - 10.0), -20.0);      // 350° to 10°: 20° the short way
    EXPECT_TRUE(std::isnan(wrap_180(kNaN)));
    EXPECT_TRUE(std::isnan(wrap_180(kInf)));
}
