// Signal K deltas: the exact text for a known heading (values in radians, checked by hand:
// 90° = 1.570796 rad, 13.3° = 0.232129 rad, 103.3° = 1.802925 rad), unknown values left out.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nav/signalk.hpp"

using namespace magcal::nav;

namespace {
std::string delta(const HeadingUpdate& u, std::size_t cap = 4096) {
    std::vector<char> buf(cap);
    std::size_t n = signalk_delta(u, buf.data(), buf.size());
    return std::string(buf.data(), n);
}
constexpr std::int64_t kT = 1797492001234;   // 2026-12-17T07:20:01.234Z
}  // namespace

TEST(SignalK, TimestampIsIso8601Utc) {
    char ts[32];
    ASSERT_EQ(iso8601_utc(kT, ts, sizeof ts), 24u);
    EXPECT_STREQ(ts, "2026-12-17T07:20:01.234Z");
    ASSERT_EQ(iso8601_utc(0, ts, sizeof ts), 24u);
    EXPECT_STREQ(ts, "1970-01-01T00:00:00.000Z");
}

TEST(SignalK, DeltaOfAKnownHeading) {
    HeadingUpdate u{"magcald", kT, 90.0, 103.3, 13.3, {}};
    EXPECT_EQ(delta(u),
              "{\"updates\":[{\"$source\":\"magcald\",\"timestamp\":\"2026-12-17T07:20:01.234Z\",\"values\":["
              "{\"path\":\"navigation.headingMagnetic\",\"value\":1.570796},"
              "{\"path\":\"navigation.headingTrue\",\"value\":1.802925},"
              "{\"path\":\"navigation.magneticVariation\",\"value\":0.232129}]}]}");
}

TEST(SignalK, WestVariationIsNegativeAndHeadingsWrap) {
    HeadingUpdate u{"magcald", kT, 359.9999999, -5.0, -10.0, {}};
    auto j = nlohmann::json::parse(delta(u));
    auto values = j["updates"][0]["values"];
    ASSERT_EQ(values.size(), 3u);
    EXPECT_NEAR(values[0]["value"].get<double>(), 2 * M_PI, 1e-5);
    EXPECT_LT(values[0]["value"].get<double>(), 2 * M_PI);
    EXPECT_NEAR(values[1]["value"].get<double>(), 355.0 * M_PI / 180, 1e-6);
    EXPECT_NEAR(values[2]["value"].get<double>(), -10.0 * M_PI / 180, 1e-6);
}

TEST(SignalK, UnknownValuesAreLeftOut) {
    HeadingUpdate u{"magcald", kT, 90.0, NAN, NAN, {}};
    auto j = nlohmann::json::parse(delta(u));
    ASSERT_EQ(j["updates"][0]["values"].size(), 1u);
    EXPECT_EQ(j["updates"][0]["values"][0]["path"], "navigation.headingMagnetic");
    HeadingUpdate none{"magcald", kT, NAN, NAN, NAN, {}};
    EXPECT_EQ(delta(none), "");
}

TEST(SignalK, PerSensorUpdatesCarryTheirSource) {
    std::vector<SensorHeading> s{{"s00", 10.0}, {"s01", NAN}, {"s02", 180.0}};
    HeadingUpdate u{"magcald", kT, 90.0, NAN, NAN, s};
    auto j = nlohmann::json::parse(delta(u));
    ASSERT_EQ(j["updates"].size(), 3u);   // array + s00 + s02 (s01 unknown)
    EXPECT_EQ(j["updates"][0]["$source"], "magcald");
    EXPECT_EQ(j["updates"][1]["$source"], "magcald.s00");
    EXPECT_NEAR(j["updates"][1]["values"][0]["value"].get<double>(), 10.0 * M_PI / 180, 1e-6);
    EXPECT_EQ(j["updates"][2]["$source"], "magcald.s02");
    EXPECT_EQ(j["updates"][2]["timestamp"], "2026-12-17T07:20:01.234Z");
}

// A buffer too small for every sensor keeps the array update and a valid document.
TEST(SignalK, SmallBufferDropsSensorsNotTheDocument) {
    std::vector<SensorHeading> s(12, SensorHeading{"s00", 10.0});
    HeadingUpdate u{"magcald", kT, 90.0, 100.0, 10.0, s};
    std::string d = delta(u, 600);
    ASSERT_FALSE(d.empty());
    auto j = nlohmann::json::parse(d);
    EXPECT_GE(j["updates"].size(), 1u);
    EXPECT_LT(j["updates"].size(), 13u);
    EXPECT_EQ(delta(u, 40), "");
}

TEST(SignalK, SourceLabelIsEscaped) {
    HeadingUpdate u{"a\"b", kT, 1.0, NAN, NAN, {}};
    auto j = nlohmann::json::parse(delta(u));
    EXPECT_EQ(j["updates"][0]["$source"], "a\"b");
}

// The alarm a withheld heading raises, exactly: Signal K's notification value {state, method, message}.
TEST(SignalK, NotificationAlarmAndItsClearing) {
    std::vector<char> buf(512);
    Notification n{"magcald", kT, "notifications.navigation.headingMagnetic", true, "heading \"withheld\""};
    std::size_t len = signalk_notification(n, buf.data(), buf.size());
    EXPECT_EQ(std::string(buf.data(), len),
              "{\"updates\":[{\"$source\":\"magcald\",\"timestamp\":\"2026-12-17T07:20:01.234Z\",\"values\":["
              "{\"path\":\"notifications.navigation.headingMagnetic\",\"value\":"
              "{\"state\":\"alarm\",\"method\":[\"visual\",\"sound\"],\"message\":\"heading \\\"withheld\\\"\"}}]}]}");
    auto j = nlohmann::json::parse(std::string(buf.data(), len));
    EXPECT_EQ(j["updates"][0]["values"][0]["value"]["message"], "heading \"withheld\"");
    n.alarm = false;
    len = signalk_notification(n, buf.data(), buf.size());
    j = nlohmann::json::parse(std::string(buf.data(), len));
    EXPECT_EQ(j["updates"][0]["values"][0]["value"]["state"], "normal");
    EXPECT_TRUE(j["updates"][0]["values"][0]["value"]["method"].empty());
    EXPECT_EQ(signalk_notification(n, buf.data(), 40), 0u);   // does not fit: nothing
}
