#include "io/iio_values.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>

namespace magcal::io {
namespace {

// The text as it can be quoted in a message: at most 40 bytes, control bytes as '?'.
std::string quoted(std::string_view text) {
    std::string q;
    for (char c : text.substr(0, 40)) q += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? '?' : c;
    if (text.size() > 40) q += "…";
    return "\"" + q + "\"";
}

bool all_digits(std::string_view s) {
    if (s.empty()) return false;
    for (char c : s)
        if (c < '0' || c > '9') return false;
    return true;
}

// The kernel's hmc5843 driver (drivers/iio/magnetometer/hmc5843_core.c) reports its scale as
// 10^7/gain in nano units (0.000007692 at 1300 counts/G): raw × scale is 1/100 of a gauss
// (hardware.md §4 "Scale caveat"). The chip's own gains give at least 1/1620 G = 6.2e-4 G per count,
// so a scale below 1e-4 G/count is the driver's; one above it would be a fixed kernel's.
// Raw values: 12-bit ADC sign-extended from 16 bits, −4096 the overflow code.
constexpr std::string_view kHmcWhy = "the kernel's hmc5843 driver reports in_magn_scale 100x below the ABI's gauss";
constexpr std::array<IioQuirk, 4> kQuirks{{
    {"hmc5843", 100.0, 1e-4, 4096, kHmcWhy},
    {"hmc5883", 100.0, 1e-4, 4096, kHmcWhy},
    {"hmc5883l", 100.0, 1e-4, 4096, kHmcWhy},
    {"hmc5983", 100.0, 1e-4, 4096, kHmcWhy},
}};

}  // namespace

Result<std::int32_t> parse_iio_raw(std::string_view text, std::int32_t raw_limit, const std::string& file) {
    std::string_view digits = text;
    if (!digits.empty() && digits.front() == '-') digits.remove_prefix(1);
    if (!all_digits(digits) || digits.size() > 10)
        return Error{"io", file + ": " + quoted(text) + " is not a raw count (a decimal integer)"};
    long long v = 0;
    std::from_chars(text.data(), text.data() + text.size(), v);   // ≤ 10 digits: fits
    if (v < -static_cast<long long>(raw_limit) || v > raw_limit)
        return Error{"io", file + ": raw count " + std::string(text) + " is beyond this chip's range ±" + std::to_string(raw_limit)};
    return static_cast<std::int32_t>(v);
}

Result<double> parse_iio_scale(std::string_view text, const std::string& file) {
    if (!text.empty() && text.front() == '-')
        return Error{"io", file + ": scale " + quoted(text) + " is negative; a scale is a positive number of gauss per count"};
    const auto dot = text.find('.');
    const std::string_view whole = text.substr(0, dot);
    const std::string_view frac = dot == std::string_view::npos ? std::string_view{} : text.substr(dot + 1);
    if (text.size() > 64 || !all_digits(whole) || (dot != std::string_view::npos && !all_digits(frac)))
        return Error{"io", file + ": " + quoted(text) + " is not a scale (a decimal number such as 0.000007692)"};
    const std::string copy(text);
    const double v = std::strtod(copy.c_str(), nullptr);   // digits and one '.': finite, ≥ 0
    if (!(v > 0)) return Error{"io", file + ": scale " + quoted(text) + " is zero; a scale is a positive number of gauss per count"};
    return v;
}

const IioQuirk* find_iio_quirk(std::string_view device_name) {
    for (const IioQuirk& q : kQuirks)
        if (q.name == device_name) return &q;
    return nullptr;
}

}  // namespace magcal::io
