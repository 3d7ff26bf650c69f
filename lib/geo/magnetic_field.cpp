#include "geo/magnetic_field.hpp"

#include <GeographicLib/MagneticModel.hpp>

#include <cmath>
#include <cstdio>
#include <exception>

namespace magcal::geo {
namespace {

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, f, a, b, c);
    return buf;
}

void append(std::string& to, const std::string& what) { to += (to.empty() ? "" : "; ") + what; }

}  // namespace

Result<GeomagneticModel> GeomagneticModel::load(const std::string& name, const ModelSearch& search) {
    auto dir = locate_model_dir(name, search);
    if (!dir) return dir.error();
    GeomagneticModel m;
    try {
        m.model_ = std::make_shared<const GeographicLib::MagneticModel>(name, dir.value());
    } catch (const std::exception& e) {
        return Error{"model_unreadable", "magnetic model '" + name + "' in " + dir.value() +
                                             " could not be read: " + e.what()};
    }
    m.name_ = name;
    m.dir_ = dir.value();
    return m;
}

Result<GeomagneticModel> GeomagneticModel::load(const std::string& name, const std::string& explicit_dir) {
    return load(name, default_model_search(explicit_dir));
}

std::string GeomagneticModel::description() const { return model_->Description(); }
double GeomagneticModel::min_year() const { return model_->MinTime(); }
double GeomagneticModel::max_year() const { return model_->MaxTime(); }
double GeomagneticModel::min_height_m() const { return model_->MinHeight(); }
double GeomagneticModel::max_height_m() const { return model_->MaxHeight(); }

Result<GeomagneticField> GeomagneticModel::field(double lat_deg, double lon_deg, double height_m,
                                                 double year) const {
    if (!std::isfinite(lat_deg) || !std::isfinite(lon_deg) || !std::isfinite(height_m) || std::abs(lat_deg) > 90.0)
        return Error{"bad_position", fmt("position (lat %g, lon %g, height %g m) is not valid: latitude must be "
                                         "within -90..90 and all values finite",
                                         lat_deg, lon_deg, height_m)};
    if (!std::isfinite(year)) return Error{"bad_date", "the date is not a finite decimal year"};

    // GeographicLib: Bx east, By north, Bz UP (toolchain.md §3).
    double bx = 0, by = 0, bz = 0;
    (*model_)(year, lat_deg, lon_deg, height_m, bx, by, bz);
    double h = 0, f = 0, d = 0, i = 0;
    GeographicLib::MagneticModel::FieldComponents(bx, by, bz, h, f, d, i);

    GeomagneticField r;
    r.total_nT = f;
    r.horizontal_nT = h;
    r.north_nT = by;
    r.east_nT = bx;
    r.down_nT = -bz;
    r.declination_deg = d;
    r.inclination_deg = i;
    r.decimal_year = year;
    r.model = name_;
    r.model_dir = dir_;

    const double t0 = min_year(), t1 = max_year(), z0 = min_height_m(), z1 = max_height_m();
    if ((std::isfinite(t0) && year < t0) || (std::isfinite(t1) && year > t1))
        append(r.warning, fmt("date %.3f is outside the model's validity window %.1f-%.1f (extrapolated)", year,
                              t0, t1));
    if ((std::isfinite(z0) && height_m < z0) || (std::isfinite(z1) && height_m > z1))
        append(r.warning, fmt("height %.0f m is outside the model's range %.0f..%.0f m", height_m, z0, z1));
    if (h < kMinHorizontal_nT)
        append(r.warning, fmt("horizontal field %.0f nT is below %.0f nT (near a geomagnetic pole): "
                              "compass headings are unreliable here",
                              h, kMinHorizontal_nT));
    r.valid = r.warning.empty();
    return r;
}

}  // namespace magcal::geo
