// What the bridge accepts from a Samples batch or a Declination: a forged Declination of 1e300 once
// printed "-922337203685477580.-8,E" and one of -30 put "30.0,W" in every HDG.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sample_checks.hpp"

using namespace magcald::bridge;

TEST(SampleChecks, DeclinationWithin180OrUnknown) {
    EXPECT_TRUE(valid_declination(13.3));
    EXPECT_TRUE(valid_declination(-180.0));
    EXPECT_TRUE(valid_declination(180.0));
    EXPECT_TRUE(valid_declination(std::nan("")));   // unknown: HDG leaves the variation empty
    EXPECT_FALSE(valid_declination(180.01));
    EXPECT_FALSE(valid_declination(1e300));
    EXPECT_FALSE(valid_declination(-1e300));
    EXPECT_FALSE(valid_declination(std::numeric_limits<double>::infinity()));
}

TEST(SampleChecks, HeadingIn0To360OrUnknown) {
    EXPECT_TRUE(valid_heading(0.0));
    EXPECT_TRUE(valid_heading(359.99));
    EXPECT_TRUE(valid_heading(360.0));
    EXPECT_TRUE(valid_heading(std::nan("")));
    EXPECT_FALSE(valid_heading(-0.5));
    EXPECT_FALSE(valid_heading(1e300));
    EXPECT_FALSE(valid_heading(-std::numeric_limits<double>::infinity()));
    EXPECT_TRUE(valid_accuracy(0.4));
    EXPECT_TRUE(valid_accuracy(std::nan("")));
    EXPECT_FALSE(valid_accuracy(-1.0));
    EXPECT_FALSE(valid_accuracy(std::numeric_limits<double>::infinity()));
}

// The batch limit is the daemon's own sensor limit (magcald never sends more).
TEST(SampleChecks, BatchLimitIsTheDaemonsSensorLimit) {
    EXPECT_EQ(kMaxBatchSensors, 256u);
    EXPECT_EQ(kMaxSensorNameBytes, 32u);
}
