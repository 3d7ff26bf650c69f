#pragma once
// Step changes of the distortion within a time-ordered stream (a magnet put on and taken off again, a
// car door closed): segmentation by likelihood ratio on the ALS noise estimate.
//
// For Gaussian noise about one ellipsoid the profile log-likelihood of N samples is −(N/2)·log σ̂², so
// the best two-state model of a segment [a, b) minimises n₁·log σ̂₁² + n₂·log σ̂₂², σ̂ the ALS noise
// estimate of each state (als.md §4.4). One state is x[i, j), the other the rest: j = b (or i = a) is a
// single step, a ≤ i < j ≤ b an interval (the magnet case: a single split cannot separate it, each
// side of any one split still mixes two states). O(1) per candidate from prefix moments
// (inner = prefix(j) − prefix(i), other = total − inner); all pairs of a grid are tried, then each
// boundary is refined on a finer grid around it, twice.
// The best candidate is a state change when all of these hold:
//  * effect size: one ellipsoid over both states scatters more than each state about its own:
//    σ̂ > sigma_ratio·max(pooled σ̂, expected noise). A hard-iron step |Δb| adds ≈ f(1−f)|Δb|²/3 to the
//    joint variance (f: one state's fraction), so 1.5 ⇔ a step of ≈ 4σ at f = ½;
//  * significance: the likelihood ratio N·log(σ̂²/pooled²) exceeds a BIC penalty, (9 + boundaries)·log N,
//    N counted in distinct samples (sample-and-hold repeats carry no new noise);
//  * each state's ellipsoid misfits the other's samples: their mean square of ‖A⁻¹(x − b)‖ − Hm exceeds
//    sigma_ratio²·(their own σ̂² + the variance the model's Cramér–Rao covariance predicts there);
//  * each state supports a usable fit: ALS without fallback, conditioning ≥ conditioning_min, and its
//    calibrated directions cover ≥ coverage_min of the sphere (the calibrator's fatal poor_coverage
//    limit). A part on an arc fits itself too well (nine parameters absorb the model's errors) and
//    extrapolates badly, so its small σ̂ and large cross misfit are no evidence of a change; real
//    one-state recordings with poor coverage split without this rule.
// Each side must hold at least min_segment samples and min_fraction of all. Segments are split again
// until none splits or max_segments are found.
// Cost: one pass of moment additions per level plus ~grid² ALS fits (~25 µs each) per tested segment
// (~25 ms for 15 000 samples), and three O(N) passes for the best candidate.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "common/types.hpp"

namespace magcal {

struct StateSegment {
    std::size_t begin = 0, end = 0;  // [begin, end) of the samples given
    double sigma_uT = 0.0;           // ALS σ̂ of the segment alone
};

struct StateChangeOptions {
    double sigma_ratio = 1.5;              // σ̂ of the joint fit over the larger of pooled σ̂ and expected noise
    std::int64_t min_segment = 100;        // samples per segment (the calibrator's min_samples)
    double min_fraction = 0.05;            // of all samples, per segment
    int max_segments = 4;
    std::optional<double> expected_noise_uT;
    double conditioning_min = 1e-4;        // a side must fit at least this well (λ2/λmax of Ψ(ŝ))
    double coverage_min = 0.4;             // a side must cover this fraction of directions (the fatal poor_coverage)
    int grid = 30;                         // boundary candidates per search level (pairs of them: ~grid²/2 fits)
};

// The consistent segments of time-ordered samples, in order; one segment [0, N) when there is no change.
std::vector<StateSegment> find_state_segments(std::span<const Vec3> samples, const StateChangeOptions& options = {});

}  // namespace magcal
