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
    // mode interference (interference_collector.cpp)
    interference_fitted,     // info: k ± σ, the samples and the load range
    load_not_varied,         // fatal: the load did not change, or only as slowly as the field
    interference_uncertain,  // warning: σ(k) over the load range above 0.2 µT on some axis
    platform_moving,         // warning: the residual about the baseline above 1 µT rms (turned too fast)
    interference_implausible,   // fatal: a coefficient beyond limits::kInterferenceMaxUTPerA
};

inline constexpr std::array<std::pair<SweepReason, const char*>, 6> kSweepReasonNames{{
    {SweepReason::kept_sphere_terms, "kept_sphere_terms"},
    {SweepReason::interference_fitted, "interference_fitted"},
    {SweepReason::load_not_varied, "load_not_varied"},
    {SweepReason::interference_uncertain, "interference_uncertain"},
    {SweepReason::platform_moving, "platform_moving"},
    {SweepReason::interference_implausible, "interference_implausible"},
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
