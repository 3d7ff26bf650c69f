#pragma once
// What `magcalctl fit` prints (a TU without CLI11). JSON keys (a contract: these at least):
//   method, samples, used_samples, field_norm_uT, field_norm_source (given|estimated|model), bias_uT [3],
//   correction [[3x3]] (A⁻¹ row-major: h = correction·(raw − bias)), distortion [[3x3]] (A), sigma_uT,
//   residual_rms_uT, coverage (0..1), verdict, reasons [codes],
//   segments [{start, end, samples, used}]: the distortion states in recording order (one unless
//   state_change); start/end are the first and last sample's time in seconds when the file has a time
//   column, else their 0-based sample indices; used: the fit is of this segment
// and for people and tools: file, units, convention, reason_details [{code, severity, sentence}],
// invalid_samples, outliers_removed, raw_residual_rms_uT, raw_norm_rel_spread, calibrated_norm_rel_spread,
// conditioning, sigma_dof_corrected_uT, missing_regions [phrases], bias_rms_bound_uT,
// correction_rel_rms_bound, field_model_warning (when the model's value is not valid).
// Numbers that could not be computed are null.
#include <string>

#include "fit/calibrator.hpp"

namespace magcald {

struct FitContext {
    std::string file;
    std::string units = "uT";
    std::string field_model_warning;
};

std::string fit_report_json(const magcal::CalibrationReport& report, const FitContext& context);
std::string fit_report_text(const magcal::CalibrationReport& report, const FitContext& context);

}  // namespace magcald
