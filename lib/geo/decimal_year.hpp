#pragma once
// Dates for the geomagnetic model: "YYYY-MM-DD" (Gregorian, proleptic) or a decimal year ("2025.5").
// A calendar date becomes  year + (day_of_year − 1) / days_in_year  (00:00 UTC of that day), which is
// also what GeographicLib::Utility::fractionalyear and NOAA's WMM software compute.
#include <string>

#include "common/result.hpp"

namespace magcal::geo {

// Error code "bad_date" with a sentence naming the text and the expected forms.
Result<double> parse_date(const std::string& text);

// Decimal year of a calendar date; the caller guarantees a valid date (month 1..12, day in month).
double decimal_year(int year, int month, int day);

}  // namespace magcal::geo
