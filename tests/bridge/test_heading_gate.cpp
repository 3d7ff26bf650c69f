// HeadingGate: which headings the bridge may send (known, not disturbed array-wide, HeadingAccuracy at
// most max_accuracy_deg), and the withheld run it reports once at its start and once at its end.
#include <gtest/gtest.h>

#include <cmath>

#include "heading_gate.hpp"

using namespace magcald::bridge;

TEST(HeadingGate, SendsOnlyAKnownUndisturbedAccurateHeading) {
    const HeadingGate g(5.0);
    EXPECT_EQ(g.check(100.0, 0.3, false), Withheld::no);
    EXPECT_EQ(g.check(100.0, 5.0, false), Withheld::no);           // at the limit: sent
    EXPECT_EQ(g.check(100.0, 5.01, false), Withheld::inaccurate);
    EXPECT_EQ(g.check(100.0, NAN, false), Withheld::inaccurate);    // nothing vouches for it
    EXPECT_EQ(g.check(NAN, NAN, false), Withheld::unknown);
    EXPECT_EQ(g.check(NAN, 0.3, true), Withheld::unknown);          // unknown first: the reason that explains most
    EXPECT_EQ(g.check(100.0, 0.3, true), Withheld::disturbed);
    EXPECT_EQ(HeadingGate(0.5).check(100.0, 0.6, false), Withheld::inaccurate);
}

TEST(HeadingGate, SaysWhyWithTheNumbers) {
    const HeadingGate g(5.0);
    EXPECT_EQ(g.why(Withheld::inaccurate, 7.25), "HeadingAccuracy 7.25° is above max_accuracy_deg 5°");
    EXPECT_EQ(g.why(Withheld::inaccurate, NAN), "HeadingAccuracy unknown");
    EXPECT_EQ(g.why(Withheld::disturbed, 0.3), "magnetic disturbance seen by every sensor of the array");
    EXPECT_EQ(g.why(Withheld::unknown, NAN), "heading unknown (not calibrated, or no usable sensor)");
}

// withheld, withheld, sent, withheld: the run starts twice (two log lines), ends once.
TEST(HeadingGate, ReportsEachWithheldRunOnce) {
    HeadingGate g(5.0);
    EXPECT_FALSE(g.began_withholding(Withheld::no));
    EXPECT_FALSE(g.ended_withholding());
    EXPECT_TRUE(g.began_withholding(Withheld::unknown));
    EXPECT_FALSE(g.began_withholding(Withheld::inaccurate));   // still the same run, another reason
    EXPECT_TRUE(g.withholding());
    EXPECT_FALSE(g.began_withholding(Withheld::no));
    EXPECT_TRUE(g.ended_withholding());
    EXPECT_FALSE(g.began_withholding(Withheld::no));
    EXPECT_FALSE(g.ended_withholding());                       // only the first send after the run
    EXPECT_TRUE(g.began_withholding(Withheld::disturbed));
    EXPECT_FALSE(g.ended_withholding());
}
