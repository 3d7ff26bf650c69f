#pragma once
// The high-level calibration entry used by `magcalctl fit` and the daemon: raw µT samples in, a
// calibration with its quality, a verdict and machine-readable reasons out.
//
// Steps: drop non-finite rows → first fit (fit_ellipsoid) → drop samples with |‖h‖ − Hm| > k·σ_gate
// (k = outlier_sigmas = 5, via MomentAccumulator::remove) and refit, up to outlier_rounds times until the
// kept set is stable → quality → verdict. σ_gate = min(σ̂, 1.4826·MAD of ‖h‖ − Hm): the robust MAD
// keeps a few gross spikes, which inflate σ̂ (ALS folds them in), from hiding themselves. It is floored
// at 1e-6·Hm so noise-free data lose nothing. A round that would drop more than half of the samples is
// not applied (the fit, not the samples, is wrong then).
//
// Verdict: rejected if any reason is fatal, else poor if any is a warning, else good. Reasons and their
// thresholds (defaults of CalibratorOptions; h = calibrated sample, N = samples in the final fit):
//   too_few_samples     fatal N < min_samples (100, als.md §7 row 1); warning N < recommended_samples (300)
//   degenerate_samples  fatal: all samples (nearly) identical (spread < 1e-6 of the data's scale)
//   not_an_ellipsoid    fatal: hyperboloid / imaginary / degenerate quadric (als.md §4.1 check, §7 row 5)
//   ill_conditioned     λ2/λ_max of Ψ(ŝ) (sphere: λ_min/λ_max of its normal matrix):
//                       fatal < 1e-4, warning < 1e-3 (als.md §7 row 6)
//   poor_coverage       fraction of the 80 geodesic cells hit by the calibrated directions (or by the
//                       directions about the samples' mean, when fewer: a wrong fit can spread the
//                       directions of a flat circle): fatal < 0.4 (a flat circle ~0.28, a 60° cap ~0.3),
//                       warning < 0.7 (a hemisphere ~0.55)
//   implausible_scale   fatal: an eigenvalue of A outside [0.5, 2] (als.md §7 row 7; wrong units or Hm)
//   implausible_bias    fatal: ‖b‖ > sensor_range_uT (default, when no range is given: 10·Hm)
//   noise_too_high      σ̂/Hm: fatal > 0.25, warning > 0.05; and warning σ̂ > 3× expected_noise_uT
//                       (als.md §7 row 8: model mismatch shows as a large σ̂)
//   outliers_removed    info; warning when more than 10% of the samples were removed
//   invalid_samples     info: NaN/inf rows were ignored; fatal: values so large that the sums overflow
//   root_not_bracketed  warning: ALS had no sign change in [0, λ_min(C)], the OLS solution was used (§7 row 4)
//   invalid_field_norm  fatal: the given field norm is not a positive number
//   no_retained_samples info (accumulator overload only): no residuals, coverage or outlier removal
// Numbers that cannot be computed (no fit, no retained samples) are NaN, never a silent default.
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/types.hpp"
#include "fit/coverage.hpp"
#include "fit/ellipsoid_fit.hpp"
#include "fit/moment_accumulator.hpp"
#include "model/calibration.hpp"

namespace magcal {

enum class Verdict { good, poor, rejected };
std::string_view to_string(Verdict v);

enum class Severity { info, warning, fatal };  // info: no effect; warning: at most poor; fatal: rejected
std::string_view to_string(Severity s);

struct Reason {
    std::string code;      // stable snake_case identifier (list above)
    std::string sentence;  // what a person should know or do
    Severity severity = Severity::info;
};

struct CalibratorOptions {
    FitMethod method = FitMethod::als;
    std::optional<double> field_norm_uT;        // Hm; none: estimated (geometric mean radius)
    std::string field_norm_source = "given";    // reported when field_norm_uT is set: "given" | "model"
    double outlier_sigmas = 5.0;                // <= 0: no outlier removal
    int outlier_rounds = 3;
    std::int64_t min_samples = 100;
    std::int64_t recommended_samples = 300;
    std::optional<double> sensor_range_uT;      // largest plausible ‖b‖
    std::optional<double> expected_noise_uT;    // datasheet/Allan noise per axis
    CoverageGrid::Options coverage{};
    double coverage_good = 0.7;
    double coverage_min = 0.4;
    double conditioning_warn = 1e-3;
    double conditioning_reject = 1e-4;
    double relative_noise_warn = 0.05;
    double relative_noise_reject = 0.25;
    double scale_min = 0.5;
    double scale_max = 2.0;
    bool compute_uncertainty = true;            // the Cramér–Rao pass over the kept samples
};

// Everything issue 2's `--json` needs, plus diagnostics.
struct CalibrationReport {
    FitMethod method = FitMethod::als;
    std::int64_t samples = 0;           // rows given, including invalid ones
    std::int64_t used_samples = 0;      // in the final fit
    std::int64_t invalid_samples = 0;   // NaN/inf rows ignored
    std::int64_t outliers_removed = 0;
    bool fitted = false;                // false: bias/correction/... are NaN
    double field_norm_uT;               // Hm the correction is scaled to
    std::string field_norm_source;      // "given" | "model" | "estimated"
    Vec3 bias_uT;
    Mat3 correction;                    // A⁻¹ (h = correction·(raw − bias))
    Mat3 distortion;                    // A
    Vec3 distortion_eigenvalues;        // ascending
    double sigma_uT;                    // als: σ̂ (ALS2); ols/sphere: RMS of ‖h‖ − Hm (no noise model)
    double sigma_dof_corrected_uT;      // als: σ̂·√(N/(N−9)) (als.md §4.4); else = sigma_uT
    double residual_rms_uT;             // RMS of ‖h‖ − Hm over the used samples
    double raw_residual_rms_uT;         // RMS of ‖raw‖ − Hm over the same samples (before calibration)
    double raw_norm_rel_spread;         // std/mean of ‖raw‖
    double calibrated_norm_rel_spread;  // std/mean of ‖h‖
    double coverage;                    // 0..1, fraction of geodesic cells hit (see poor_coverage above)
    std::vector<MissingRegion> missing_regions;
    double conditioning;                // λ2/λ_max of Ψ(ŝ) (sphere: see ellipsoid_fit.hpp)
    double s_hat;                       // ALS root (normalised units)
    double lambda_min_psi0;
    double bias_rms_bound_uT;           // Cramér–Rao, uncertainty.md §1
    double correction_rel_rms_bound;    // Cramér–Rao, relative (fraction)
    Verdict verdict = Verdict::rejected;
    std::vector<Reason> reasons;

    CalibrationReport();
    std::vector<std::string> reason_codes() const;
    bool has_reason(std::string_view code) const;
    Calibration calibration() const;    // valid only when fitted
};

// Calibrates from raw samples (µT, sensor frame). Never throws on bad data; see the verdict.
CalibrationReport calibrate(std::span<const Vec3> raw_uT, const CalibratorOptions& options = {});

// Calibrates from a live accumulator plus the samples retained from it (the daemon's sweep). Every
// retained sample must have been added to acc (outliers are removed from a copy by subtraction).
// Residuals, coverage and the Cramér–Rao bound are computed over the retained samples only.
CalibrationReport calibrate(const MomentAccumulator& acc, std::span<const Vec3> retained_uT,
                            const CalibratorOptions& options = {});

}  // namespace magcal
