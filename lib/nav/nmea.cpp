#include "nav/nmea.hpp"

#include "common/angles.hpp"

#include <cmath>
#include <cstdio>

namespace magcal::nav {
namespace {

// Writes "$" + body + "*hh\r\n". The body is at most a few dozen characters, so it always fits.
Sentence finish(const char* body, int body_len) {
    Sentence s;
    if (body_len <= 0 || static_cast<std::size_t>(body_len) + 6 > kMaxSentence) return s;
    std::string_view b(body, static_cast<std::size_t>(body_len));
    int n = std::snprintf(s.text.data(), s.text.size(), "$%.*s*%02X\r\n", body_len, body, checksum(b));
    s.size = n > 0 ? static_cast<std::size_t>(n) : 0;
    return s;
}

}  // namespace

std::uint8_t checksum(std::string_view body) {
    std::uint8_t x = 0;
    for (char c : body) x ^= static_cast<std::uint8_t>(c);
    return x;
}

bool valid_talker(std::string_view talker) {
    if (talker.size() != 2) return false;
    for (char c : talker)
        if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'))) return false;
    return true;
}

int heading_tenths(double deg) {
    if (!std::isfinite(deg)) return -1;
    const double w = magcal::wrap_360(deg);
    // floor(x + 0.5): half up, so 359.95 -> 3600 -> 0 (and 0.05 -> 1) whatever the binary neighbours.
    long t = static_cast<long>(std::floor(w * 10.0 + 0.5));
    return static_cast<int>(t % 3600);
}

Sentence hdg(std::string_view talker, double magnetic_deg, double declination_deg) {
    const int h = heading_tenths(magnetic_deg);
    if (h < 0 || !valid_talker(talker)) return {};
    char body[64];
    int n;
    // A variation beyond ±180° is no variation at all (and 1e300 would overflow the tenths): empty fields.
    if (std::isfinite(declination_deg) && std::fabs(declination_deg) <= 180.0) {
        // |variation| in tenths, rounded half up; a variation that rounds to 0.0 is E.
        const long v = static_cast<long>(std::floor(std::fabs(declination_deg) * 10.0 + 0.5));
        const char hemi = (declination_deg < 0 && v > 0) ? 'W' : 'E';
        n = std::snprintf(body, sizeof body, "%.2sHDG,%d.%d,,,%ld.%ld,%c", talker.data(), h / 10, h % 10, v / 10, v % 10, hemi);
    } else {
        n = std::snprintf(body, sizeof body, "%.2sHDG,%d.%d,,,,", talker.data(), h / 10, h % 10);
    }
    return finish(body, n);
}

Sentence hdt(std::string_view talker, double true_deg) {
    const int h = heading_tenths(true_deg);
    if (h < 0 || !valid_talker(talker)) return {};
    char body[32];
    int n = std::snprintf(body, sizeof body, "%.2sHDT,%d.%d,T", talker.data(), h / 10, h % 10);
    return finish(body, n);
}

Sentence hdm(std::string_view talker, double magnetic_deg) {
    const int h = heading_tenths(magnetic_deg);
    if (h < 0 || !valid_talker(talker)) return {};
    char body[32];
    int n = std::snprintf(body, sizeof body, "%.2sHDM,%d.%d,M", talker.data(), h / 10, h % 10);
    return finish(body, n);
}

}  // namespace magcal::nav
