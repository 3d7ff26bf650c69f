#pragma once
// Step changes of the distortion within a time-ordered stream (a magnet taken off, a car door closed):
// binary segmentation with a two-segment likelihood ratio on the ALS noise estimate.
//
// For Gaussian noise about one ellipsoid the profile log-likelihood of N samples is −(N/2)·log σ̂², so
// the best split k of a segment maximises −[k·log σ̂₁² + (N−k)·log σ̂₂²], σ̂ the ALS noise estimate of
// each side (als.md §4.4; O(1) per side from prefix moments: side = prefix(k) − prefix(begin)). The
// split is searched on a grid of the segment, then refined on a finer grid around the best point.
// It is a state change when one ellipsoid over both sides scatters much more than the sides do about
// their own: σ̂ > sigma_ratio·max(pooled σ̂ of the sides, expected noise). One state's σ̂ is the sensor's
// noise, whatever the geometry; a mixture's is that plus the spread of the two ellipsoids. Each side must
// hold at least min_segment samples and min_fraction of all, and support a usable ALS fit (a fit that
// fails, falls back to OLS or is worse conditioned than the fatal ill_conditioned limit is not a
// consistent segment). Segments are split again until none splits or max_segments are found.
// Cost: one pass of moment additions per level, plus ~100 ALS fits (~25 µs each) per tested segment.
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
    int grid = 40;                         // split candidates per search level
};

// The consistent segments of time-ordered samples, in order; one segment [0, N) when there is no change.
std::vector<StateSegment> find_state_segments(std::span<const Vec3> samples, const StateChangeOptions& options = {});

}  // namespace magcal
