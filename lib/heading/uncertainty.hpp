#pragma once
// 1-σ heading uncertainty from the calibration's covariance and the sample noise (uncertainty.md §3).
//
// Calibrated field h = P(x − b), P = correction A⁻¹ (symmetric), raw x. Parameters, in this order:
//   θ = (p11, p12, p22, p13, p23, p33, b1, b2, b3)            (uncertainty.md §1)
// Covariance of h in the sensor frame:
//   Σ_h = G C Gᵀ + σ̂² P Pᵀ,   G = ∂h/∂θ: columns E_k (x − b) for the six p_k, −P for b
//   (E_k: symmetric unit matrix of entry k, two 1s off the diagonal); x − b = P⁻¹ h.
// In the platform frame Σ_p = R Σ_h Rᵀ (R = alignment · mounting), and var ψ = J Σ_p Jᵀ (heading.hpp).
// The first term is the calibration's error (common to every sample of that sensor), the second this
// sample's noise. Gravity errors (tilt compensation) are not included.
//
// σ̂ = 0 is "not known" (ImportCalibration's and the calibration file's contract: an import without σ̂),
// never a noise-free sensor: no real fit gives exactly 0. Such a calibration's heading uncertainty is
// unknown (NaN): Σ_h's noise term is then 0, which would promise a perfect heading (accuracy_known).
#include <Eigen/Core>
#include <optional>

#include "common/types.hpp"
#include "model/calibration.hpp"

namespace magcal {

using ParamCovariance = Eigen::Matrix<double, 9, 9>;   // order θ above, units µT² and (dimensionless)·µT

// What the heading code knows about the quality of one sensor's calibration.
struct CalibrationQuality {
    // Cramér–Rao covariance of θ from the fit (uncertainty.md §1), if the fit provides it.
    std::optional<ParamCovariance> covariance;
    // Samples the fit used; with no covariance, a full-sphere approximation at this N is used.
    int samples = 0;
};

// Whether a heading through this calibration has a known uncertainty: its σ̂ is known (> 0, finite).
// Without it neither the sample noise nor, lacking the fit's covariance, the calibration's own error is
// known; the covariance alone does not give the per-sample noise.
bool accuracy_known(const Calibration& cal);

// Covariance of θ for N samples uniform on the full sphere with P ≈ I (uncertainty.md §1 sanity check,
// derived from the sphere moments E[u_i²] = 1/3, E[u_i⁴] = 1/5, E[u_i²u_j²] = 1/15):
//   C_b = 3σ²/N · I;  C_pdiag = 15 σ²/(N Hm²) · (½ I − ⅒ 11ᵀ);  C_pkl (k≠l) = (15/4) σ²/(N Hm²); no cross terms.
// Its summaries are RMS_b = 3σ/√N and RMS_P = √13.5·σ/(Hm√N). A real sweep covers less than the full sphere,
// so this is an optimistic lower bound; prefer the fit's own covariance.
ParamCovariance full_sphere_covariance(double sigma_uT, int samples, double field_norm_uT);

// The covariance actually used: the fit's if given, else full_sphere_covariance at quality.samples,
// else nullopt (calibration term unknown, only sample noise counts).
std::optional<ParamCovariance> effective_covariance(const Calibration& cal, const CalibrationQuality& quality);

// Σ_h (sensor frame, µT²) of one calibrated sample h_sensor, split into its two terms. With σ̂ unknown (0)
// the noise term is 0: finite for the array's weights and checks, but no uncertainty (accuracy_known).
struct FieldCovariance {
    Mat3 calibration = Mat3::Zero();   // G C Gᵀ
    Mat3 noise = Mat3::Zero();         // σ̂² P Pᵀ
    Mat3 total() const { return calibration + noise; }
};
FieldCovariance field_covariance(const Calibration& cal, const std::optional<ParamCovariance>& covariance,
                                 const Vec3& h_sensor_uT);

// 1-σ heading uncertainty in degrees of one platform-frame vector with platform covariance sigma_platform.
// gravity_platform nullptr = level. NaN when the heading is undefined.
double heading_sigma_deg(const Vec3& h_platform_uT, const Mat3& sigma_platform, const Vec3* gravity_platform);

}  // namespace magcal
