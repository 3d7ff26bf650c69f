#pragma once
// `magcalctl fit --mode level|heading`: calibrations for platforms that cannot tumble (a TU without CLI11).
//
//   level    one or more full turns about the vertical (lib/fit/level_fit.hpp);
//   heading  holds at known headings (lib/fit/heading_fit.hpp): the CSV's heading_deg column gives the
//            heading of each row, consecutive rows with the same heading are one hold.
// Optional CSV columns (a header is needed): roll_deg, pitch_deg (or gx, gy, gz: gravity pointing down,
// platform frame = sensor frame here), heading_deg (the reference heading of the row).
// The model field: --lat/--lon (total, inclination, declination; headings are true), or --field-norm with
// --inclination (declination 0: headings are magnetic).
// Extra JSON keys: mode, determined, kept, assumed, tilt_source, tilt_variation_deg, heading_max_gap_deg,
// heading_turned_deg, heading_spread_deg, deviation {reference (given: the heading_deg column | fit: a
// level turn without one, its own fit, so the after-card is zero), table [{heading_deg, before_deg,
// after_deg}], coefficients {A..E} (after), coefficients_before {A..E}, max_deviation_deg,
// max_deviation_before_deg}.
#include <optional>
#include <string>
#include <vector>

#include "common/csv_samples.hpp"
#include "common/result.hpp"
#include "fit/level_fit.hpp"
#include "fit_output.hpp"
#include "heading/deviation.hpp"

namespace magcald {

// The columns beyond x, y, z that the modes read.
struct ModeColumns {
    std::vector<magcal::Vec3> gravity;    // per row, empty when the file has none
    std::vector<double> heading_deg;      // per row, empty when the file has none
};

// Reads roll_deg/pitch_deg or gx/gy/gz and heading_deg from the CSV text, aligned with its sample rows.
magcal::Result<ModeColumns> read_mode_columns(const std::string& text, const std::string& source, std::size_t rows);

struct ModeField {
    double total_uT = 0;
    double inclination_deg = 0;
    double declination_deg = 0;
};

struct ModeFitOutput {
    std::string json;
    std::string text;
    bool rejected = false;
};

ModeFitOutput fit_mode(magcal::CalibrationMode mode, const magcal::CsvSamples& samples, const ModeColumns& columns,
                       const std::optional<ModeField>& field, const FitContext& ctx);

// The deviation block of the JSON (shared with the report).
std::string deviation_text(const magcal::DeviationTable& t);

}  // namespace magcald
