#pragma once
// Run-time consistency across the array: which sensor disagrees with the others, every cycle.
//
// INPUT per sensor and cycle: its calibrated platform-frame vector v_i and covariance Σ_i
// (uncertainty.md §3: Σ_i = R_i (G C Gᵀ + σ̂² P Pᵀ) R_iᵀ, what ArrayHeadingEstimator reports as
// SensorHeadingResult::covariance_platform).
//
// CONSENSUS (an M-estimate of location, Huber 1964, by IRLS), as array_heading.hpp's:
//   s_i² = tr Σ_i + floor²,   z_i = |v_i − m| / (s_i·c),  c = max(1, median z / 0.888)
//   w_i  = 1 (z ≤ k),  k/z (k < z ≤ reject),  0 (z > reject);   a_i = w_i / s_i²;   m = Σ a_i v_i / Σ a_i
// started from the coordinate-wise median, a fixed small number of iterations.
// THE OTHERS' CONSENSUS of sensor i (leave-one-out with the weights of the full fit held fixed):
//   m₋ᵢ = (Σ_j a_j v_j − a_i v_i) / (Σ_j a_j − a_i),   Σ_m₋ᵢ = Σ_{j≠i} a_j² Σ_j / (Σ_{j≠i} a_j)²
// so a sensor is never compared with itself, and the cost is O(n) per cycle.
// DISAGREEMENT: angle θ_i = ∠(v_i, m₋ᵢ) in degrees, length ℓ_i = |v_i| − |m₋ᵢ| in µT.
// THRESHOLDS from the difference d = v_i − m₋ᵢ, Σ_d = Σ_i + Σ_m₋ᵢ + floor²·I, u = m₋ᵢ/|m₋ᵢ|:
//   ℓ limit = k_σ·√(uᵀΣ_d u) + length_margin_uT
//   θ limit = k_σ·√(tr Σ_d − uᵀΣ_d u)/|m₋ᵢ| (rad → deg) + angle_margin_deg
// (the along-field and across-field parts of Σ_d; k_σ = 5 makes a per-sample false alarm rare).
// STATE per sensor: beyond a limit for trip_s of consecutive cycle time → inconsistent; within both
// limits for clear_s of consecutive cycle time → ok. Cycles with fewer than min_sensors valid sensors
// judge nobody (two sensors cannot tell which one is wrong): counters and state are held.
//
// USE, once per acquisition cycle (tests/heading/test_consistency.cpp LocalDisturbanceOfOneOfSixSensors):
//   readings[i].excluded = monitor.result().inconsistent(i);      // the states of the previous cycle
//   estimator.estimate(readings, gravity, heading);                // leaves them out of the consensus
//   inputs[i] = {heading.sensors[i].field_platform_uT, heading.sensors[i].covariance_platform,
//                readings[i].healthy && heading.sensors[i].field_platform_uT.allFinite()};
//   monitor.update(inputs, cycle period);
// The one-cycle lag is harmless: the array heading's own Huber weights already reject a grossly wrong
// sensor in the cycles before it is declared inconsistent.
// Fixed capacity (kMaxConsistencySensors), nothing allocated per cycle.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "common/types.hpp"
#include "heading/heading.hpp"

namespace magcal {

inline constexpr std::size_t kMaxConsistencySensors = 16;

enum class ConsistencyState : std::uint8_t {
    unknown,        // not judged yet (no valid sample, or never enough sensors)
    ok,
    inconsistent,   // disagrees with the others: leave it out of the array heading
};
const char* to_string(ConsistencyState s);

struct ConsistencyOptions {
    double huber_k = 2.0;
    double reject_z = 6.0;
    int iterations = 4;
    double floor_uT = 0.3;            // residual calibration/alignment mismatch between sensors
    double sigmas = 5.0;              // k_σ
    double angle_margin_deg = 1.0;    // what the noise model does not hold (alignment residuals)
    double length_margin_uT = 1.0;
    double trip_s = 1.0;              // persistently beyond a limit this long → inconsistent
    double clear_s = 3.0;             // persistently within both limits this long → ok
    int min_sensors = 3;
};

struct ConsistencyInput {
    Vec3 field_platform_uT = Vec3::Zero();
    Mat3 covariance_platform = Mat3::Zero();   // Σ_i, µT²
    bool valid = false;                        // false: no sample this cycle (faulted, uncalibrated)
};

struct SensorConsistency {
    ConsistencyState state = ConsistencyState::unknown;
    double angle_deg = kNaN;          // θ_i against the others' consensus; NaN when unknown
    double length_uT = kNaN;          // ℓ_i
    double angle_limit_deg = kNaN;
    double length_limit_uT = kNaN;
    bool beyond = false;              // this cycle beyond a limit
    double beyond_s = 0.0;            // consecutive time beyond
    double within_s = 0.0;            // consecutive time within
    double weight = 0.0;              // a_i / Σa (0: rejected by the consensus this cycle)
};

struct ConsistencyResult {
    std::size_t size = 0;
    int valid_sensors = 0;
    Vec3 consensus_uT = Vec3::Constant(kNaN);
    std::array<SensorConsistency, kMaxConsistencySensors> sensors{};
    bool inconsistent(std::size_t i) const { return sensors[i].state == ConsistencyState::inconsistent; }
};

class ConsistencyMonitor {
public:
    // n ≤ kMaxConsistencySensors (clamped).
    explicit ConsistencyMonitor(std::size_t n, ConsistencyOptions options = {});

    std::size_t size() const { return n_; }
    const ConsistencyOptions& options() const { return options_; }
    // One cycle. in.size() must be size() (otherwise nothing changes and false is returned);
    // dt_s: time since the previous cycle (the sample period). The result is kept (result()).
    bool update(std::span<const ConsistencyInput> in, double dt_s);
    const ConsistencyResult& result() const { return result_; }
    // Forget sensor i's history (e.g. a new calibration or mounting): back to unknown.
    void reset(std::size_t i);

private:
    std::size_t n_;
    ConsistencyOptions options_;
    ConsistencyResult result_;
    std::array<double, kMaxConsistencySensors> scale2_{};
    std::array<double, kMaxConsistencySensors> a_{};
    std::array<double, kMaxConsistencySensors> buf_{};
};

}  // namespace magcal
