#pragma once
// Coverage of the heading circle, for level turns: which headings (1° bins) were seen, the widest gap,
// and how far the platform turned: the net rotation, |Σ d| over the signed heading steps d between
// consecutive samples (steps of 90° or more — a jump, not a turn — left out). Signed, because a
// heading that jitters with the noise (±1° at 0.4 µT of noise on a 20 µT horizontal field) or swings
// back and forth does not turn the platform: summing |d| instead counted a 330° turn as a full one.
// A level turn is covered after at least one full turn with no gap wider than max_gap_deg (30°).
// Constant memory, no allocation per sample.
#include <bitset>
#include <cmath>

namespace magcal {

class HeadingCoverage {
public:
    static constexpr double kFullTurnDeg = 360.0;
    static constexpr double kMaxGapDeg = 30.0;

    // Counts one heading (degrees, any range; NaN ignored).
    void add(double heading_deg);
    void clear();

    // Widest run of unseen 1° bins, degrees (360 before any sample).
    double max_gap_deg() const;
    // Net turned, degrees (either direction).
    double turned_deg() const { return std::abs(turned_); }
    // Fraction of the 1° bins seen.
    double fraction() const { return double(seen_.count()) / 360.0; }
    bool covered() const { return turned_deg() >= kFullTurnDeg - 1.0 && max_gap_deg() <= kMaxGapDeg; }
    // Whether the 1° bin of a heading has been seen (for progress displays).
    bool seen(int bin_deg) const { return seen_[((bin_deg % 360) + 360) % 360]; }

private:
    std::bitset<360> seen_;
    double last_ = 0.0;
    bool have_last_ = false;
    double turned_ = 0.0;   // signed sum of the steps
};

}  // namespace magcal
