// The field reference: [field] norm_uT, or the magnetic model at [location] (lib/geo).
#include "field_reference.hpp"

#include <cmath>
#include <ctime>

#include <fmt/format.h>
#include "log/log.hpp"

#include "geo/decimal_year.hpp"
#include "geo/magnetic_field.hpp"

namespace magcald {
namespace {

double decimal_year_of(std::chrono::system_clock::time_point t) {
    std::time_t tt = std::chrono::system_clock::to_time_t(t);
    std::tm tm{};
    gmtime_r(&tt, &tm);
    return magcal::geo::decimal_year(tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday);
}

}  // namespace

magcal::FieldReference EarthField::for_heading() const {
    magcal::FieldReference ref;
    ref.total_uT = std::isfinite(norm_uT) ? norm_uT : 0.0;
    ref.horizontal_uT = std::isfinite(horizontal_uT) ? horizontal_uT : 0.0;
    ref.inclination_deg = std::isfinite(inclination_deg) ? inclination_deg : 0.0;
    ref.declination_deg = std::isfinite(declination_deg) ? declination_deg : 0.0;
    ref.valid = valid;
    return ref;
}

EarthField resolve_field(const Config& config, const std::optional<std::filesystem::path>& model_dir,
                         std::chrono::system_clock::time_point when) {
    EarthField field;
    if (config.location) {
        std::string dir = model_dir ? model_dir->string() : config.magnetic_model.path;
        auto model = magcal::geo::GeomagneticModel::load(config.magnetic_model.name, dir);
        if (!model) {
            field.warning = fmt::format("magnetic model {} could not be loaded: {}", config.magnetic_model.name, model.error().message);
            magcald::log::error("{}", field.warning);
        } else {
            const LocationConfig& l = *config.location;
            auto f = model->field(l.lat_deg, l.lon_deg, l.alt_m, decimal_year_of(when));
            if (!f) {
                field.warning = f.error().message;
            } else {
                field.norm_uT = f->total_uT();
                field.declination_deg = f->declination_deg;
                field.inclination_deg = f->inclination_deg;
                field.horizontal_uT = f->horizontal_nT * 1e-3;
                field.valid = f->valid;
                field.warning = f->warning;
                field.source = FieldNormSource::model;
                if (!f->valid) magcald::log::warn("geomagnetic model: {}", f->warning);
            }
        }
    }
    if (config.field_norm_uT) {
        field.norm_uT = *config.field_norm_uT;
        field.source = FieldNormSource::given;
    }
    return field;
}

}  // namespace magcald
