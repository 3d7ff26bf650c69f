#pragma once
// One call from "where and when" (as a user or a config gives them) to the model field: what
// `magcalctl field`, `magcalctl fit --lat ...` and the daemon's [location] need.
#include <string>

#include "common/result.hpp"
#include "geo/magnetic_field.hpp"

namespace magcal::geo {

struct FieldRequest {
    double lat_deg = 0.0;
    double lon_deg = 0.0;
    double height_m = 0.0;        // above the WGS-84 ellipsoid
    std::string date;             // "YYYY-MM-DD" or decimal year; required (lib/ reads no clock)
    std::string model = "wmm2025";
    std::string model_dir;        // explicit directory; empty = search (model_locator.hpp)
};

// Errors: those of parse_date, GeomagneticModel::load and GeomagneticModel::field.
Result<GeomagneticField> compute_field(const FieldRequest& request);

}  // namespace magcal::geo
