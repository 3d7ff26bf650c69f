#include "emulation/field_resolution.hpp"

#include "geo/field_request.hpp"

namespace magcal::emu {

Status resolve_field(EmulationConfig& config) {
    if (!config.location) return {};
    const EmulationLocation& loc = *config.location;
    geo::FieldRequest request;
    request.lat_deg = loc.lat_deg;
    request.lon_deg = loc.lon_deg;
    request.height_m = loc.alt_m;
    request.date = loc.date;
    auto field = geo::compute_field(request);
    if (field) {
        // GeomagneticField is in nT, north/east/down; the platform wants µT NED.
        config.field_ned_uT = Vec3(field->north_nT, field->east_nT, field->down_nT) * 1e-3;
        return {};
    }
    if (config.field_ned_given) return {};  // documented fallback: the file's own field_ned_uT
    return Status::fail("field_unresolved", config.source + ": platform.location: " + field.error().message +
                                                " (give platform.field_ned_uT as a fallback)");
}

}  // namespace magcal::emu
