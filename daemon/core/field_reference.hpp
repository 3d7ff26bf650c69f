#pragma once
// The field reference: the Earth field the fits are scaled to and the headings are turned with.
// [field] norm_uT gives the norm Hm and wins over a location; [location] gives the magnetic model's
// norm, declination and inclination at the configured place on today's date. Unknown numbers are NaN.
#include <chrono>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>

#include "config.hpp"
#include "fit/calibrator.hpp"   // FieldNormSource
#include "heading/disturbance.hpp"

namespace magcald {

// Where the field norm Hm in use comes from: [field] norm_uT (given), the magnetic model at [location],
// or nowhere (each fit estimates it). D-Bus names the first "config" (dbus/org.magcald.Manager1.xml).
using magcal::FieldNormSource;

struct EarthField {
    double norm_uT = std::numeric_limits<double>::quiet_NaN();
    double declination_deg = std::numeric_limits<double>::quiet_NaN();
    double inclination_deg = std::numeric_limits<double>::quiet_NaN();
    double horizontal_uT = std::numeric_limits<double>::quiet_NaN();
    FieldNormSource source = FieldNormSource::estimated;
    std::string warning;   // the model could not be loaded, or the place/date is outside its validity
    bool valid = false;    // the model's field is within its validity

    bool has_norm() const { return norm_uT > 0; }   // false for NaN too
    // For the heading pipeline: the same numbers, 0 where unknown.
    magcal::FieldReference for_heading() const;
};

// Resolves the field for `config` at wall time `when`. model_dir: instead of [magnetic_model] path (tests).
// A model that cannot be loaded leaves the model's numbers NaN with a warning (logged); never fails.
EarthField resolve_field(const Config& config, const std::optional<std::filesystem::path>& model_dir,
                         std::chrono::system_clock::time_point when);

}  // namespace magcald
