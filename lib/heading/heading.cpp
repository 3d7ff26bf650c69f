#include "heading/heading.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "heading/frames.hpp"

namespace magcal {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kMinCosPitch = 0.01;   // |pitch| > 89.4°: yaw is not defined

bool usable_gravity(const Vec3& g) {
    const double n = g.norm();
    return std::isfinite(n) && n > 0 && std::hypot(g.y(), g.z()) >= kMinCosPitch * n;
}

}  // namespace

double magnetic_heading_level(const Vec3& h, double min_horizontal_uT) {
    if (!h.allFinite() || std::hypot(h.x(), h.y()) < min_horizontal_uT) return kNaN;
    return wrap_360(std::atan2(-h.y(), h.x()) * kRadToDeg);
}

double magnetic_heading_tilted(const Vec3& h, const Vec3& g, double min_horizontal_uT) {
    if (!usable_gravity(g)) return kNaN;
    return magnetic_heading_level(levelling_rotation(g) * h, min_horizontal_uT);
}

double true_heading(double magnetic_heading_deg, double declination_deg) {
    return wrap_360(magnetic_heading_deg + declination_deg);
}

double dip_angle_deg(const Vec3& h, const Vec3& g) {
    const double hn = h.norm(), gn = g.norm();
    if (!(hn > 0) || !(gn > 0) || !std::isfinite(hn) || !std::isfinite(gn)) return kNaN;
    return std::asin(std::clamp(h.dot(g) / (hn * gn), -1.0, 1.0)) * kRadToDeg;
}

Eigen::RowVector3d heading_jacobian(const Vec3& h, const Vec3* g) {
    Mat3 l = Mat3::Identity();
    if (g != nullptr) {
        if (!usable_gravity(*g)) return Eigen::RowVector3d::Zero();
        l = levelling_rotation(*g);
    }
    const Vec3 hl = l * h;
    const double h2 = hl.x() * hl.x() + hl.y() * hl.y();
    if (!(h2 > 0) || !std::isfinite(h2)) return Eigen::RowVector3d::Zero();
    const Eigen::RowVector3d jl(hl.y() / h2, -hl.x() / h2, 0.0);
    return jl * l;
}

}  // namespace magcal
