// libFuzzer target: magcald::parse_config (magcald.conf + sensors.d/*.conf, already in memory).
// The input is split at "\n---\n" lines: the first part is magcald.conf, each further part one sensor
// file. Properties: never a crash; a failure always carries messages that name one of the given files;
// a success has unique sensor names and locations and only valid rates.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::string_view all(reinterpret_cast<const char*>(data), size);
    std::vector<std::string> parts;
    constexpr std::string_view sep = "\n---\n";
    for (std::size_t pos = 0;;) {
        auto next = all.find(sep, pos);
        parts.emplace_back(all.substr(pos, next == std::string_view::npos ? std::string_view::npos : next - pos));
        if (next == std::string_view::npos || parts.size() > 16) break;
        pos = next + sep.size();
    }
    std::vector<std::pair<std::string, std::string>> sensors;
    std::set<std::string> names{"magcald.conf", "sensors.d"};   // "sensors.d": no sensor file given
    for (std::size_t i = 1; i < parts.size(); ++i) {
        std::string name = "sensors.d/f" + std::to_string(i) + ".conf";
        names.insert(name);
        sensors.emplace_back(name, parts[i]);
    }
    magcald::ConfigLoad load = magcald::parse_config(parts[0], "magcald.conf", sensors);
    if (!load.ok()) {
        for (const auto& m : load.errors) {
            if (!names.count(m.file) || m.text.empty() || m.line < 0) std::abort();
            (void)m.to_string();
        }
        (void)load.summary();
        return 0;
    }
    const magcald::Config& c = load.config;
    std::set<std::string> seen_names, seen_locations;
    for (const auto& s : c.sensors) {
        if (!seen_names.insert(s.name).second) std::abort();
        if (!seen_locations.insert(s.location()).second) std::abort();
        auto rates = magcald::allowed_rates_hz(s.chip);
        if (s.backend == magcald::SensorBackend::iio) {
            if (!(s.rate_hz > 0) || s.iio_device.empty()) std::abort();   // any rate: the kernel's driver picks its own
        } else if (std::find(rates.begin(), rates.end(), s.rate_hz) == rates.end()) {
            std::abort();
        }
        if (!s.mounting.allFinite()) std::abort();
    }
    if (c.location && c.field_norm_uT) std::abort();
    (void)magcald::diff(c, c);
    if (!magcald::diff(c, c).empty()) std::abort();   // a config differs from nothing in itself
    return 0;
}
