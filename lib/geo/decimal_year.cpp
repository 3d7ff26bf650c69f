#include "geo/decimal_year.hpp"

#include <cctype>
#include <charconv>
#include <cmath>

namespace magcal::geo {
namespace {

bool is_leap(int y) { return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0; }

int days_in_month(int y, int m) {
    static constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    return m == 2 && is_leap(y) ? 29 : kDays[m - 1];
}

bool parse_int(const std::string& s, int& out) {
    if (s.empty()) return false;
    for (char c : s)
        if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc{} && p == s.data() + s.size();
}

Error bad(const std::string& text, const std::string& why) {
    return Error{"bad_date", "date '" + text + "': " + why +
                                 " (expected YYYY-MM-DD or a decimal year such as 2025.5)"};
}

}  // namespace

double decimal_year(int year, int month, int day) {
    int doy = day - 1;
    for (int m = 1; m < month; ++m) doy += days_in_month(year, m);
    return year + doy / (is_leap(year) ? 366.0 : 365.0);
}

Result<double> parse_date(const std::string& text) {
    if (text.empty()) return bad(text, "empty");
    const auto dash1 = text.find('-');
    if (dash1 != std::string::npos && dash1 > 0) {   // calendar date
        const auto dash2 = text.find('-', dash1 + 1);
        if (dash2 == std::string::npos) return bad(text, "incomplete calendar date");
        int y = 0, m = 0, d = 0;
        if (!parse_int(text.substr(0, dash1), y) || !parse_int(text.substr(dash1 + 1, dash2 - dash1 - 1), m) ||
            !parse_int(text.substr(dash2 + 1), d))
            return bad(text, "not a calendar date");
        if (dash1 != 4) return bad(text, "the year must have four digits");
        if (m < 1 || m > 12) return bad(text, "month out of range 1..12");
        if (d < 1 || d > days_in_month(y, m)) return bad(text, "day out of range for that month");
        return decimal_year(y, m, d);
    }
    double v = 0;
    auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc{} || p != text.data() + text.size()) return bad(text, "not a number");
    if (!std::isfinite(v) || v < 1000.0 || v > 9999.0) return bad(text, "year out of range 1000..9999");
    return v;
}

}  // namespace magcal::geo
