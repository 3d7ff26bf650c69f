#pragma once
// Temperature compensation of the hard-iron bias: b(T) = b(T₀) + c·(T − T₀), c per axis in µT/°C.
//
// FIT (fit_temperature_coefficients): from calibrations i made at temperatures T_i (sweeps or learned),
// each axis a separately, weighted least squares of the straight line b_i,a = β_a + c_a·(T_i − T₀):
//   T₀ = Σ w_i T_i / Σ w_i   (the weighted mean: β and c are then uncorrelated, β = b(T₀))
//   c_a = Σ w_i (T_i − T₀)(b_i,a − b̄_a) / Σ w_i (T_i − T₀)²,     β_a = b̄_a = Σ w_i b_i,a / Σ w_i
//   var c_a = 1 / Σ w_i (T_i − T₀)²            with w_i = 1/σ_i² (each calibration's bias uncertainty,
//                                                uncertainty.md §1: RMS_b/√3 per axis), or, without σ_i
//                                                and with ≥ 3 points, s_a² / Σ (T_i − T₀)², s_a² = RSS_a/(n − 2).
// It needs ≥ 2 calibrations spanning ≥ min_span_c (10 °C): below that, a bias error of 0.05 µT already
// makes c uncertain by more than 0.007 µT/°C, and extrapolating 20 °C turns that into 0.14 µT.
// Only the bias follows the temperature here (the chips' scale tempcos, ~0.1 %/°C at most, are left to
// the soft-iron matrix of the newest calibration).
#include <limits>
#include <span>
#include <string>

#include "common/types.hpp"
#include "model/calibration.hpp"

namespace magcal {

struct TemperaturePoint {
    double temperature_c = 0.0;
    Vec3 bias_uT = Vec3::Zero();     // the calibration's b at that temperature
    double bias_sigma_uT = 0.0;      // 1-σ per axis of that b (0: unknown, equal weights)
};

struct TemperatureOptions {
    double min_span_c = 10.0;
};

struct TemperatureFit {
    bool determined = false;
    Vec3 coefficient_uT_per_c = Vec3::Zero();   // c
    Vec3 coefficient_sigma = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());   // NaN: unknown
    double t0_c = std::numeric_limits<double>::quiet_NaN();   // T₀
    Vec3 bias_t0_uT = Vec3::Zero();            // b(T₀)
    double span_c = 0.0;                       // max T − min T
    int points = 0;
    std::string message;

    Vec3 bias_at(double t_c) const { return bias_t0_uT + coefficient_uT_per_c * (t_c - t0_c); }
};

TemperatureFit fit_temperature_coefficients(std::span<const TemperaturePoint> points, const TemperatureOptions& options = {});

// In use with the newest calibration as the anchor (its own bias, made at calibration_temperature_c):
//   b(T) = b_cal + c·(T − T_cal),   i.e. the formula above with T₀ = T_cal.
// Non-finite T (a chip without a thermometer) leaves the calibration as it is.
Calibration calibration_at_temperature(const Calibration& c, double calibration_temperature_c,
                                       const Vec3& coefficient_uT_per_c, double t_c);

}  // namespace magcal
