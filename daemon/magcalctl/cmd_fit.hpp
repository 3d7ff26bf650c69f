#pragma once
// `magcalctl fit`: offline calibration of recorded samples (the field norm given, estimated or from the model).
//
//   magcalctl fit [--method als|ols|sphere] [--field-norm UT] [--units uT|nT|G|mG|counts] [--json]
//                 [--columns I,J,K] [--lat L --lon L [--alt M] [--date D] [--model NAME]]
//                 [--range-uT R] [--noise-uT S] FILE
//
// FILE: CSV as lib/common/csv_samples.hpp reads it; --columns takes 1-based numbers or header names.
// Hm: --field-norm (µT, "given"), or the geomagnetic model at --lat/--lon ("model"), else estimated.
// --units counts: an arbitrary scale (raw ADC counts); the numbers are taken as they are and the field
// norm is not compared with the samples' radius (no field_norm_mismatch). --range-uT: the sensor's
// per-axis measurement range (implausible_bias when the field would saturate it); --noise-uT: its
// expected per-axis noise (noise_too_high beyond 2.5×, and the state-change test's noise floor). With
// --units counts both are in counts. A time column (t, time, t_s, ...) gives the segments in seconds.
// Output: human text by default; --json one object (the keys listed in fit_output.hpp).
// Exit codes: 0 good or poor; 3 rejected (output still printed); 1 bad file or arguments
// ("FILE:LINE: what" on stderr and nothing on stdout).
#include <optional>
#include <string>

#include "common/csv_samples.hpp"
#include "common/result.hpp"
#include "fit/calibrator.hpp"

namespace CLI {
class App;
}

namespace magcald {

struct FitArgs {
    std::string file;
    std::string method = "als";
    std::optional<double> field_norm_uT;
    std::string units = "uT";
    std::string columns;
    bool json = false;
    // Hm from the geomagnetic model (lib/geo).
    std::optional<double> lat_deg, lon_deg;
    double alt_m = 0.0;
    std::string date;  // default: today (UTC)
    std::string model = "wmm2025";
    std::string model_dir;
    // Modes for platforms that cannot tumble (fit_modes.hpp): sphere (default), level, heading.
    magcal::CalibrationMode mode = magcal::CalibrationMode::sphere;
    std::optional<double> inclination_deg;  // with --field-norm, for modes level and heading
    std::optional<double> range_uT;   // per-axis measurement range
    std::optional<double> noise_uT;   // expected per-axis noise
};

// Adds the options shared by `fit` and `report` (method, field norm, units, columns, location) to cmd.
void add_fit_options(CLI::App& cmd, FitArgs& args);

// µT per unit of the file: uT 1, nT 0.001, G 100, mG 0.1, counts 1 (arbitrary scale). Error code "bad_units".
magcal::Result<double> microtesla_per_unit(const std::string& units);

// Reads FILE and converts it to µT. Errors carry "FILE:LINE: what" (or "FILE: why" when unreadable).
magcal::Result<magcal::CsvSamples> load_samples_uT(const std::string& file, const std::string& units,
                                                   const std::string& columns);

// The calibrator's options from the arguments (the model field is computed here). warning: set when the
// model says its value is not valid (outside its time window, near a geomagnetic pole).
magcal::Result<magcal::CalibratorOptions> calibrator_options(const FitArgs& args, std::string* warning = nullptr);

}  // namespace magcald
