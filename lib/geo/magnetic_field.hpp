#pragma once
// The Earth's main field from a spherical-harmonic model (WMM2025, IGRF-14) through GeographicLib's
// MagneticModel. Units: nT, degrees, metres above the WGS-84 ellipsoid, decimal years.
//
// Conventions (NOAA's, not GeographicLib's): north/east/down components with DOWN POSITIVE
// (GeographicLib's Bz is up-positive; we return down = −Bz). Declination D is east of true north,
// positive east; inclination I is the dip below the horizontal, positive down (northern hemisphere).
// F = |(N, E, Dn)| is the field norm Hm the calibration is scaled to; H = |(N, E)|.
//
// Validity: GeographicLib extrapolates silently outside the model's time and height range, so we check
// [MinTime, MaxTime] and [MinHeight, MaxHeight] from the model's metadata ourselves, and the
// geomagnetic-pole zone H < kMinHorizontal_nT where a compass heading is meaningless. In any of these
// cases the numbers are still computed but `valid` is false and `warning` says why — never a silent number.
#include <memory>
#include <string>

#include "common/result.hpp"
#include "common/types.hpp"
#include "geo/model_locator.hpp"

namespace GeographicLib {
class MagneticModel;
}

namespace magcal::geo {

// Below this horizontal intensity (the WMM's "blackout zone" threshold) headings are unreliable.
inline constexpr double kMinHorizontal_nT = 2000.0;

struct GeomagneticField {
    double total_nT = 0;          // F
    double horizontal_nT = 0;     // H
    double north_nT = 0;          // X
    double east_nT = 0;           // Y
    double down_nT = 0;           // Z, positive down
    double declination_deg = 0;   // D, east of true north
    double inclination_deg = 0;   // I, positive down
    double decimal_year = 0;
    std::string model;            // model name, e.g. "wmm2025"
    std::string model_dir;        // the directory it was loaded from (model_locator.hpp)
    bool valid = false;           // false: outside the model's window or H < 2000 nT (see warning)
    std::string warning;          // empty when valid

    Vec3 ned_uT() const { return Vec3(north_nT, east_nT, down_nT) * 1e-3; }
    double total_uT() const { return total_nT * 1e-3; }
};

class GeomagneticModel {
public:
    // Finds <name>.wmm/.wmm.cof (model_locator.hpp) and loads it. Errors: "bad_model_name",
    // "model_not_found", "model_unreadable" (GeographicLib rejected the files; its message is kept).
    static Result<GeomagneticModel> load(const std::string& name, const ModelSearch& search);
    static Result<GeomagneticModel> load(const std::string& name, const std::string& explicit_dir = "");

    // Field at a geodetic position and time. Error "bad_position" for non-finite inputs or |lat| > 90°,
    // "bad_date" for a non-finite year. Out-of-window results come back with valid = false.
    Result<GeomagneticField> field(double lat_deg, double lon_deg, double height_m, double decimal_year) const;

    const std::string& name() const { return name_; }
    const std::string& directory() const { return dir_; }
    std::string description() const;
    double min_year() const;       // NaN when the model does not say
    double max_year() const;
    double min_height_m() const;
    double max_height_m() const;

private:
    GeomagneticModel() = default;
    std::shared_ptr<const GeographicLib::MagneticModel> model_;   // immutable, so copies may share it
    std::string name_, dir_;
};

}  // namespace magcal::geo
