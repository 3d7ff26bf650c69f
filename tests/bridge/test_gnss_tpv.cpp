// gpsd's TPV reports -> the course reference the bridge passes to magcald (gnss_tpv.hpp). Known answers
// from TPV lines of gpsd 3.22 (the first recorded from `gpsd -N udp://` fed RMC/GGA sentences).
#include <gtest/gtest.h>

#include <cmath>

#include "gnss_tpv.hpp"

using namespace magcald::bridge;

namespace {

// Recorded: gpsd 3.22 `gpsd -N udp://` fed RMC 123.4°, 23.33 kn and GGA by tests/integration/nmea_course.py
// (gpspipe -w). A fixed position gives no epd or eps.
constexpr const char* kRecorded =
    R"({"class":"TPV","device":"udp://127.0.0.1:39470","mode":3,"time":"2026-12-22T07:27:12.730Z","ept":0.005,)"
    R"("lat":52.518600000,"lon":13.408300000,"altHAE":80.0000,"altMSL":40.0000,"alt":40.0000,"track":123.4000,)"
    R"("magtrack":127.4599,"magvar":4.1,"speed":12.002,"climb":0.000,"geoidSep":40.000,"eph":17.100})";
// A moving receiver's TPV with gpsd's error estimates (the fields gpsd_json(5) documents).
constexpr const char* kWithErrors =
    R"({"class":"TPV","device":"/dev/ttyACM0","mode":3,"time":"2026-12-22T07:30:01.000Z","ept":0.005,)"
    R"("lat":52.518611667,"lon":13.408333333,"altHAE":80.000,"epx":4.563,"epy":5.123,"epv":11.500,)"
    R"("track":123.4000,"magtrack":126.7000,"speed":12.346,"climb":0.000,"eps":0.52,"epd":2.4100,"eph":6.900})";

}  // namespace

TEST(GnssTpv, RecordedLineGivesTrackAndSpeed) {
    auto t = parse_tpv(kRecorded);
    ASSERT_TRUE(t);
    EXPECT_EQ(t->mode, 3);
    EXPECT_DOUBLE_EQ(*t->track_deg, 123.4);   // "track", not "magtrack"
    EXPECT_DOUBLE_EQ(*t->speed_mps, 12.002);  // 23.33 kn
    EXPECT_FALSE(t->epd_deg);
    EXPECT_FALSE(t->eps_mps);
    CourseSample c;
    ASSERT_EQ(course_from_tpv(*t, 3.0, c), CourseSkip::none);
    EXPECT_DOUBLE_EQ(c.track_deg, 123.4);
    EXPECT_DOUBLE_EQ(c.speed_mps, 12.002);
    EXPECT_NEAR(c.sigma_deg, 0.95468, 1e-5);   // no epd, no eps: atan(0.2 / 12.002) in degrees
}

TEST(GnssTpv, EpdIsTheSigmaWhenGiven) {
    auto t = parse_tpv(kWithErrors);
    ASSERT_TRUE(t);
    EXPECT_DOUBLE_EQ(*t->epd_deg, 2.41);
    EXPECT_DOUBLE_EQ(*t->eps_mps, 0.52);
    CourseSample c;
    ASSERT_EQ(course_from_tpv(*t, 3.0, c), CourseSkip::none);
    EXPECT_DOUBLE_EQ(c.track_deg, 123.4);
    EXPECT_DOUBLE_EQ(c.speed_mps, 12.346);
    EXPECT_DOUBLE_EQ(c.sigma_deg, 2.41);
}

TEST(GnssTpv, OtherClassesAndBrokenLinesAreNoTpv) {
    EXPECT_FALSE(parse_tpv(R"({"class":"SKY","mode":3,"track":10})"));
    EXPECT_FALSE(parse_tpv(R"({"class":"VERSION","release":"3.22"})"));
    EXPECT_FALSE(parse_tpv(R"({"class":"TPV","mode":3,"track":1)"));      // cut off
    EXPECT_FALSE(parse_tpv(R"({"class":"TPV","track":10,"speed":5})"));   // no mode
    EXPECT_FALSE(parse_tpv(R"({"class":"TPV","mode":"3"})"));             // mode not a number
    EXPECT_FALSE(parse_tpv(R"(["TPV"])"));
    EXPECT_FALSE(parse_tpv(""));
}

TEST(GnssTpv, MissingFieldsAreAbsentAndGiveNoCourse) {
    auto t = parse_tpv(R"({"class":"TPV","mode":3,"speed":8.0})");
    ASSERT_TRUE(t);
    EXPECT_FALSE(t->track_deg);
    EXPECT_FALSE(t->epd_deg);
    CourseSample c;
    EXPECT_EQ(course_from_tpv(*t, 3.0, c), CourseSkip::no_course);
    t = parse_tpv(R"({"class":"TPV","mode":3,"track":45.0})");
    ASSERT_TRUE(t);
    EXPECT_EQ(course_from_tpv(*t, 3.0, c), CourseSkip::no_course);
    // A field of the wrong type counts as absent.
    t = parse_tpv(R"({"class":"TPV","mode":3,"track":"45","speed":8.0})");
    ASSERT_TRUE(t);
    EXPECT_FALSE(t->track_deg);
}

TEST(GnssTpv, NoFixIsIgnoredWhateverItsCourse) {
    CourseSample c;
    for (int mode : {0, 1}) {
        auto t = parse_tpv(R"({"class":"TPV","mode":)" + std::to_string(mode) + R"(,"track":90.0,"speed":20.0})");
        ASSERT_TRUE(t);
        EXPECT_EQ(course_from_tpv(*t, 3.0, c), CourseSkip::no_fix) << mode;
    }
    auto t = parse_tpv(R"({"class":"TPV","mode":2,"track":90.0,"speed":20.0})");   // 2D is enough for a course
    ASSERT_TRUE(t);
    EXPECT_EQ(course_from_tpv(*t, 3.0, c), CourseSkip::none);
}

TEST(GnssTpv, BelowMinSpeedGivesNone) {
    auto t = parse_tpv(R"({"class":"TPV","mode":3,"track":90.0,"speed":2.999})");
    CourseSample c;
    EXPECT_EQ(course_from_tpv(*t, 3.0, c), CourseSkip::too_slow);
    EXPECT_EQ(course_from_tpv(*t, 2.5, c), CourseSkip::none);
    t = parse_tpv(R"({"class":"TPV","mode":3,"track":90.0,"speed":3.0})");   // the limit itself passes
    EXPECT_EQ(course_from_tpv(*t, 3.0, c), CourseSkip::none);
}

// Without epd: atan(eps/speed) in degrees; without eps: kDefaultEps_mps; never below the floor.
TEST(GnssTpv, SigmaFromSpeedErrorWithAFloor) {
    Tpv t;
    t.mode = 3;
    t.track_deg = 10;
    t.speed_mps = 10;
    t.eps_mps = 0.5;
    EXPECT_NEAR(course_sigma_deg(t), 2.8624, 1e-4);   // atan(0.05) = 2.8624°
    t.eps_mps.reset();
    EXPECT_NEAR(course_sigma_deg(t), std::atan(kDefaultEps_mps / 10) * 180 / M_PI, 1e-12);   // 1.1458°
    t.speed_mps = 50;
    t.eps_mps = 0.1;   // atan(0.002) = 0.115° -> the floor
    EXPECT_DOUBLE_EQ(course_sigma_deg(t), kSigmaFloor_deg);
    t.epd_deg = 0.2;   // epd below the floor: the floor too
    EXPECT_DOUBLE_EQ(course_sigma_deg(t), kSigmaFloor_deg);
    t.epd_deg = 400;   // gpsd's epd can exceed 180 when the fix is poor: capped (magcald refuses above 180)
    EXPECT_DOUBLE_EQ(course_sigma_deg(t), 180.0);
}

TEST(GnssTpv, TrackIsWrappedIntoAFullCircle) {
    CourseSample c;
    auto t = parse_tpv(R"({"class":"TPV","mode":3,"track":360.0,"speed":5.0})");
    ASSERT_EQ(course_from_tpv(*t, 3.0, c), CourseSkip::none);
    EXPECT_DOUBLE_EQ(c.track_deg, 0.0);
    t = parse_tpv(R"({"class":"TPV","mode":3,"track":-90.0,"speed":5.0})");
    ASSERT_EQ(course_from_tpv(*t, 3.0, c), CourseSkip::none);
    EXPECT_DOUBLE_EQ(c.track_deg, 270.0);
}
