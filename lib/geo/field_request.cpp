#include "geo/field_request.hpp"

#include "geo/decimal_year.hpp"

namespace magcal::geo {

Result<GeomagneticField> compute_field(const FieldRequest& q) {
    auto year = parse_date(q.date);
    if (!year) return year.error();
    auto model = GeomagneticModel::load(q.model, q.model_dir);
    if (!model) return model.error();
    return model->field(q.lat_deg, q.lon_deg, q.height_m, year.value());
}

}  // namespace magcal::geo
