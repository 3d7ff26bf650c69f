#pragma once
// In-use monitoring of a calibration in force, and learning of a new hard iron from ordinary motion.
//
// Input: calibrated samples h = A⁻¹(x − b) (µT, sensor frame) of the calibration in force. If the hard
// iron has since moved by Δb, h = A⁻¹(x − b − Δb) + A⁻¹Δb: the calibrated samples lie on a sphere of
// radius Hm about c = A⁻¹Δb instead of the origin. The monitor keeps exponentially forgotten moments of
// h (time constant tau: Σw, Σw², Σw h, Σw hhᵀ, Σw |h|² h, Σw |h|², Σw |h|⁴: 16 numbers, O(1) per
// sample, no allocation) and from them fits the sphere's centre by linear least squares:
//     |h|² = 2 h·c + k      ⇒   Cov(h) c = ½ Cov(h, |h|²),
// noise-corrected (E[Cov(h)] gains Σe = σ̂²A⁻¹A⁻ᵀ, E[Cov(h,|h|²)] gains 2Σe·mean(h)). k is left free so
// that a change of the local field norm (another place) is not taken for hard iron; Hm scales the
// residual: e = (|h|² − 2h·c − k)/(2Hm) ≈ ‖h − c‖ − radius, whose RMS is the window's noise σ̂_w.
// Uncertainty: Cov(ĉ) = Hm²σ²(n_eff·Cov(h))⁻¹ (σ = max(σ̂ of the calibration, σ̂_w), n_eff = (Σw)²/Σw²;
// a full sphere gives 3σ²/n_eff per axis, the Cramér–Rao value of uncertainty.md §1), plus the
// calibration's own bias covariance mapped to h (A⁻¹ C_b A⁻ᵀ).
// Coverage: an eigen-direction of Cov(h) is judged when its spread is ≥ min_spread·Hm² and ĉ's standard
// deviation along it is below σ̂ (the window knows the centre better than one sample does). Three
// directions: the full centre; two (a level vehicle turning: the samples lie on a horizontal circle):
// only the part of c in that plane, the normal part is taken as unchanged (plane_only); fewer: unknown.
// Drift test: d² = ĉᵀ(Cov(ĉ) + A⁻¹C_bA⁻ᵀ)⁻¹ĉ over the judged directions against the χ² quantile of
// false_alarm_probability (per independent window, ~tau); `drifting` when it holds for persist_s. Then
// the summaries restart (the new state is learned from its own samples, not a mixture that would take
// ~10 tau to forget the old one), and drifting holds until a judged window finds no significant change.
// Learning is "good" when the change is significant (the same test) and the window is consistent with
// one sphere (σ̂_w ≤ sigma_ratio·σ̂ of the calibration).
//
// The daemon (per sensor): construct with the calibration in force (reset() when another one is put in
// force), add() every calibrated sample (NaN/inf and sample-and-hold repeats are skipped), update(dt)
// once a second: Health, drift_uT() and learn() are then current. With learn = "apply": when health()
// is drifting and learn().good(), the new bias is b + learn().drift_uT.
#include <cstdint>

#include "common/types.hpp"

namespace magcal {

enum class MonitorHealth { ok, drifting, unknown };
const char* to_string(MonitorHealth h);  // "ok" | "drifting" | "unknown" (Sensor1.Health's values)

struct MonitorCalibration {
    Mat3 correction = Mat3::Identity();            // A⁻¹ of the calibration in force
    double field_norm_uT = 50.0;                   // Hm it is scaled to
    double sigma_uT = 0.4;                         // its σ̂ (the sensor's noise)
    Mat3 bias_covariance_uT2 = Mat3::Zero();       // its bias covariance (Cramér–Rao block b, raw frame)
};

struct MonitorOptions {
    double rate_hz = 50.0;                  // samples per second given to add()
    double tau_s = 30.0;                    // forgetting time constant of the summaries
    double false_alarm_probability = 1e-6; // per independent window of the drift test
    double persist_s = 10.0;                // the test must hold this long for drifting
    double min_spread = 0.01;               // judged direction: Cov(h) eigenvalue ≥ this × Hm²
    double min_effective_samples = 100.0;   // n_eff below this: unknown
    double sigma_ratio = 1.5;               // consistency: σ̂_w ≤ this × σ̂ of the calibration
};

// A hard-iron estimate from the window (learn()).
struct LearnedHardIron {
    bool determined = false;      // false: not enough directions (then the rest is NaN)
    bool plane_only = false;      // only the part in the plane of coverage (normal: its normal)
    Vec3 normal = Vec3::Zero();   // plane_only: the unit normal of the covered plane (sensor frame)
    int judged_directions = 0;    // 0..3
    Vec3 centre_uT;               // c in the calibrated frame
    Vec3 drift_uT;                // Δb = A·c, raw sensor frame: the new bias is b + drift_uT
    Mat3 covariance_uT2;          // of drift_uT (raw frame, incl. the calibration's own)
    double chi2 = 0;              // d² of the drift test
    double chi2_limit = 0;        // its limit (χ² quantile, judged_directions degrees of freedom)
    double residual_sigma_uT;     // σ̂_w: RMS of the window's residual about the fitted sphere
    double radius_uT;             // the fitted sphere's radius (≈ Hm unless the local field changed)
    double effective_samples = 0; // n_eff = (Σw)²/Σw²
    bool significant = false;     // chi2 > chi2_limit
    bool consistent = false;      // residual_sigma_uT ≤ sigma_ratio × σ̂ of the calibration
    bool good() const { return determined && significant && consistent; }
    LearnedHardIron();
};

class InUseMonitor {
public:
    explicit InUseMonitor(const MonitorCalibration& cal, const MonitorOptions& options = {});
    // A new calibration in force: forgets everything.
    void reset(const MonitorCalibration& cal);
    // One calibrated sample (µT, sensor frame). O(1), no allocation.
    void add(const Vec3& h_uT) noexcept;
    // Once a second (dt_s: the time since the last call): re-runs the test and the persistence.
    MonitorHealth update(double dt_s);

    MonitorHealth health() const { return health_; }
    Vec3 drift_uT() const;                 // Sensor1.Drift: NaN×3 when unknown
    // As of the last update(); while drifting and the restarted window is not yet judged, the last
    // judged estimate (the one that raised drifting).
    const LearnedHardIron& learned() const { return last_; }
    LearnedHardIron learn() const;         // from the summaries now
    double effective_samples() const;

private:
    void clear_summaries();

    MonitorCalibration cal_;
    MonitorOptions o_;
    Mat3 a_;                // A = (A⁻¹)⁻¹
    Mat3 noise_cov_;        // Σe = σ̂²A⁻¹A⁻ᵀ
    Mat3 cal_cov_h_;        // A⁻¹C_bA⁻ᵀ
    double decay_ = 1.0;
    double chi2_limits_[4] = {0, 0, 0, 0};  // by degrees of freedom
    // Forgotten sums.
    double w_ = 0, w2_ = 0, sq_ = 0, sq2_ = 0;
    Vec3 s1_ = Vec3::Zero(), s3_ = Vec3::Zero();
    Mat3 s2_ = Mat3::Zero();
    Vec3 last_h_;
    bool have_last_ = false;
    double significant_for_s_ = 0;
    MonitorHealth health_ = MonitorHealth::unknown;
    LearnedHardIron last_;
};

}  // namespace magcal
