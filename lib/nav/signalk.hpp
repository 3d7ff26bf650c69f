#pragma once
// Signal K delta messages (Signal K specification v1, "Delta format") carrying a heading:
//   {"updates":[{"$source":L,"timestamp":T,"values":[
//       {"path":"navigation.headingMagnetic","value":rad},
//       {"path":"navigation.headingTrue","value":rad},
//       {"path":"navigation.magneticVariation","value":rad}]},
//     {"$source":"L.<sensor>","timestamp":T,"values":[{"path":"navigation.headingMagnetic","value":rad}]}, ...]}
// The source label L goes in "$source" (a source object's label would be replaced by Signal K server's
// provider id).
// Angles in radians (headings wrapped into [0, 2π), variation east positive); a NaN value is left out,
// and a delta with no value at all is not made. Pure formatting into a caller's fixed buffer.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace magcal::nav {

struct SensorHeading {
    std::string_view name;
    double magnetic_deg;
};

struct HeadingUpdate {
    std::string_view source;        // the source label, e.g. "magcald"
    std::int64_t unix_ms = 0;       // when the heading was measured, ms since the epoch (UTC)
    double magnetic_deg;            // NaN: unknown
    double true_deg;
    double declination_deg;
    std::span<const SensorHeading> sensors;   // per-sensor updates; empty: none
};

// "2026-12-17T07:20:01.234Z" into out (at least 25 bytes); returns the length (24).
std::size_t iso8601_utc(std::int64_t unix_ms, char* out, std::size_t cap);

// Degrees to radians; headings wrapped into [0, 2π).
double heading_rad(double deg);

// Writes the delta (one line, no newline) into buf. Returns its length, or 0 when nothing is known or
// it does not fit (per-sensor updates that do not fit are left out rather than the whole delta).
std::size_t signalk_delta(const HeadingUpdate& u, char* buf, std::size_t cap);

// A notification (Signal K specification v1, "Notifications") as a delta of one value at `path`:
//   {"updates":[{"$source":L,"timestamp":T,"values":[{"path":P,"value":
//       {"state":"alarm","method":["visual","sound"],"message":M}}]}]}
// alarm = false writes {"state":"normal","method":[],"message":M}: what clears the alarm on a server.
struct Notification {
    std::string_view source;
    std::int64_t unix_ms = 0;
    std::string_view path;          // e.g. "notifications.navigation.headingMagnetic"
    bool alarm = true;
    std::string_view message;
};

// Writes the delta (one line, no newline) into buf; returns its length, 0 when it does not fit.
std::size_t signalk_notification(const Notification& n, char* buf, std::size_t cap);

}  // namespace magcal::nav
