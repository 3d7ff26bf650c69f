#pragma once
// magcald's JSON form of calibrations (export --format json, import, report --calibration):
//   {"format": "magcald-calibration", "version": 1,
//    "convention": "h = correction * (raw - bias_uT); column vectors; uT; correction = A^-1, row-major",
//    "calibrations": [{"sensor": "s00", "bias_uT": [3], "correction": [[3],[3],[3]],
//                      "field_norm_uT": x, "sigma_uT": x}, ...]}
// Reading also accepts one calibration object on its own (e.g. `magcalctl fit --json` output, whose
// keys are the same) or a plain array of them. No CLI11 here: a small TU.
#include <string>
#include <string_view>
#include <vector>

#include "common/result.hpp"
#include "model/export_formats.hpp"

namespace magcald {

std::string calibrations_to_json(const std::vector<magcal::SensorCalibration>& calibrations);

// Error code "bad_json", message "SOURCE:LINE: what". Bounded before nlohmann builds anything: at most
// limits::kCalibrationJsonDepth levels of nesting and limits::kCalibrationJsonValues values (a scan of the
// text, constant memory), every number finite as a double; each calibration keeps the line it starts on.
magcal::Result<std::vector<magcal::SensorCalibration>> calibrations_from_json(std::string_view text,
                                                                              std::string_view source);

// Any supported file: JSON (first non-blank character '{' or '['), else MATLAB/ArduPilot/PX4 text.
magcal::Result<std::vector<magcal::SensorCalibration>> read_calibrations(std::string_view text,
                                                                         std::string_view source);

// The daemon's own checks, before anything is sent: a sensor name (when given) by the configuration's rule
// (magcal::valid_sensor_name) and the numbers by magcal::validate_import, the function ImportCalibration
// applies. Error "SOURCE:LINE: calibration N (sensor NAME): what" (code = validate's reason, or "bad_name"), names escaped.
magcal::Status check_calibrations(const std::vector<magcal::SensorCalibration>& calibrations, std::string_view source);
// Only the name rule (import that sends: the daemon applies validate_import itself and answers InvalidArgument).
magcal::Status check_sensor_names(const std::vector<magcal::SensorCalibration>& calibrations, std::string_view source);

// A calibration file (import, export --from, report --calibration): at most limits::kCalibrationFileBytes,
// the daemon's own cap for a calibration file, then read_calibrations().
magcal::Result<std::vector<magcal::SensorCalibration>> read_calibration_file(const std::string& path);

// Whole file into a string; error code "unreadable" with "FILE: reason". Reads at most max_bytes (and,
// when max_line_bytes > 0, no line longer than that): a FIFO, a device (/dev/zero) or a stream without
// newlines stops at the bound with "FILE: larger than N bytes" / "FILE:LINE: line longer than N bytes".
inline constexpr std::size_t kMaxTextFileBytes = std::size_t{64} << 20;
magcal::Result<std::string> read_text_file(const std::string& path, std::size_t max_bytes = kMaxTextFileBytes,
                                           std::size_t max_line_bytes = 0);

}  // namespace magcald
