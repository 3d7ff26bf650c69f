#pragma once
// One platform heading from several calibrated magnetometers, robust to a bad sensor.
//
// Per sample: every healthy sensor's calibrated vector goes to the platform frame,
//   v_i = alignment_i · mounting_i · h_i,    Σ_i = R_i Σ_h,i R_iᵀ   (uncertainty.hpp),
// and the consensus vector m is an M-estimate of location (Huber with hard rejection, IRLS):
//   s_i² = tr Σ_i + agreement_floor_uT²       (expected scatter of v_i about the truth)
//   z_i  = |v_i − m| / (s_i · c),  c = max(1, median_i(z_i) / 0.888)   (0.888: median of √(χ²₃/3))
//   w_i  = 1 (z ≤ k),  k/z (k < z ≤ reject),  0 (z > reject);   m = Σ (w_i/s_i²) v_i / Σ (w_i/s_i²)
// started from the coordinate-wise median, so one sensor, however wrong, cannot move m more than a
// Huber-bounded amount, and none once it is rejected. The heading is heading.hpp's of m.
//
// Uncertainty (uncertainty.md §3): with normalised weights a_i, Σ_m = Σ a_i² Σ_i (independent sensors),
// σ_model = √(J Σ_m Jᵀ). The inter-sensor spread gives σ_spread = weighted std of the used sensors'
// headings / √K_eff; we report √max(σ_model², σ_spread²) when K ≥ 3 so a misalignment the model does
// not know is not hidden. A disturbance common to all sensors is not reduced by averaging and is not in σ.
// A used sensor whose σ̂ is not known (0: uncertainty.hpp, accuracy_known) makes σ_model and σ NaN (the
// spread is still reported): its heading is as good as its unknown calibration, never "0°".
// Tilt compensation adds the gravity vector's error: with gravity_sigma_deg = σ_g (per axis, the
// accelerometer's tilt accuracy), σ_tilt² = Σ_{a = x, y} (∂ψ/∂θ_a · σ_g)², θ_a a small rotation of g about
// the platform's axis a (central differences), and σ_model² gains σ_tilt². Near the magnetic poles this
// term dominates: ∂ψ/∂θ grows like tan I.
//
// Excluded sensors (SensorReading::excluded, e.g. `inconsistent` by consistency.hpp) get w_i = 0 from the
// start: not in the median, not in the mean; no voting sensor left → no heading.
// Disturbance (disturbance.hpp) per sensor; the outlier flag is w_i = 0. Scope: external when the
// consensus fails the norm/dip tests or more than external_fraction of the used sensors are flagged;
// local when only some sensors are flagged.
#include <span>
#include <vector>

#include "common/types.hpp"
#include "heading/disturbance.hpp"
#include "heading/uncertainty.hpp"
#include "model/calibration.hpp"

namespace magcal {

struct ArraySensor {
    Calibration calibration;
    CalibrationQuality quality;
    Mat3 mounting = Mat3::Identity();    // sensor -> platform (config)
    Mat3 alignment = Mat3::Identity();   // platform-frame correction on top (alignment.hpp)
    Mat3 to_platform() const { return alignment * mounting; }
};

struct SensorReading {
    Vec3 field_sensor_uT = Vec3::Zero();   // calibrated (Calibration::apply), sensor frame
    bool healthy = true;                   // false: faulted/uncalibrated/overflow, not used at all
    bool excluded = false;                 // healthy but left out of the consensus (run-time consistency,
                                           // consistency.hpp): computed and reported, never voting
};

struct ArrayOptions {
    double huber_k = 2.0;
    double reject_z = 6.0;
    double agreement_floor_uT = 0.3;   // residual calibration/alignment mismatch between sensors
    int max_iterations = 20;
    double gravity_sigma_deg = 0.0;    // 1-σ tilt error of the caller's gravity vector, per axis
    double external_fraction = 0.5;
    DisturbanceOptions disturbance;
};

struct SensorHeadingResult {
    bool used = false;                  // healthy, not excluded and not rejected
    bool excluded = false;              // SensorReading::excluded was set
    double weight = 0.0;                // normalised a_i (0 when not used)
    Vec3 field_platform_uT = Vec3::Zero();
    Mat3 covariance_platform = Mat3::Zero();   // Σ_i (µT²), the input of consistency.hpp
    double heading_deg = kNaN;          // this sensor alone, magnetic
    double sigma_deg = kNaN;            // its 1-σ
    double disagreement_deg = kNaN;     // wrap_180(heading_i − array heading)
    double residual_uT = kNaN;          // |v_i − m|
    double z = kNaN;                    // normalised residual (see above)
    SensorDisturbance disturbance;
};

struct ArrayHeading {
    bool valid = false;                 // a finite heading from at least one sensor
    bool reference_valid = false;       // FieldReference::valid (false near the poles / outside the model)
    double magnetic_deg = kNaN;         // [0, 360), heading.hpp convention
    double true_deg = kNaN;             // magnetic + reference declination
    double sigma_deg = kNaN;            // 1-σ, see above
    double sigma_model_deg = kNaN;
    double sigma_spread_deg = kNaN;     // NaN with fewer than 3 sensors
    double sigma_tilt_deg = 0.0;        // the gravity error's part of sigma_model_deg (0 when level)
    Vec3 field_platform_uT = Vec3::Zero();   // consensus m
    int sensors_used = 0;
    bool tilt_compensated = false;
    SensorDisturbance disturbance;      // of the consensus
    DisturbanceScope scope = DisturbanceScope::none;
    std::vector<SensorHeadingResult> sensors;   // one per configured sensor, same order
};

class ArrayHeadingEstimator {
public:
    ArrayHeadingEstimator(std::vector<ArraySensor> sensors, FieldReference reference, ArrayOptions options = {});

    std::size_t size() const { return sensors_.size(); }
    const ArraySensor& sensor(std::size_t i) const { return sensors_[i]; }
    void set_sensor(std::size_t i, ArraySensor s);      // e.g. a new calibration or alignment
    void set_reference(const FieldReference& r) { reference_ = r; }
    const FieldReference& reference() const { return reference_; }

    // readings.size() must equal size(); gravity_platform nullptr = level platform (frames.hpp).
    // No allocation once `out` has held a result for this many sensors.
    void estimate(std::span<const SensorReading> readings, const Vec3* gravity_platform, ArrayHeading& out);
    ArrayHeading estimate(std::span<const SensorReading> readings, const Vec3* gravity_platform = nullptr);

private:
    std::vector<ArraySensor> sensors_;
    std::vector<std::optional<ParamCovariance>> covariance_;   // effective_covariance per sensor
    FieldReference reference_;
    ArrayOptions options_;
    std::vector<Mat3> sigma_;        // scratch: Σ_i platform
    std::vector<double> scale2_;     // scratch: s_i²
    std::vector<double> w_;          // scratch: Huber weights
    std::vector<double> scratch_;    // scratch: medians
    std::vector<char> healthy_;      // scratch: reading usable
};

}  // namespace magcal
