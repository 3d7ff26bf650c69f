#pragma once
// Property values as compact strings, so the low-rate PropertiesChanged emitter can send exactly the
// properties whose value changed since the last emission (NaN equals NaN here, unlike for doubles).
#include <cmath>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/types.hpp"

namespace magcald::dbus {

// A double's fingerprint is its 8 bytes (no formatting: the timer takes ~40 of them per sensor), every
// NaN the same bytes. -0.0 and 0.0 differ, as their printed forms do.
inline void append_fp(std::string& s, double v) {
    if (std::isnan(v)) v = std::numeric_limits<double>::quiet_NaN();
    char bytes[sizeof v];
    std::memcpy(bytes, &v, sizeof v);
    s.append(bytes, sizeof v);
}
inline std::string fp(double v) {
    std::string s;
    append_fp(s, v);
    return s;
}
inline std::string fp(const magcal::Vec3& v) {
    std::string s;
    s.reserve(3 * sizeof(double));
    for (int i = 0; i < 3; ++i) append_fp(s, v[i]);
    return s;
}
inline std::string fp(const magcal::Mat3& m) {
    std::string s;
    s.reserve(9 * sizeof(double));
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) append_fp(s, m(r, c));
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
        for (std::size_t i = 0; i < now.size(); ++i) {
            const auto& [name, value] = now[i];
            // Snapshots list their properties in one order: the same place holds the same name.
            std::size_t k = i < last_.size() && last_[i].first == name ? i : find(name);
            if (k == last_.size()) {   // first snapshot: baseline, nothing to announce
                last_.emplace_back(name, value);
                continue;
            }
            if (last_[k].second != value) {
                last_[k].second.assign(value);   // keeps its capacity
                out.emplace_back(name);
            }
        }
        return out;
    }

private:
    std::size_t find(std::string_view name) const {
        std::size_t k = 0;
        while (k < last_.size() && last_[k].first != name) ++k;
        return k;
    }
    std::span<const std::string_view> emitting_;
    std::vector<std::pair<std::string, std::string>> last_;   // name, fingerprint: in the snapshots' order
};

}  // namespace magcald::dbus
