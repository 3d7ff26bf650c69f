#pragma once
// Streaming sufficient statistics of the ALS fit: the 35 raw moments S(a,b,c), a+b+c ≤ 4, of the
// normalised samples y = (x − centre)/scale (als.md §2 and §3.3). add()/remove() are O(1), allocate
// nothing, and make sliding windows and outlier removal possible by subtraction.
//
// Any fixed provisional centre and scale give the same ALS result (als.md §2); they only affect the
// rounding of the sums. Good choices: the previous calibration's b and Hm, or the first sample and
// ~50 µT. fit_ellipsoid() re-expresses the moments about the data's own mean and RMS radius exactly
// (recentred()) before it solves anything, so a poor provisional choice costs digits, not correctness.
// Sliding windows: each add/remove pair leaves a rounding residue of ~1e-16 of the sums; after millions
// of pairs, rebuild the window from its samples.
// The first and second moments (mean, covariance C, needed for the ALS root bracket λ_min(C),
// als.md §3.4 fact 3) are part of the 35 sums.
#include <cstdint>

#include "common/types.hpp"
#include "fit/moments.hpp"

namespace magcal {

class MomentAccumulator {
public:
    // centre_uT and scale_uT (> 0) fix the normalisation y = (x − centre)/scale for this accumulator's life.
    explicit MomentAccumulator(const Vec3& centre_uT = Vec3::Zero(), double scale_uT = 50.0);

    // Adds one raw sample (µT). Returns false, and adds nothing, when any component is NaN or infinite.
    bool add(const Vec3& raw_uT) { return accumulate(raw_uT, 1.0); }
    // Removes a sample that was added before (the caller guarantees it was). Same finiteness rule.
    bool remove(const Vec3& raw_uT) { return accumulate(raw_uT, -1.0); }
    // Merges another accumulator. Its centre/scale may differ: its moments are re-expressed exactly first.
    MomentAccumulator& operator+=(const MomentAccumulator& other);
    // Removes the samples of another accumulator that holds a subset of this one's (prefix sums of a
    // time-ordered stream: segment = prefix(end) − prefix(begin)).
    MomentAccumulator& operator-=(const MomentAccumulator& other);
    void clear();

    std::int64_t count() const { return count_; }
    const Vec3& centre_uT() const { return centre_; }
    double scale_uT() const { return scale_; }
    // S(a,b,c) of y = (x − centre)/scale.
    double moment(int a, int b, int c) const { return sums_[moment_index(a, b, c)]; }
    const MomentSums& sums() const { return sums_; }

    // Mean and covariance C = (1/N)Σ(x − x̄)(x − x̄)ᵀ of the raw samples, in µT and µT².
    Vec3 mean_uT() const;
    Mat3 covariance_uT2() const;

    // The same samples' moments about another centre and scale (exact binomial re-expansion, O(1)).
    MomentAccumulator recentred(const Vec3& centre_uT, double scale_uT) const;

private:
    bool accumulate(const Vec3& raw_uT, double weight);

    Vec3 centre_;
    double scale_;
    double inv_scale_;
    std::int64_t count_ = 0;
    MomentSums sums_{};
};

}  // namespace magcal
