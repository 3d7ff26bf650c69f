#pragma once
// Whether a heading may be sent at all: a navigation display or an autopilot takes whatever heading it
// gets, so one that is unknown (NaN), taken while the whole array is disturbed (Manager1.Disturbance
// "external": no sensor is left to outvote it, and it is not in HeadingAccuracy), or less accurate than
// the protocol's max_accuracy_deg is withheld. A NaN accuracy with a known heading counts as too
// inaccurate: nothing vouches for it.
// Each protocol keeps its own gate: the first withheld send of a run of them is reported once
// (began_withholding), and the first send after it (ended_withholding), so the log says it once per run.
#include <cmath>
#include <string>

#include <fmt/format.h>

namespace magcald::bridge {

enum class Withheld { no, unknown, disturbed, inaccurate };

class HeadingGate {
public:
    explicit HeadingGate(double max_accuracy_deg) : max_accuracy_deg_(max_accuracy_deg) {}

    // Why a heading with these values must not be sent (Withheld::no: it may be).
    Withheld check(double heading_deg, double accuracy_deg, bool array_disturbed) const {
        if (!std::isfinite(heading_deg)) return Withheld::unknown;
        if (array_disturbed) return Withheld::disturbed;
        if (!(accuracy_deg <= max_accuracy_deg_)) return Withheld::inaccurate;   // NaN too
        return Withheld::no;
    }

    // Records the outcome of one send slot; true on the first withheld slot after a sent one (or the start).
    bool began_withholding(Withheld w) {
        const bool began = w != Withheld::no && !withholding_;
        ended_ = w == Withheld::no && withholding_;
        withholding_ = w != Withheld::no;
        return began;
    }
    // After began_withholding(): true when this slot sends again after withheld ones.
    bool ended_withholding() const { return ended_; }
    bool withholding() const { return withholding_; }
    double max_accuracy_deg() const { return max_accuracy_deg_; }

    // "HeadingAccuracy 7.5° is above max_accuracy_deg 5°": for the log and the Signal K alarm.
    std::string why(Withheld w, double accuracy_deg) const {
        switch (w) {
            case Withheld::no: return "heading valid";
            case Withheld::unknown: return "heading unknown (not calibrated, or no usable sensor)";
            case Withheld::disturbed: return "magnetic disturbance seen by every sensor of the array";
            case Withheld::inaccurate:
                if (std::isnan(accuracy_deg)) return "HeadingAccuracy unknown";
                return fmt::format("HeadingAccuracy {:.2f}° is above max_accuracy_deg {}°", accuracy_deg, max_accuracy_deg_);
        }
        return "";
    }

private:
    double max_accuracy_deg_;
    bool withholding_ = false;
    bool ended_ = false;
};

}  // namespace magcald::bridge
