// Known answers: day-of-year arithmetic by hand, and GeographicLib's own Utility::fractionalyear.
#include <GeographicLib/Utility.hpp>
#include <gtest/gtest.h>

#include "geo/decimal_year.hpp"

using magcal::geo::parse_date;

TEST(DecimalYear, CalendarDateIsYearPlusDayFraction) {
    // 2025-07-01: 181 days after Jan 1 (31+28+31+30+31+30) in a 365-day year.
    EXPECT_DOUBLE_EQ(parse_date("2025-07-01").value(), 2025.0 + 181.0 / 365.0);
    // 2028 is a leap year: March 1 is day 60 after Jan 1 (31 + 29), of 366.
    EXPECT_DOUBLE_EQ(parse_date("2028-03-01").value(), 2028.0 + 60.0 / 366.0);
    EXPECT_DOUBLE_EQ(parse_date("2025-01-01").value(), 2025.0);
    EXPECT_DOUBLE_EQ(parse_date("2029-12-31").value(), 2029.0 + 364.0 / 365.0);
}

TEST(DecimalYear, AgreesWithGeographicLibFractionalYear) {
    for (const char* d : {"2025-07-01", "2026-02-28", "2028-02-29", "2028-12-31", "2030-01-01"})
        EXPECT_NEAR(parse_date(d).value(), GeographicLib::Utility::fractionalyear<double>(d), 1e-12) << d;
}

TEST(DecimalYear, DecimalYearPassesThrough) {
    EXPECT_DOUBLE_EQ(parse_date("2027.5").value(), 2027.5);
    EXPECT_DOUBLE_EQ(parse_date("2025").value(), 2025.0);
}

TEST(DecimalYear, BadDatesAreErrorsNamingTheText) {
    for (const char* bad : {"", "2025-13-01", "2025-02-29", "2025-04-31", "2025-00-10", "25-01-01", "2025-1",
                            "yesterday", "2025.5x", "nan", "1e9", "2025-07-01T00"}) {
        auto r = parse_date(bad);
        ASSERT_FALSE(r.ok()) << bad;
        EXPECT_EQ(r.error().code, "bad_date");
        EXPECT_NE(r.error().message.find(std::string("'") + bad + "'"), std::string::npos) << r.error().message;
    }
}
