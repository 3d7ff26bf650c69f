#pragma once
// The calibration of one magnetometer: raw = A·h + b + ε (paper eq. 8), corrected by
// h = A⁻¹(raw − b) (paper eq. 11/28 without the unknown ε). A⁻¹ is the symmetric positive-definite
// root of Q = (AAᵀ)⁻¹ (als.md §4.1), so only the symmetric polar factor of A is represented (als.md §4.3).
#include "common/types.hpp"

namespace magcal {

struct Calibration {
    Mat3 correction = Mat3::Identity();  // A⁻¹, symmetric positive definite
    Vec3 bias_uT = Vec3::Zero();         // b, µT, sensor frame
    double field_norm_uT = 0.0;          // Hm the fit was scaled to
    double sigma_uT = 0.0;               // σ̂, per-axis raw noise estimate

    // h = A⁻¹(raw − b), µT, sensor frame.
    Vec3 apply(const Vec3& raw_uT) const { return correction * (raw_uT - bias_uT); }
    // A = (A⁻¹)⁻¹, the distortion the fit attributes to the sensor.
    Mat3 distortion() const { return correction.inverse(); }

    static Calibration identity(double field_norm_uT = 0.0) {
        Calibration c;
        c.field_norm_uT = field_norm_uT;
        return c;
    }
};

}  // namespace magcal
