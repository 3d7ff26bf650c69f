#pragma once
// A robust start for the ALS fit: find the consistent majority of the samples before any least-squares
// step can be pulled away by the rest (a second hard-iron state, gross spikes).
//
// Least median of squares (LMedS) over minimal subsets: 9 samples determine a quadric βᵀz(y) = 0
// (als.md §1.2, the null vector of their 9×10 design matrix); a candidate that is an ellipsoid of
// plausible shape (axis ratio ≤ 4, the bounds of implausible_scale) is scored by the median of
// |r|, r = √((y − c)ᵀE(y − c)) − 1 (the relative radial residual), over a bounded, evenly strided
// subsample. At least min_trials candidates are drawn: 120 hold a clean 9-subset with 99.99 %
// confidence up to 25 % contamination (1 − (1 − 0.75⁹)¹²⁰; beyond 25 % the verdict is rejected
// anyway), more when RANSAC's stopping rule asks for them at the inlier fraction seen. The best candidate then goes through C-steps of least trimmed squares (OLS ellipsoid of the
// half of all samples closest to the current one, while that lowers the median |r|), and the inliers
// are |r| ≤ k·1.4826·median|r|.
// Deterministic: a fixed-seed SplitMix64 generator, so results are reproducible across runs and platforms.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "common/result.hpp"
#include "common/types.hpp"
#include "fit/ellipsoid_fit.hpp"

namespace magcal {

struct RobustStartOptions {
    int subsample = 1000;         // samples the candidates are scored on
    int min_trials = 120;
    int max_trials = 300;
    double confidence = 0.999;    // adaptive stop: P(at least one all-inlier subset)
    double inlier_sigmas = 4.0;   // k of the inlier gate, in robust σ of r
    int refinements = 4;          // C-steps after the LMedS candidate
    std::uint64_t seed = 0x5eed'0f'a15ULL;
};

struct RobustStart {
    bool found = false;           // false: no plausible ellipsoid among the candidates (inlier is empty)
    Vec3 centre_uT = Vec3::Zero();
    Mat3 shape = Mat3::Identity();  // E_x: (x − c)ᵀE_x(x − c) = 1
    double residual_sigma = 0.0;  // robust σ of r (relative to the radius) at the last step
    std::vector<char> inlier;     // one flag per sample
    std::int64_t inliers = 0;
    int trials = 0;               // candidates drawn
};

// Relative radial residual of x under (c, E): √((x − c)ᵀE(x − c)) − 1.
inline double relative_radial_residual(const Vec3& x, const Vec3& centre, const Mat3& shape) {
    const Vec3 d = x - centre;
    return std::sqrt(std::max(0.0, d.dot(shape * d))) - 1.0;
}

RobustStart robust_start(std::span<const Vec3> raw_uT, const RobustStartOptions& options = {});

// robust_start, then fit_ellipsoid on its inliers (no further outlier rounds): for the daemon's live
// refit when the plain fit of a sweep is not an ellipsoid. Error "not_an_ellipsoid" when no subset is.
Result<EllipsoidFit> fit_ellipsoid_robust(std::span<const Vec3> raw_uT, FitMethod method,
                                          std::optional<double> field_norm_uT,
                                          const RobustStartOptions& options = {});

}  // namespace magcal
