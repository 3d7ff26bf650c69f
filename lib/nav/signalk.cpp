#include "nav/signalk.hpp"

#include "common/angles.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <numbers>

namespace magcal::nav {
namespace {

// Appends to a fixed buffer; once something does not fit, the writer is failed and stays so.
class Writer {
public:
    Writer(char* buf, std::size_t cap) : buf_(buf), cap_(cap) {}
    __attribute__((format(printf, 2, 3))) void printf(const char* fmt, ...) {
        if (failed_) return;
        va_list ap;
        va_start(ap, fmt);
        int n = std::vsnprintf(buf_ + len_, cap_ - len_, fmt, ap);
        va_end(ap);
        if (n < 0 || static_cast<std::size_t>(n) >= cap_ - len_) {
            failed_ = true;
            return;
        }
        len_ += static_cast<std::size_t>(n);
    }
    // A JSON string body: quotes, backslashes and control characters escaped.
    void escaped(std::string_view s) {
        for (char c : s) {
            if (c == '"' || c == '\\') printf("\\%c", c);
            else if (static_cast<unsigned char>(c) < 0x20) printf("\\u%04x", static_cast<unsigned>(c));
            else printf("%c", c);
        }
    }
    std::size_t size() const { return len_; }
    bool failed() const { return failed_; }
    void rewind(std::size_t to) {
        len_ = to;
        failed_ = false;
    }

private:
    char* buf_;
    std::size_t cap_;
    std::size_t len_ = 0;
    bool failed_ = false;
};

void value(Writer& w, bool& first, const char* path, double rad) {
    if (!std::isfinite(rad)) return;
    w.printf("%s{\"path\":\"%s\",\"value\":%.6f}", first ? "" : ",", path, rad);
    first = false;
}

}  // namespace

std::size_t iso8601_utc(std::int64_t unix_ms, char* out, std::size_t cap) {
    std::int64_t secs = unix_ms / 1000, ms = unix_ms % 1000;
    if (ms < 0) {
        ms += 1000;
        secs -= 1;
    }
    std::time_t t = static_cast<std::time_t>(secs);
    std::tm tm{};
    gmtime_r(&t, &tm);
    int n = std::snprintf(out, cap, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                          tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
    return n > 0 && static_cast<std::size_t>(n) < cap ? static_cast<std::size_t>(n) : 0;
}

double heading_rad(double deg) {
    if (!std::isfinite(deg)) return deg;
    const double w = magcal::wrap_360(deg);
    const double r = w * std::numbers::pi / 180.0;
    return r >= 2 * std::numbers::pi ? 0.0 : r;
}

std::size_t signalk_delta(const HeadingUpdate& u, char* buf, std::size_t cap) {
    char ts[32];
    if (iso8601_utc(u.unix_ms, ts, sizeof ts) == 0) return 0;
    const double variation = std::isfinite(u.declination_deg) ? u.declination_deg * std::numbers::pi / 180.0 : NAN;
    Writer w(buf, cap);
    w.printf("{\"updates\":[");
    bool any_update = false;
    if (std::isfinite(u.magnetic_deg) || std::isfinite(u.true_deg) || std::isfinite(variation)) {
        // "$source", not a source object: Signal K server replaces a source object's label by its
        // provider's id and keys the values by that, but keeps a given $source.
        w.printf("{\"$source\":\"");
        w.escaped(u.source);
        w.printf("\",\"timestamp\":\"%s\",\"values\":[", ts);
        bool first = true;
        value(w, first, "navigation.headingMagnetic", heading_rad(u.magnetic_deg));
        value(w, first, "navigation.headingTrue", heading_rad(u.true_deg));
        value(w, first, "navigation.magneticVariation", variation);
        w.printf("]}");
        any_update = true;
    }
    if (w.failed()) return 0;
    for (const SensorHeading& s : u.sensors) {
        if (!std::isfinite(s.magnetic_deg)) continue;
        const std::size_t mark = w.size();
        w.printf("%s{\"$source\":\"", any_update ? "," : "");
        w.escaped(u.source);
        w.printf(".");
        w.escaped(s.name);
        w.printf("\",\"timestamp\":\"%s\",\"values\":[", ts);
        bool first = true;
        value(w, first, "navigation.headingMagnetic", heading_rad(s.magnetic_deg));
        w.printf("]}");
        // room for the closing "]}" must remain
        if (w.failed() || cap - w.size() < 3) {
            w.rewind(mark);
            break;
        }
        any_update = true;
    }
    if (!any_update) return 0;
    w.printf("]}");
    return w.failed() ? 0 : w.size();
}

std::size_t signalk_notification(const Notification& n, char* buf, std::size_t cap) {
    char ts[32];
    if (iso8601_utc(n.unix_ms, ts, sizeof ts) == 0) return 0;
    Writer w(buf, cap);
    w.printf("{\"updates\":[{\"$source\":\"");
    w.escaped(n.source);
    w.printf("\",\"timestamp\":\"%s\",\"values\":[{\"path\":\"", ts);
    w.escaped(n.path);
    w.printf("\",\"value\":{\"state\":\"%s\",\"method\":%s,\"message\":\"", n.alarm ? "alarm" : "normal",
             n.alarm ? "[\"visual\",\"sound\"]" : "[]");
    w.escaped(n.message);
    w.printf("\"}}]}]}");
    return w.failed() ? 0 : w.size();
}

}  // namespace magcal::nav
