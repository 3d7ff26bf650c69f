#pragma once
// The high-level calibration entry used by `magcalctl fit` and the daemon: raw µT samples in, a
// calibration with its quality, a verdict and machine-readable reasons out.
//
// Steps: drop non-finite rows → state changes: the time-ordered samples are split where the distortion
// steps (state_change.hpp) and only the longest consistent segment is fitted → first fit (fit_ellipsoid)
// → when that fit is not an ellipsoid or has samples beyond the outlier gate, the robust start
// (robust_start.hpp: LMedS over 9-sample subsets, then C-steps) picks the consistent majority and the
// fit is redone on it → drop samples with |‖h‖ − Hm| > k·σ_gate (k = outlier_sigmas = 5, via
// MomentAccumulator::remove) and refit, up to outlier_rounds times until the kept set is stable (a
// sample the robust start dropped comes back when it is within the gate) → quality → verdict.
// σ_gate = min(σ̂, 1.4826·MAD of ‖h‖ − Hm): the robust MAD
// keeps a few gross spikes, which inflate σ̂ (ALS folds them in), from hiding themselves. It is floored
// at 1e-6·Hm so noise-free data lose nothing. A round that would drop more than half of the samples is
// not applied (the fit, not the samples, is wrong then). On clean data the first round takes back every
// sample the robust start left out (all lie within the gate), so their result is the plain ALS's.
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
//   implausible_bias    fatal: the field would saturate an axis: max_i |b_i| + Hm·‖row i of A‖ >
//                       sensor_range_uT (the per-axis measurement range); with no range known: warning
//                       when ‖b‖ > 10·Hm (a guess, not physics: give the range)
//   noise_too_high      σ̂/Hm: fatal > 0.25, warning > 0.05; and warning σ̂ > 2.5× expected_noise_uT
//                       (als.md §7 row 8: model mismatch shows as a large σ̂)
//   field_norm_mismatch warning: Hm given (or from the model), units trusted, and the fitted
//                       ellipsoid's geometric-mean radius det(E_x)^(−1/6) departs from Hm by > 7 %
//   state_change        warning: the distortion stepped during the recording; the longest consistent
//                       segment was fitted (segments says where)
//   outliers_removed    info; warning when more than 10% of the samples were removed, or when the
//                       samples without them form an ellipsoid and with them do not
//   too_many_outliers   fatal: more than 25% of the (segment's) samples were removed: no single ellipsoid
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

// Where the field norm Hm comes from: given as a number (a user, a config key), the magnetic model at
// the place and date, or estimated by the fit itself (the data's mean radius, no absolute scale).
enum class FieldNormSource { given, model, estimated };
std::string_view to_string(FieldNormSource s);                                   // "given" | "model" | "estimated"
std::optional<FieldNormSource> parse_field_norm_source(std::string_view name);   // the inverse; none if unknown

// How a calibration was measured: a full sweep through every orientation (sphere, this file's ALS),
// level turns about the vertical (level_fit.hpp) or still holds at known headings (heading_fit.hpp).
// interference: not a fit of A and b but of the hard-iron change per unit load (model/interference.hpp)
// against the calibration in force.
enum class CalibrationMode { sphere, level, heading, interference };
std::string_view to_string(CalibrationMode m);                                  // "sphere" | "level" | "heading" | "interference"
std::optional<CalibrationMode> parse_calibration_mode(std::string_view name);   // the inverse; none if unknown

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
    FieldNormSource field_norm_source = FieldNormSource::given;   // reported when field_norm_uT is set
    double outlier_sigmas = 5.0;                // <= 0: no outlier removal
    int outlier_rounds = 3;
    std::int64_t min_samples = 100;
    std::int64_t recommended_samples = 300;
    std::optional<double> sensor_range_uT;      // per-axis measurement range R (the axis saturates beyond ±R)
    std::optional<double> expected_noise_uT;    // datasheet/measured noise per axis
    bool units_trusted = true;                  // false: arbitrary scale (counts), no field_norm_mismatch
    double field_norm_tolerance = 0.07;         // field_norm_mismatch beyond this relative departure
    double expected_noise_factor = 2.5;         // noise_too_high when σ̂ exceeds this × expected noise
    double outlier_fraction_reject = 0.25;      // too_many_outliers beyond this removed fraction
    bool robust_start = true;                   // robust_start.hpp before the outlier rounds
    bool detect_state_change = true;            // state_change.hpp on the samples' order
    double state_change_sigma_ratio = 1.5;      // see StateChangeOptions::sigma_ratio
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

// A part of the time-ordered samples with one distortion state (state_change).
struct FitSegment {
    std::int64_t first = 0, last = 0;   // indices of its first and last sample in the input (inclusive)
    double start = 0, end = 0;          // times of those samples when times were given, else = first, last
    std::int64_t samples = 0;
    bool used = false;                  // the fit used this segment
};

// Everything `magcalctl fit --json` prints, plus diagnostics.
struct CalibrationReport {
    FitMethod method = FitMethod::als;
    std::int64_t samples = 0;           // rows given, including invalid ones
    std::int64_t used_samples = 0;      // in the final fit
    std::int64_t invalid_samples = 0;   // NaN/inf rows ignored
    std::int64_t outliers_removed = 0;
    bool fitted = false;                // false: bias/correction/... are NaN
    double field_norm_uT;               // Hm the correction is scaled to
    FieldNormSource field_norm_source = FieldNormSource::estimated;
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
    // The Cramér–Rao covariance itself (uncertainty.hpp's θ order), over exactly the samples of the final
    // fit; none when not computed or not determined. The one copy every consumer uses.
    std::optional<Eigen::Matrix<double, 9, 9>> covariance;
    Verdict verdict = Verdict::rejected;
    std::vector<Reason> reasons;
    std::vector<FitSegment> segments;   // one (used) segment unless the distortion changed
    bool times_given = false;           // segments' start/end are seconds, else sample indices
    bool robust_start_used = false;     // the robust start's inliers started the outlier rounds (the
                                        // rounds may have taken every sample back: clean data)

    CalibrationReport();
    std::vector<std::string> reason_codes() const;
    bool has_reason(std::string_view code) const;
    Calibration calibration() const;    // valid only when fitted
};

// Adds a reason, one entry per code (the most severe one is kept).
void add_reason(CalibrationReport& r, std::string code, std::string sentence, Severity s);
// The verdict follows the worst severity among the reasons: fatal -> rejected, warning -> poor.
void set_verdict(CalibrationReport& r);

// The verdict rules on a calibration's numbers alone, no samples needed: implausible_scale,
// implausible_bias, field_norm_mismatch and noise_too_high, with the limits of `options`. The fit applies
// them to its result; magcald's import applies them, with the same limits, to a calibration made
// elsewhere. rep holds bias_uT, distortion, distortion_eigenvalues, field_norm_uT and sigma_uT;
// data_radius_uT is the field norm the data showed (the fit: its ellipsoid's geometric-mean radius; an
// import: the Hm it was made for), compared with options.field_norm_uT; NaN: not judged. Adds reasons
// only: set_verdict() afterwards.
void judge_calibration(CalibrationReport& rep, const CalibratorOptions& options, double data_radius_uT);

// Calibrates from raw samples (µT, sensor frame), in the order recorded. Never throws on bad data; see
// the verdict. t_s: the samples' times in seconds (same length as raw_uT), or empty.
CalibrationReport calibrate(std::span<const Vec3> raw_uT, const CalibratorOptions& options = {});
CalibrationReport calibrate(std::span<const Vec3> raw_uT, std::span<const double> t_s, const CalibratorOptions& options);

// Calibrates from a live accumulator plus the samples retained from it (the daemon's sweep). Every
// retained sample must have been added to acc (outliers are removed from a copy by subtraction).
// Residuals, coverage and the Cramér–Rao bound are computed over the retained samples only.
// retained_t_s: their times (seconds, same length) or empty; with a state change the longest segment
// is refitted from its retained samples.
CalibrationReport calibrate(const MomentAccumulator& acc, std::span<const Vec3> retained_uT,
                            const CalibratorOptions& options = {}, std::span<const double> retained_t_s = {});

}  // namespace magcal
