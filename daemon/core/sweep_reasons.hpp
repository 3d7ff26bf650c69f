#pragma once
// The reason codes of a sweep result and of a stored provenance, an enum until the boundary: inside
// daemon/core a reason is a ReasonCode, its name only where it leaves (the store's file, the D-Bus
// views, the sweep report, the log). The daemon's own codes (beside lib/fit's) are SweepReason, their
// names written once in kSweepReasonNames.
#include <algorithm>
#include <array>
#include <ostream>
#include <string>
#include <string_view>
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
    // Not one of the daemon's own: a fit's code (lib/fit names its reasons as strings) or a name read
    // from a stored file; ReasonCode keeps the name. Not in kSweepReasonNames.
    other,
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

constexpr SweepReason parse_reason(std::string_view name) {
    for (const auto& [r, n] : kSweepReasonNames)
        if (name == n) return r;
    return SweepReason::other;
}

// One reason: the daemon's own as its SweepReason, any other code as SweepReason::other with its name
// kept as it came, so a fit's code or a stored name this daemon does not know is written and shown
// unchanged. Built from a name only explicitly (ReasonCode{name}): a name is parsed at the boundary.
class ReasonCode {
public:
    ReasonCode(SweepReason reason) : reason_(reason) {}
    explicit ReasonCode(std::string name) : reason_(parse_reason(name)) {
        if (reason_ == SweepReason::other) other_ = std::move(name);
    }

    SweepReason reason() const { return reason_; }
    std::string_view name() const { return reason_ == SweepReason::other ? std::string_view(other_) : reason_name(reason_); }

    bool operator==(const ReasonCode&) const = default;
    bool operator==(SweepReason reason) const { return reason_ == reason; }
    bool operator==(std::string_view name) const { return this->name() == name; }

private:
    SweepReason reason_ = SweepReason::other;
    std::string other_;   // the name when reason_ is other
};

inline std::ostream& operator<<(std::ostream& out, const ReasonCode& code) { return out << code.name(); }

inline bool has_reason(const std::vector<ReasonCode>& reasons, SweepReason reason) {
    return std::find(reasons.begin(), reasons.end(), reason) != reasons.end();
}

// The names, in order: what the boundaries show and store.
inline std::vector<std::string> reason_names(const std::vector<ReasonCode>& reasons) {
    std::vector<std::string> out;
    out.reserve(reasons.size());
    for (const ReasonCode& r : reasons) out.emplace_back(r.name());
    return out;
}

// The codes of names given at a boundary (a fit's reasons, a stored file's).
inline std::vector<ReasonCode> reason_codes(const std::vector<std::string>& names) {
    std::vector<ReasonCode> out;
    out.reserve(names.size());
    for (const std::string& n : names) out.emplace_back(n);
    return out;
}

}  // namespace magcald
