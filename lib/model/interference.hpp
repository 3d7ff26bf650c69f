#pragma once
// Interference from current (or throttle): a hard-iron change proportional to the load.
//
// MODEL (ArduPilot's compassmot, PX4's CAL_MAG_COMP): b(load) = b0 + k·load, k in µT per unit load
// (per ampere for a current, per unit throttle in [0, 1]), sensor frame, so with paper eq. 8
//   raw_t = A·h_t + b0 + k·L_t + ε_t,     h = A⁻¹(raw − b0 − k·load) in use.
// FIT (fit_interference): while the platform is still or turns slowly, A·h_t + b0 is a slowly varying
// baseline. Per axis a, a joint least-squares fit of the baseline and k:
//   y_t,a = Σ_j β_j,a φ_j(t) + k_a L_t + ε_t,a
// with φ_j the hat functions (linear B-splines) on knots Δ apart (baseline_knot_s): a piecewise-linear
// baseline that follows turns slower than the knots while the load changes faster (steps, bursts). The
// three axes share one design matrix X = [φ_1 … φ_K, L] (one Cholesky of XᵀX, three right-hand sides).
// Uncertainty: var k_a = σ̂_a² [(XᵀX)⁻¹]_LL,  σ̂_a² = RSS_a/(N − K − 1); [(XᵀX)⁻¹]_LL = 1/Σ_t (L_t − L̂_t)²
// with L̂ the part of the load the baseline can imitate (Frisch–Waugh–Lovell): a load that changes only as
// slowly as the baseline gives no information, and the fit says so (undetermined).
// Why not differences of consecutive samples: they remove the baseline too but double the noise and
// throw away the level of the load between steps; the joint fit is the least-squares estimate of both.
// Input: the sensor-frame field before the calibration (raw, µT) gives k as the change of b above; the
// calibrated field h = A⁻¹(raw − b0) gives A⁻¹k instead.
#include <limits>
#include <span>
#include <string>

#include "common/types.hpp"
#include "model/calibration.hpp"

namespace magcal {

enum class LoadKind { current_a, throttle };   // what SetLoad's number is: amperes, or throttle in [0, 1]
const char* to_string(LoadKind k);

struct InterferenceSample {
    double t_s = 0.0;
    Vec3 field_uT = Vec3::Zero();   // sensor frame (raw in µT: see above)
    double load = 0.0;              // A, or throttle
};

struct InterferenceOptions {
    double baseline_knot_s = 5.0;   // Δ: the baseline follows what changes slower than this
    int max_knots = 400;            // long windows: Δ grows so K stays ≤ this
    double min_load_span = 0.0;     // the load must range over more than this (0: any change)
    double min_load_share = 1e-3;   // Σ(L − L̂)²/Σ(L − L̄)² below this: the baseline can imitate the load
};

struct InterferenceFit {
    bool determined = false;
    Vec3 k = Vec3::Zero();          // µT per unit load, sensor frame
    Vec3 k_sigma = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());   // 1-σ per axis
    double residual_rms_uT = 0.0;   // per axis, about the fitted baseline + k·L
    int samples = 0;
    int knots = 0;
    double load_min = 0.0, load_max = 0.0;
    double load_share = 0.0;        // Σ(L − L̂)²/Σ(L − L̄)²: the load's variation the baseline cannot imitate
    std::string message;
};

InterferenceFit fit_interference(std::span<const InterferenceSample> samples, const InterferenceOptions& options = {});

// In use: b(load) = b0 + k·load, and the calibration at that load.
inline Vec3 bias_at_load(const Vec3& b0_uT, const Vec3& k, double load) { return b0_uT + k * load; }
Calibration calibration_at_load(const Calibration& c, const Vec3& k, double load);

// ArduPilot: AP_Compass_Backend::correct_field adds COMPASS_MOT·(current or throttle) to the field AFTER
// its offsets and matrix (milligauss): field = M(raw + OFS) + MOT·load. So MOT = −10·A⁻¹·k (mGauss per A,
// or mGauss at full throttle), COMPASS_MOTCT = 2 (current) or 1 (throttle). Same frame as the
// COMPASS_OFS export (export_formats.hpp): the sensor frame.
struct ArduPilotMot {
    int motct = 2;
    Vec3 mot_mG = Vec3::Zero();
};
ArduPilotMot to_ardupilot_mot(const Vec3& k, const Calibration& c, LoadKind kind);
// "COMPASS_MOTCT 2\nCOMPASS_MOT_X -6\n…" for slot 1..3 (COMPASS_MOT_, COMPASS_MOT2_, COMPASS_MOT3_).
std::string ardupilot_mot_params(const ArduPilotMot& m, int slot);

}  // namespace magcal
