#pragma once
// Property values as compact strings, so the low-rate PropertiesChanged emitter can send exactly the
// properties whose value changed since the last emission (NaN equals NaN here, unlike for doubles).
#include <cmath>
#include <cstdio>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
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
// Given the interface's emitting properties (emitting-properties.h, generated from the XML), the first
// snapshot must name exactly those: one forgotten would silently never change for clients.
class ChangeTracker {
public:
    using Snapshot = std::vector<std::pair<const char*, std::string>>;
    ChangeTracker() = default;
    explicit ChangeTracker(std::span<const std::string_view> emitting) : emitting_(emitting) {}

    // What a snapshot's names and the emitting list disagree on, as a sentence; empty when they agree.
    static std::string mismatch(const Snapshot& snapshot, std::span<const std::string_view> emitting) {
        std::string missing, extra;
        for (std::string_view e : emitting) {
            bool found = false;
            for (const auto& [name, value] : snapshot) found = found || e == name;
            if (!found) missing += (missing.empty() ? "" : ", ") + std::string(e);
        }
        for (const auto& [name, value] : snapshot) {
            bool found = false;
            for (std::string_view e : emitting) found = found || e == name;
            if (!found) extra += (extra.empty() ? "" : ", ") + std::string(name);
        }
        std::string out;
        if (!missing.empty()) out = "not tracked although the XML says they emit PropertiesChanged: " + missing;
        if (!extra.empty()) out += (out.empty() ? "" : "; ") + std::string("tracked although the XML says they do not emit: ") + extra;
        return out;
    }

    std::vector<std::string> changed(const Snapshot& now) {
        if (last_.empty() && !emitting_.empty())
            if (std::string why = mismatch(now, emitting_); !why.empty()) throw std::logic_error("PropertiesChanged: " + why);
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
    std::span<const std::string_view> emitting_;
    std::map<std::string, std::string> last_;
};

}  // namespace magcald::dbus
