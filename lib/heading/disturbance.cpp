#include "heading/disturbance.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "heading/heading.hpp"

namespace magcal {
namespace {
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
}

FieldReference FieldReference::from(const geo::GeomagneticField& f) {
    FieldReference r;
    r.total_uT = f.total_nT * 1e-3;
    r.horizontal_uT = f.horizontal_nT * 1e-3;
    r.inclination_deg = f.inclination_deg;
    r.declination_deg = f.declination_deg;
    r.valid = f.valid;
    return r;
}

FieldReference FieldReference::from_ned(const Vec3& f) {
    FieldReference r;
    r.total_uT = f.norm();
    r.horizontal_uT = std::hypot(f.x(), f.y());
    r.inclination_deg = std::atan2(f.z(), r.horizontal_uT) * kRadToDeg;
    r.declination_deg = std::atan2(f.y(), f.x()) * kRadToDeg;
    r.valid = r.horizontal_uT * 1e3 >= geo::kMinHorizontal_nT;
    return r;
}

const char* to_string(DisturbanceScope s) {
    switch (s) {
        case DisturbanceScope::none: return "none";
        case DisturbanceScope::local: return "local";
        case DisturbanceScope::external: return "external";
    }
    return "none";
}

SensorDisturbance check_disturbance(const Vec3& h, const Mat3& sigma, const Vec3* gravity,
                                    const FieldReference& ref, const DisturbanceOptions& o) {
    SensorDisturbance d;
    const double hn = h.norm();
    if (!(hn > 0) || !std::isfinite(hn)) {
        d.flags = kDisturbNorm;
        d.norm_error_uT = hn - ref.total_uT;
        return d;
    }
    const Vec3 n = h / hn;
    const double sigma_r = std::sqrt(std::max(0.0, n.dot(sigma * n)));
    d.norm_error_uT = hn - ref.total_uT;
    d.norm_limit_uT = o.sigmas * sigma_r + o.norm_margin_uT;
    if (std::abs(d.norm_error_uT) > d.norm_limit_uT) d.flags |= kDisturbNorm;

    if (gravity != nullptr && gravity->norm() > 0) {
        const Vec3 g = gravity->normalized();
        const double s = std::clamp(h.dot(g) / hn, -1.0, 1.0);
        const double c = std::sqrt(std::max(1e-12, 1.0 - s * s));
        const Eigen::RowVector3d j = ((g / hn - h.dot(g) * h / (hn * hn * hn)) / c).transpose();
        const double sigma_dip = std::sqrt(std::max(0.0, (j * sigma * j.transpose())(0, 0))) * kRadToDeg;
        d.dip_error_deg = std::asin(s) * kRadToDeg - ref.inclination_deg;
        d.dip_limit_deg = o.sigmas * sigma_dip + o.dip_margin_deg;
        if (std::abs(d.dip_error_deg) > d.dip_limit_deg) d.flags |= kDisturbDip;
    }
    return d;
}

}  // namespace magcal
