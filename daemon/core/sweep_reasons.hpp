#pragma once
// The reason codes the daemon itself adds to a sweep result (beside lib/fit's): an enum in the code, its
// name only in the result's reasons, the stored provenance and the D-Bus views, written once in
// kSweepReasonNames.
#include <algorithm>
#include <array>
#include <string>
#include <utility>
#include <vector>

namespace magcald {

enum class SweepReason {
    kept_sphere_terms,   // mode level: the z terms came from the previous sphere calibration
};

inline constexpr std::array<std::pair<SweepReason, const char*>, 1> kSweepReasonNames{{
    {SweepReason::kept_sphere_terms, "kept_sphere_terms"},
}};

constexpr const char* reason_name(SweepReason reason) {
    for (const auto& [r, name] : kSweepReasonNames)
        if (r == reason) return name;
    return "";
}

inline bool has_reason(const std::vector<std::string>& reasons, SweepReason reason) {
    return std::find(reasons.begin(), reasons.end(), reason_name(reason)) != reasons.end();
}

}  // namespace magcald
