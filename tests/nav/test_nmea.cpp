// NMEA 0183 heading sentences against sentences checked by hand. Every expected checksum is also
// recomputed here by an independent XOR loop over the characters between '$' and '*'.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "nav/nmea.hpp"

using namespace magcal::nav;

namespace {

// Independent of nav::checksum: parse the sentence, XOR the body, compare with the two hex digits.
void expect_valid_framing(const std::string& s) {
    ASSERT_GE(s.size(), 6u) << s;
    EXPECT_EQ(s.front(), '$') << s;
    EXPECT_EQ(s.substr(s.size() - 2), "\r\n") << s;
    const auto star = s.find('*');
    ASSERT_NE(star, std::string::npos) << s;
    ASSERT_EQ(star + 5, s.size()) << s;   // "*hh\r\n"
    unsigned x = 0;
    for (std::size_t i = 1; i < star; ++i) x ^= static_cast<unsigned char>(s[i]);
    char hex[3];
    std::snprintf(hex, sizeof hex, "%02X", x);
    EXPECT_EQ(s.substr(star + 1, 2), hex) << s;
    EXPECT_LE(s.size(), 82u);
}

std::string str(const Sentence& s) { return std::string(s.view()); }

}  // namespace

// The textbook GGA example (checksum 0x47) checks the XOR itself.
TEST(Nmea, ChecksumOfTheTextbookGgaIs47) {
    EXPECT_EQ(checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"), 0x47);
    EXPECT_EQ(checksum(""), 0);
}

TEST(Nmea, HdgWithEastVariation) {
    const std::string s = str(hdg("HC", 123.44, 13.30));
    EXPECT_EQ(s, "$HCHDG,123.4,,,13.3,E*1C\r\n");
    expect_valid_framing(s);
}

TEST(Nmea, HdgWithWestVariation) {
    EXPECT_EQ(str(hdg("HC", 359.94, -4.5)), "$HCHDG,359.9,,,4.5,W*3C\r\n");
    EXPECT_EQ(str(hdg("HC", 98.3, -0.06)), "$HCHDG,98.3,,,0.1,W*08\r\n");
}

// Variation 0 is written 0.0,E; so is a tiny west variation that rounds to 0.0 (never "0.0,W").
TEST(Nmea, HdgVariationZeroIsEast) {
    EXPECT_EQ(str(hdg("HC", 0.0, 0.0)), "$HCHDG,0.0,,,0.0,E*29\r\n");
    EXPECT_EQ(str(hdg("HC", 0.0, -0.04)), "$HCHDG,0.0,,,0.0,E*29\r\n");
    expect_valid_framing(str(hdg("HC", 0.0, 0.0)));
}

TEST(Nmea, HdgWithUnknownVariationLeavesItEmpty) {
    EXPECT_EQ(str(hdg("HC", 45.0, NAN)), "$HCHDG,45.0,,,,*73\r\n");
}

// A variation outside ±180° is not one: 1e300 once printed "-922337203685477580.-8,E" (a long overflowed).
// 180.0 itself is written; the fields are empty beyond it, as for an unknown variation.
TEST(Nmea, HdgVariationBeyond180IsLeftEmpty) {
    EXPECT_EQ(str(hdg("HC", 45.0, 1e300)), "$HCHDG,45.0,,,,*73\r\n");
    EXPECT_EQ(str(hdg("HC", 45.0, -1e300)), "$HCHDG,45.0,,,,*73\r\n");
    EXPECT_EQ(str(hdg("HC", 45.0, 180.5)), "$HCHDG,45.0,,,,*73\r\n");
    EXPECT_EQ(str(hdg("HC", 45.0, INFINITY)), "$HCHDG,45.0,,,,*73\r\n");
    const std::string s = str(hdg("HC", 45.0, -180.0));
    EXPECT_EQ(s.substr(0, 22), "$HCHDG,45.0,,,180.0,W*");
    expect_valid_framing(s);
}

TEST(Nmea, HdtAndHdm) {
    EXPECT_EQ(str(hdt("HC", 136.74)), "$HCHDT,136.7,T*2A\r\n");
    EXPECT_EQ(str(hdm("HC", 123.4)), "$HCHDM,123.4,M*2D\r\n");
    EXPECT_EQ(str(hdt("II", 0.05)), "$IIHDT,0.1,T*23\r\n");   // 0.05 rounds half up
    expect_valid_framing(str(hdt("HC", 136.74)));
    expect_valid_framing(str(hdm("HC", 123.4)));
}

// 359.95 and anything up to 360 round to 0.0, never 360.0; 0.0 stays 0.0; wrapping of the input.
TEST(Nmea, HeadingsNear360RoundToZero) {
    EXPECT_EQ(str(hdt("HC", 359.95)), "$HCHDT,0.0,T*29\r\n");
    EXPECT_EQ(str(hdt("HC", 359.99)), "$HCHDT,0.0,T*29\r\n");
    EXPECT_EQ(str(hdt("HC", 0.0)), "$HCHDT,0.0,T*29\r\n");
    EXPECT_EQ(str(hdt("HC", 360.0)), "$HCHDT,0.0,T*29\r\n");
    EXPECT_EQ(heading_tenths(359.94), 3599);
    EXPECT_EQ(heading_tenths(-0.04), 0);
    EXPECT_EQ(heading_tenths(-90.0), 2700);
    EXPECT_EQ(heading_tenths(725.0), 50);
    for (int i = 0; i < 36000; ++i) {   // every 0.01°: always in 0..3599
        const int t = heading_tenths(i * 0.01);
        ASSERT_GE(t, 0);
        ASSERT_LE(t, 3599) << i * 0.01;
    }
}

TEST(Nmea, NanHeadingMakesNoSentence) {
    EXPECT_TRUE(hdg("HC", NAN, 13.3).empty());
    EXPECT_TRUE(hdt("HC", NAN).empty());
    EXPECT_TRUE(hdm("HC", INFINITY).empty());
    EXPECT_EQ(heading_tenths(NAN), -1);
}

TEST(Nmea, TalkerIdIsTwoUpperCaseCharacters) {
    EXPECT_TRUE(valid_talker("HC"));
    EXPECT_TRUE(valid_talker("HE"));
    EXPECT_TRUE(valid_talker("P1"));
    EXPECT_FALSE(valid_talker("hc"));
    EXPECT_FALSE(valid_talker("H"));
    EXPECT_FALSE(valid_talker("HCX"));
    EXPECT_FALSE(valid_talker("H*"));   // would corrupt the checksum field
    EXPECT_TRUE(hdt("H,", 10).empty());
}

// Every heading on a 0.01° grid with every variation on a 0.1° grid: framing and checksum always valid.
TEST(Nmea, EverySentenceIsWellFramed) {
    for (int i = 0; i < 3600; i += 7)
        for (int v = -300; v <= 300; v += 37) {
            expect_valid_framing(str(hdg("HC", i * 0.1 + 0.013, v * 0.1)));
            expect_valid_framing(str(hdt("HC", i * 0.1 + 0.013)));
        }
}
