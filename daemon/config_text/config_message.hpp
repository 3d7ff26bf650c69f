#pragma once
// A problem found in a configuration file, as every magcald program reports it (magcald.conf,
// sensors.d/*.conf, bridge.conf): the file, the line, the dotted key and what was expected and found,
// "sensors.d/s03.conf:7: rate_hz: expected one of 0.5, 1, 2, 5, 10, 20, 50 (got 100)".
#include <cstddef>
#include <string>

namespace magcald {

struct ConfigMessage {
    std::string file;   // as the caller names it, e.g. "sensors.d/s03.conf" or "/etc/magcald/bridge.conf"
    int line = 0;       // 1-based; 0 when the problem is the file itself (missing, unreadable)
    std::string key;    // dotted key, e.g. "mux.channel"; empty for syntax errors
    std::string text;   // what is expected, and what was found
    std::string to_string() const;  // "file:line: key: text" (line and key omitted when unknown)
};

// One configuration file at most (a real one is a few hundred bytes); RELIABILITY.md "Limits".
inline constexpr std::size_t kConfigFileMaxBytes = 1 << 20;

}  // namespace magcald
