#pragma once
// Property values as compact strings, so the low-rate PropertiesChanged emitter can send exactly the
// properties whose value changed since the last emission (NaN equals NaN here, unlike for doubles).
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "common/types.hpp"

namespace magcald::dbus {

inline std::string fp(double v) {
    if (std::isnan(v)) return "nan";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%a", v);
    return buf;
}
inline std::string fp(const magcal::Vec3& v) { return fp(v.x()) + ',' + fp(v.y()) + ',' + fp(v.z()); }
inline std::string fp(const magcal::Mat3& m) {
    std::string s;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) s += fp(m(r, c)) + ',';
    return s;
}
inline std::string fp(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& e : v) s += e + '\x1f';
    return s;
}
inline std::string fp(bool b) { return b ? "1" : "0"; }
inline std::string fp(const std::string& s) { return s; }
inline std::string fp(const char* s) { return s; }
inline std::string fp(unsigned long long v) { return std::to_string(v); }
inline std::string fp(unsigned long v) { return std::to_string(v); }
inline std::string fp(unsigned v) { return std::to_string(v); }

// Remembers the last emitted fingerprint per property; changed() lists those that differ (and records them).
class ChangeTracker {
public:
    using Snapshot = std::vector<std::pair<const char*, std::string>>;
    std::vector<std::string> changed(const Snapshot& now) {
        std::vector<std::string> out;
        for (const auto& [name, value] : now) {
            auto it = last_.find(name);
            if (it == last_.end()) {   // first snapshot: baseline, nothing to announce
                last_.emplace(name, value);
                continue;
            }
            if (it->second != value) {
                it->second = value;
                out.emplace_back(name);
            }
        }
        return out;
    }

private:
    std::map<std::string, std::string> last_;
};

}  // namespace magcald::dbus
